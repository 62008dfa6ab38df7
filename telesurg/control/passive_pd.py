"""PD with passivising dissipation (MODELS.md 1; Lee and Spong, IEEE TRO 2006).

::

    tau_i = g_i - K_v (q_i' - q_j',held) - (K_dis + P_eps) q_i' - K_P (q_i - q_j,held)

per joint, on any arm. K_dis defaults to the passivity limit (T_f + T_b)/2 K_P
from the configured base delays; the summary's margin is K_dis over that
limit (>= 1: passive).
"""

from __future__ import annotations

from dataclasses import dataclass

from telesurg.config import Gain, spec
from telesurg.control.base import (
    Gravity,
    Packed,
    SideContext,
    empty_book,
    gravity_compensation,
    gravity_theta,
    keep_book,
    per_joint,
    smallest,
)
from telesurg.kernel import kernel
from telesurg.layout import SIDE_DQ, SIDE_HELD, SIDE_LAW_P, SIDE_N, SIDE_OUT, SIDE_Q, SIDE_SCRATCH, SIDE_TAU

NAME = "passive_pd"
CODE = 2
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = False
MIN_DELAY_STEPS = 0
ENERGY_BOOK = True  # MODELS.md 9.1: port (tau_c, q'), d = (K_dis + P_eps) |q'|^2


@dataclass(frozen=True)
class Config:
    """The ``[controller.passive_pd]`` keys (MODELS.md section 1, ``passive_pd``).

    ``stiffness`` K_P (N m/rad), ``velocity_gain`` K_v, ``dissipation`` K_dis (unset: the passivity
    limit (T_f + T_b)/2 K_P) and ``extra_damping`` P_eps (N m s/rad), each one number or one per
    joint; ``gravity``, the compensation g_i.
    """

    stiffness: Gain = spec(100.0, "N m/rad", gt=0.0, doc="K_P (one for every joint, or one per joint)")
    velocity_gain: Gain = spec(5.0, "N m s/rad", gt=0.0, doc="K_v")
    dissipation: Gain | None = spec(
        None, "N m s/rad", ge=0.0, doc="K_dis; derived: (T_f + T_b)/2 K_P from the base delays")
    extra_damping: Gain = spec(1.0, "N m s/rad", gt=0.0, doc="P_eps")
    gravity: Gravity = spec("estimate", doc="gravity compensation g_i: theta_hat0, the true theta, or none")


# Parameters: dt, then K_P (n), K_v (n), K_dis + P_eps (n), then theta_g. State: the energy book.
DT, GAINS = 0, 1


def passivity_limit(config: Config, forward_delay: float, backward_delay: float, n: int = 1) -> list[float]:
    """(T_f + T_b)/2 K_P (N m s/rad), per joint."""
    return [(forward_delay + backward_delay) / 2.0 * k for k in per_joint(config.stiffness, n)]


def dissipation(config: Config, side: SideContext) -> list[float]:
    """K_dis per joint (N m s/rad): the configured value, else the passivity limit (T_f + T_b)/2 K_P
    from the configured base delays (MODELS.md section 1, ``passive_pd``).
    """
    if config.dissipation is not None:
        return per_joint(config.dissipation, side.n)
    return passivity_limit(config, side.forward_delay, side.backward_delay, side.n)


def pack(config: Config, side: SideContext) -> Packed:
    """One side's parameters and initial state (the law-module protocol of telesurg.control.base).

    Parameters [dt (s), K_P (n, N m/rad), K_v (n, N m s/rad), K_dis + P_eps (n, N m s/rad),
    theta_g]; state: an empty energy book (MODELS.md section 9.1).
    """
    n = side.n
    damping = [d + e for d, e in zip(dissipation(config, side), per_joint(config.extra_damping, n))]
    return Packed([side.timestep, *per_joint(config.stiffness, n), *per_joint(config.velocity_gain, n), *damping,
                   *gravity_theta(config.gravity, side)], empty_book())


def theta_logged(side: SideContext) -> int:
    """0: passive_pd logs no theta_hat."""
    return 0


@kernel
def message(U, port):
    """(q_i, q_i') (rad, rad/s)."""
    n, q, dq, out = int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_DQ]), int(U[port + SIDE_OUT])
    for j in range(n):
        U[out + j] = U[q + j]
        U[out + n + j] = U[dq + j]


@kernel
def torque(U, port, xpos, xmat):
    """tau_i = g_i - K_v (q_i' - q_j',held) - (K_dis + P_eps) q_i' - K_P (q_i - q_j,held), N m.

    MODELS.md section 1, ``passive_pd`` (Lee and Spong 2006). Then one step of the energy book on
    the port (tau_c, q_i'), with d = (K_dis + P_eps) q_i'^2 summed over the joints (MODELS.md
    section 9.1).
    """
    p = int(U[port + SIDE_LAW_P])
    n, q, dq, h, tau, g = (int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_DQ]),
                           int(U[port + SIDE_HELD]), int(U[port + SIDE_TAU]), int(U[port + SIDE_SCRATCH]))
    a = p + GAINS
    gravity_compensation(U, port, xpos, xmat, U, a + 3 * n, g)
    coupling = g + n
    dissipated = 0.0
    for j in range(n):
        kp, kv, damping = U[a + j], U[a + n + j], U[a + 2 * n + j]
        v = U[dq + j]
        U[tau + j] = U[g + j] - kv * (v - U[h + n + j]) - damping * v - kp * (U[q + j] - U[h + j])
        U[coupling + j] = -kv * (v - U[h + n + j]) - damping * v - kp * (U[q + j] - U[h + j])
        dissipated += damping * v * v
    keep_book(U, port, U[p + DT], coupling, dq, n, dissipated)


def margin(config: Config, network: dict, scenario) -> float | None:
    """K_dis / ((T_f + T_b)/2 K_P), the least over the joints; None when the limit is zero (no delay)."""
    c = scenario.channel
    n = max(len(v) if isinstance(v, tuple) else 1 for v in (config.stiffness, config.dissipation or 0.0))
    limits = passivity_limit(config, c.forward_delay, c.backward_delay, n)
    if min(limits) <= 0.0:
        return None
    values = per_joint(config.dissipation, n) if config.dissipation is not None else limits
    return smallest([v / limit for v, limit in zip(values, limits)])
