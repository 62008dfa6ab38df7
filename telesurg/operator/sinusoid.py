"""The paper's intent (Section 5): F*(t) = A sin(omega t) d, d applied per Cartesian component."""

from __future__ import annotations

import math

from telesurg.kernel import kernel

NAME = "sinusoid"
CODE = 0
AMPLITUDE, OMEGA, DX, DY = 0, 1, 2, 3


def pack(operator) -> list[float]:
    return [operator.intent_amplitude, operator.intent_omega, *operator.intent_direction]


@kernel
def intent(P, p, t, kh):
    value = P[p + AMPLITUDE] * math.sin(P[p + OMEGA] * t)
    return value * P[p + DX], value * P[p + DY]
