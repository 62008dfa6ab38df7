"""PD with passivising dissipation (MODELS.md 1; Lee and Spong, IEEE TRO 2006).

    tau_i = g_i - K_v (q_i' - q_j',held) - (K_dis + P_eps) q_i' - K_P (q_i - q_j,held)

K_dis defaults to the passivity limit (T_f + T_b)/2 K_P from the configured
base delays; the summary's margin is K_dis over that limit (>= 1: passive).
"""

from __future__ import annotations

from dataclasses import dataclass

from telesurg.config import spec
from telesurg.control.base import Gravity, Packed, SideContext, gravity_theta
from telesurg.dynamics import gravity_terms
from telesurg.kernel import kernel

NAME = "passive_pd"
CODE = 2
LOGS_THETA_HAT = False


@dataclass(frozen=True)
class Config:
    stiffness: float = spec(100.0, "N m/rad", gt=0.0, doc="K_P")
    velocity_gain: float = spec(5.0, "N m s/rad", gt=0.0, doc="K_v")
    dissipation: float | None = spec(
        None, "N m s/rad", ge=0.0, doc="K_dis; derived: (T_f + T_b)/2 K_P from the base delays")
    extra_damping: float = spec(1.0, "N m s/rad", gt=0.0, doc="P_eps")
    gravity: Gravity = spec("estimate", doc="gravity compensation g_i: theta_hat0, the true theta, or none")


STIFFNESS, VELOCITY_GAIN, DAMPING, G_OVER_L1, THETA_G = 0, 1, 2, 3, 4
PARAMS = 6


def passivity_limit(config: Config, forward_delay: float, backward_delay: float) -> float:
    """(T_f + T_b)/2 K_P (N m s/rad)."""
    return (forward_delay + backward_delay) / 2.0 * config.stiffness


def dissipation(config: Config, side: SideContext) -> float:
    if config.dissipation is not None:
        return config.dissipation
    return passivity_limit(config, side.forward_delay, side.backward_delay)


def pack(config: Config, side: SideContext) -> Packed:
    damping = dissipation(config, side) + config.extra_damping
    return Packed([config.stiffness, config.velocity_gain, damping, side.g_over_l1,
                   *gravity_theta(config.gravity, side)], [])


@kernel
def message(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3):
    """(q_i, q_i') (rad, rad/s)."""
    return q1, q2, dq1, dq2


@kernel
def torque(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3):
    g1, g2 = gravity_terms(q1, q2, P[p + THETA_G], P[p + THETA_G + 1], P[p + G_OVER_L1])
    kp, kv, damping = P[p + STIFFNESS], P[p + VELOCITY_GAIN], P[p + DAMPING]
    tau1 = g1 - kv * (dq1 - h2) - damping * dq1 - kp * (q1 - h0)
    tau2 = g2 - kv * (dq2 - h3) - damping * dq2 - kp * (q2 - h1)
    return tau1, tau2


def margin(config: Config, network: dict, scenario) -> float | None:
    """K_dis / ((T_f + T_b)/2 K_P); None when the limit is zero (no delay: infinite)."""
    c = scenario.channel
    limit = passivity_limit(config, c.forward_delay, c.backward_delay)
    if limit <= 0.0:
        return None
    value = config.dissipation if config.dissipation is not None else limit
    return value / limit
