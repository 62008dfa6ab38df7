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
    e = np.atleast_2d(np.asarray(error, dtype=float).T).T
    return settling_time_to(t, e, fraction * float(np.max(np.abs(e[0]))))


#: The final window over which "ultimate" quantities are measured (s).
ULTIMATE_WINDOW = 5.0


def delayed(t: ArrayLike, values: ArrayLike, delay: float) -> np.ndarray:
    """values(t - delay) on the grid t, holding values(t_0) before t_0 + delay.

    Exact on the grid when delay is a whole number of sample periods; linear
    interpolation between samples otherwise.
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(values, dtype=float)
    if delay == 0.0:
        return v.copy()
    shifted = np.maximum(t - delay, t[0])
    if v.ndim == 1:
        return np.interp(shifted, t, v)
    return np.stack([np.interp(shifted, t, v[:, j]) for j in range(v.shape[1])], axis=1)


def settling_time_to(t: ArrayLike, error: ArrayLike, threshold: float) -> float | None:
    """Earliest t_s after which max_j |e_j(t)| <= threshold at every sample; None if never."""
    t = np.asarray(t, dtype=float)
    size = np.max(np.abs(np.atleast_2d(np.asarray(error, dtype=float).T).T), axis=1)
    outside = np.nonzero(size > threshold)[0]
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return None if last + 1 >= t.size else float(t[last + 1])


def parameter_settling_time(t: ArrayLike, theta: ArrayLike, rate: float = 0.01) -> float | None:
    """Earliest t_s after which |theta'(t)| <= rate |theta(t)| (per second) at every sample.

    theta' is the finite difference over one sample period.
    """
    t = np.asarray(t, dtype=float)
    th = np.asarray(theta, dtype=float)
    speed = np.linalg.norm(np.diff(th, axis=0), axis=1) / np.diff(t)
    size = np.linalg.norm(th[1:], axis=1)
    outside = np.nonzero(speed > rate * size)[0]
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return None if last + 2 >= t.size else float(t[last + 2])


def state_norm(q_m, q_s, dq_m, dq_s, e_m, e_s) -> np.ndarray:
    """|X(t)| for X = [q_m, q_s, q_m', q_s', e_m, e_s] (rad and rad/s mixed, as in eq. 15)."""
    x = np.concatenate([np.asarray(a, dtype=float) for a in (q_m, q_s, dq_m, dq_s, e_m, e_s)], axis=1)
    return np.linalg.norm(x, axis=1)


def final_window(t: ArrayLike, window: float = ULTIMATE_WINDOW) -> np.ndarray:
    """Boolean mask of the samples in the last ``window`` seconds."""
    t = np.asarray(t, dtype=float)
    return t >= t[-1] - window
