"""Hunt-Crossley non-linear contact (MODELS.md 3; Hunt and Crossley 1975).

The force::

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
    """The ``[tissue.hunt_crossley]`` keys (MODELS.md section 3, ``hunt_crossley``).

    ``stiffness`` k (N/m^n), ``damping`` lambda (N s/m^(n+1)) and ``exponent`` n (dimensionless).
    """

    stiffness: float = spec(3000.0, "N/m^n", gt=0.0, doc="k")
    damping: float = spec(1350.0, "N s/m^(n+1)", ge=0.0, doc="lambda")
    exponent: float = spec(1.5, "", gt=0.0, le=10.0, doc="n")


STIFFNESS, DAMPING, EXPONENT = 0, 1, 2


def pack(config: Config, tissue, dt: float) -> Packed:
    """The model's parameters [k (N/m^n), lambda (N s/m^(n+1)), n] and its state (none)."""
    return Packed([config.stiffness, config.damping, config.exponent], [])


@kernel
def force(P, p, S, s, delta, rate, a):
    """``F = k |delta|^n sign(delta) + lambda |delta|^n delta' + a`` (N): MODELS.md section 3, ``hunt_crossley``.

    Hunt and Crossley 1975. ``delta`` is the deformation (m), ``rate`` its rate (m/s), ``a`` the
    active force (N); algebraic, no state.
    """
    power = abs(delta) ** P[p + EXPONENT]
    sign = 1.0 if delta > 0.0 else (-1.0 if delta < 0.0 else 0.0)
    return P[p + STIFFNESS] * power * sign + P[p + DAMPING] * power * rate + a
