"""Fractional (spring-pot) viscoelasticity (paper Table 1; MODELS.md 3).

::

    F = k delta + c D^nu delta + a

D^nu is the Grunwald-Letnikov derivative over a window of L = round(memory/dt)
taps with a held tail, w_0 = 1, w_j = w_{j-1} (1 - (nu + 1)/j)::

    D^nu delta(k) = dt^-nu  sum_{j=0}^{L-1} w_j (delta(k-j) - delta(k-L)),  delta(i) = 0 for i < 0

The history beyond the window is taken as constant, so a held indentation has
zero derivative instead of the truncation's bias. State per axis: a ring of
the last L + 1 deltas and its write position.
"""

from __future__ import annotations

from dataclasses import dataclass

from telesurg.config import spec
from telesurg.kernel import kernel
from telesurg.tissue.base import Packed

NAME = "fractional"
CODE = 5


@dataclass(frozen=True)
class Config:
    """The ``[tissue.fractional]`` keys (MODELS.md section 3, ``fractional``).

    ``stiffness`` k (N/m), ``coefficient`` c (N s^nu/m), ``order`` nu (0 < nu < 1) and ``memory``,
    the derivative's window (s).
    """

    stiffness: float = spec(100.76, "N/m", ge=0.0, doc="k")
    coefficient: float = spec(30.0, "N s^nu/m", ge=0.0, doc="c")
    order: float = spec(0.3, "", gt=0.0, lt=1.0, doc="nu")
    memory: float = spec(2.0, "s", gt=0.0, le=100.0, doc="window of the derivative")


STIFFNESS, COEFFICIENT, SCALE, TAPS, WEIGHTS = 0, 1, 2, 3, 4
# State: POSITION, then TAPS + 1 deltas


def taps(config: Config, dt: float) -> int:
    """L = round(memory/dt), half to even as Python rounds (MODELS.md 3); the scenario refuses L < 1."""
    return round(config.memory / dt)


def weights(order: float, n: int) -> list[float]:
    """Grunwald-Letnikov weights w_0..w_{n-1}."""
    w = [1.0]
    for j in range(1, n):
        w.append(w[-1] * (1.0 - (order + 1.0) / j))
    return w


def pack(config: Config, tissue, dt: float) -> Packed:
    """The model's parameters [k (N/m), c (N s^nu/m), dt^-nu, L, w_0 .. w_(L-1)] and state (one axis).

    L = :func:`taps`, the weights :func:`weights`; the state is the ring's write position, then
    L + 1 zeros (delta(i) = 0 for i < 0). ``dt`` is the timestep (s).
    """
    n = taps(config, dt)
    params = [config.stiffness, config.coefficient, dt ** -config.order, float(n), *weights(config.order, n)]
    return Packed(params, [0.0] * (n + 2))


@kernel
def derivative(P, p, S, s, delta):
    """Record delta(k); return D^nu delta(k)."""
    n = int(P[p + TAPS])
    size = n + 1
    at = int(S[s])
    S[s + 1 + at] = delta
    tail = S[s + 1 + (at + 1) % size]  # delta(k - L)
    total = 0.0
    for j in range(n):
        total += P[p + WEIGHTS + j] * (S[s + 1 + (at - j) % size] - tail)
    S[s] = float((at + 1) % size)
    return P[p + SCALE] * total


@kernel
def force(P, p, S, s, delta, rate, a):
    """F = k delta + c D^nu delta + a (N), D^nu the held-tail Grunwald-Letnikov derivative.

    MODELS.md section 3, ``fractional``; :func:`derivative` records delta(k) in the history.
    ``delta`` is the deformation (m), ``rate`` its rate (m/s), ``a`` the active force (N); ``rate``
    is not used.
    """
    return P[p + STIFFNESS] * delta + P[p + COEFFICIENT] * derivative(P, p, S, s, delta) + a
