"""The paper's intent (Section 5): F*(t) = A sin(omega t) d, d applied per Cartesian component."""

from __future__ import annotations

import math

from telesurg.kernel import kernel

NAME = "sinusoid"
CODE = 0
AMPLITUDE, OMEGA, DIRECTION = 0, 1, 2


def pack(operator, dim: int = 2) -> list[float]:
    """The intent's parameters [A (N), omega (rad/s), d (dim components)] from ``[operator]``."""
    from telesurg.operator import spatial

    return [operator.intent_amplitude, operator.intent_omega, *spatial(operator.intent_direction, dim)]


@kernel
def intent(P, p, t, kh, dim, S, out):
    """F*(t) = A sin(omega t) d (N) into S[out:out+dim] at time t (s).

    NOTES.md eq. 5 (F_h* = 5 sin(0.1 t) N, each Cartesian component); MODELS.md section 5,
    ``sinusoid``. ``kh`` is not used.
    """
    value = P[p + AMPLITUDE] * math.sin(P[p + OMEGA] * t)
    for i in range(dim):
        S[out + i] = value * P[p + DIRECTION + i]
