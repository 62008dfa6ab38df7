"""P+d with gravity compensation (MODELS.md 1; Nuno, Basanez, Ortega, Spong, IJRR 2009).

    tau_i = g_i + K (q_j,held - q_i) - B q_i'

Stable for any bounded delay when 4 B^2 > K^2 (T_f,max + T_b,max)^2: the
summary reports rho = 4 B^2 / (K^2 (a_f + a_b)^2), a_f and a_b the largest
sample ages of the run (rho > 1: inside the sufficient condition).
"""

from __future__ import annotations

from dataclasses import dataclass

from telesurg.config import spec
from telesurg.control.base import Gravity, Packed, SideContext, gravity_theta
from telesurg.dynamics import gravity_terms
from telesurg.kernel import kernel

NAME = "pd"
CODE = 1
LOGS_THETA_HAT = False


@dataclass(frozen=True)
class Config:
    stiffness: float = spec(100.0, "N m/rad", gt=0.0, doc="K")
    damping: float = spec(20.0, "N m s/rad", gt=0.0, doc="B")
    gravity: Gravity = spec("estimate", doc="gravity compensation g_i: theta_hat0, the true theta, or none")


STIFFNESS, DAMPING, G_OVER_L1, THETA_G = 0, 1, 2, 3
PARAMS = 5


def pack(config: Config, side: SideContext) -> Packed:
    return Packed([config.stiffness, config.damping, side.g_over_l1, *gravity_theta(config.gravity, side)], [])


@kernel
def message(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3):
    """q_i (rad)."""
    return q1, q2, 0.0, 0.0


@kernel
def torque(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3):
    g1, g2 = gravity_terms(q1, q2, P[p + THETA_G], P[p + THETA_G + 1], P[p + G_OVER_L1])
    k, b = P[p + STIFFNESS], P[p + DAMPING]
    return g1 + k * (h0 - q1) - b * dq1, g2 + k * (h1 - q2) - b * dq2


def margin(config: Config, network: dict, scenario) -> float | None:
    """rho = 4 B^2 / (K^2 (a_f + a_b)^2); None when no sample was ever late (infinite)."""
    ages = network["forward"]["max_age"] + network["backward"]["max_age"]
    if ages <= 0.0:
        return None
    return 4.0 * config.damping ** 2 / (config.stiffness ** 2 * ages ** 2)
