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
    """The ``[tissue.kelvin_voigt]`` keys (MODELS.md section 3, ``kelvin_voigt``).

    ``stiffness`` k (N/m) and ``damping`` b (N s/m).
    """

    stiffness: float = spec(100.76, "N/m", gt=0.0, doc="k")
    damping: float = spec(30.76, "N s/m", gt=0.0, doc="b")


STIFFNESS, DAMPING = 0, 1


def pack(config: Config, tissue, dt: float) -> Packed:
    """The model's parameters [k (N/m), b (N s/m)] and its state (none); ``tissue`` and ``dt`` are not used."""
    return Packed([config.stiffness, config.damping], [])


@kernel
def force(P, p, S, s, delta, rate, a):
    """F = k delta + b delta' + a (N): MODELS.md section 3, ``kelvin_voigt``.

    ``delta`` is the deformation (m), ``rate`` its rate (m/s), ``a`` the active force (N);
    algebraic, no state.
    """
    return P[p + STIFFNESS] * delta + P[p + DAMPING] * rate + a
