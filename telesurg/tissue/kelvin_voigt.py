"""Spring and damper in parallel (paper Table 1; MODELS.md 3): F = k delta + b delta' + a. Algebraic."""

from __future__ import annotations

from dataclasses import dataclass

from telesurg.config import spec
from telesurg.kernel import kernel
from telesurg.tissue.base import Packed

NAME = "kelvin_voigt"
CODE = 1


@dataclass(frozen=True)
class Config:
    stiffness: float = spec(100.76, "N/m", gt=0.0, doc="k")
    damping: float = spec(30.76, "N s/m", gt=0.0, doc="b")


STIFFNESS, DAMPING = 0, 1


def pack(config: Config, tissue, dt: float) -> Packed:
    return Packed([config.stiffness, config.damping], [])


@kernel
def force(P, p, S, s, delta, rate, a):
    return P[p + STIFFNESS] * delta + P[p + DAMPING] * rate + a
