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
    """The ``[tissue.elastic]`` keys (MODELS.md section 3, ``elastic``): ``stiffness`` k (N/m)."""

    stiffness: float = spec(100.76, "N/m", gt=0.0, doc="k")


STIFFNESS = 0


def pack(config: Config, tissue, dt: float) -> Packed:
    """The model's parameters [k (N/m)] and its state (none); ``tissue`` and ``dt`` are not used."""
    return Packed([config.stiffness], [])


@kernel
def force(P, p, S, s, delta, rate, a):
    """F = k delta + a (N): MODELS.md section 3, ``elastic``.

    ``delta`` is the deformation (m), ``rate`` its rate (m/s), ``a`` the active force (N); algebraic
    (``rate`` unused, no state).
    """
    return P[p + STIFFNESS] * delta + a
