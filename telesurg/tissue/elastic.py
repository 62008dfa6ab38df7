"""Linear spring (paper Table 1; MODELS.md 3): F = k delta + a. Algebraic."""

from __future__ import annotations

from dataclasses import dataclass

from telesurg.config import spec
from telesurg.kernel import kernel
from telesurg.tissue.base import Packed

NAME = "elastic"
CODE = 0


@dataclass(frozen=True)
class Config:
    stiffness: float = spec(100.76, "N/m", gt=0.0, doc="k")


STIFFNESS = 0


def pack(config: Config, tissue, dt: float) -> Packed:
    return Packed([config.stiffness], [])


@kernel
def force(P, p, S, s, delta, rate, a):
    return P[p + STIFFNESS] * delta + a
