"""Measures of a run, as pure functions of logged arrays.

Definitions (used in summary.json and the README):

- sync error e(t) = q_master(t - T_f) - q_slave(t), per joint (rad);
- RMS sync error: per joint, sqrt(mean(e^2)) over all logged samples;
- settling time: the earliest logged time t_s such that
  max_j |e_j(t)| <= fraction * max_j |e_j(0)| for every logged t >= t_s
  (fraction = 0.01 unless stated); null when the error never settles.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

SETTLING_FRACTION = 0.01


def rms(values: ArrayLike) -> np.ndarray:
    """Root mean square along the time axis (axis 0)."""
    v = np.asarray(values, dtype=float)
    return np.sqrt(np.mean(v * v, axis=0))


def settling_time(t: ArrayLike, error: ArrayLike, fraction: float = SETTLING_FRACTION) -> float | None:
    """Earliest t_s after which max_j |e_j| stays <= fraction * max_j |e_j(t_0)|."""
    t = np.asarray(t, dtype=float)
    size = np.max(np.abs(np.atleast_2d(np.asarray(error, dtype=float).T).T), axis=1)
    threshold = fraction * size[0]
    outside = np.nonzero(size > threshold)[0]
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return None if last + 1 >= t.size else float(t[last + 1])
