"""Hunt-Crossley non-linear contact (MODELS.md 3; Hunt and Crossley 1975).

    F = k |delta|^n sign(delta) + lambda |delta|^n delta' + a        algebraic

Defaults are of the order fitted to soft tissue indentation (k 3000 N/m^1.5,
lambda 1350 N s/m^2.5, n 1.5).
"""

from __future__ import annotations

from dataclasses import dataclass

from telesurg.config import spec
from telesurg.kernel import kernel
from telesurg.tissue.base import Packed

NAME = "hunt_crossley"
CODE = 4


@dataclass(frozen=True)
class Config:
    stiffness: float = spec(3000.0, "N/m^n", gt=0.0, doc="k")
    damping: float = spec(1350.0, "N s/m^(n+1)", ge=0.0, doc="lambda")
    exponent: float = spec(1.5, "", gt=0.0, le=10.0, doc="n")


STIFFNESS, DAMPING, EXPONENT = 0, 1, 2


def pack(config: Config, tissue, dt: float) -> Packed:
    return Packed([config.stiffness, config.damping, config.exponent], [])


@kernel
def force(P, p, S, s, delta, rate, a):
    power = abs(delta) ** P[p + EXPONENT]
    sign = 1.0 if delta > 0.0 else (-1.0 if delta < 0.0 else 0.0)
    return P[p + STIFFNESS] * power * sign + P[p + DAMPING] * power * rate + a
