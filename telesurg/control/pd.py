"""P+d with gravity compensation (MODELS.md 1; Nuno, Basanez, Ortega, Spong, IJRR 2009).

::

    tau_i = g_i + K (q_j,held - q_i) - B q_i'

per joint, on any arm; g_i = G(q_i; theta_g) from the arm's own model
(telesurg.control.base.gravity_compensation). Stable for any bounded delay
when 4 B^2 > K^2 (T_f,max + T_b,max)^2: the summary reports rho = 4 B^2 /
(K^2 (a_f + a_b)^2), a_f and a_b the largest sample ages of the run (rho > 1:
inside the sufficient condition).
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

NAME = "pd"
CODE = 1
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = False
MIN_DELAY_STEPS = 0
ENERGY_BOOK = True  # MODELS.md 9.1: port (tau_c, q'), d = B |q'|^2


@dataclass(frozen=True)
class Config:
    """The ``[controller.pd]`` keys (MODELS.md section 1, ``pd``).

    ``stiffness`` K (N m/rad) and ``damping`` B (N m s/rad), each one number for every joint or a
    list of n; ``gravity``, the compensation g_i ("estimate", "true" or "none").
    """

    stiffness: Gain = spec(100.0, "N m/rad", gt=0.0, doc="K (one for every joint, or one per joint)")
    damping: Gain = spec(20.0, "N m s/rad", gt=0.0, doc="B (one for every joint, or one per joint)")
    gravity: Gravity = spec("estimate", doc="gravity compensation g_i: theta_hat0, the true theta, or none")


# Parameters: dt, K (n), B (n), then theta_g. State: the energy book.
DT, STIFFNESS = 0, 1


def pack(config: Config, side: SideContext) -> Packed:
    """One side's parameters and initial state (the law-module protocol of telesurg.control.base).

    Parameters [dt (s), K (n, N m/rad), B (n, N m s/rad), theta_g]; state: an empty energy book
    (MODELS.md section 9.1).
    """
    n = side.n
    return Packed([side.timestep, *per_joint(config.stiffness, n), *per_joint(config.damping, n),
                   *gravity_theta(config.gravity, side)], empty_book())


def theta_logged(side: SideContext) -> int:
    """0: P+d logs no theta_hat."""
    return 0


@kernel
def message(U, port):
    """q_i (rad), then zeros to 2 n."""
    n, q, out = int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_OUT])
    for j in range(n):
        U[out + j] = U[q + j]
        U[out + n + j] = 0.0


@kernel
def torque(U, port, xpos, xmat):
    """tau_i = g_i + K (q_j,held - q_i) - B q_i' (N m) into the side's torque row: MODELS.md section 1, ``pd``.

    Then one step of the energy book on the port (tau_c = tau_i - g_i, q_i'), with d = B q_i'^2
    summed over the joints (MODELS.md section 9.1).
    """
    p = int(U[port + SIDE_LAW_P])
    n, q, dq, h, tau, g = (int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_DQ]),
                           int(U[port + SIDE_HELD]), int(U[port + SIDE_TAU]), int(U[port + SIDE_SCRATCH]))
    gravity_compensation(U, port, xpos, xmat, U, p + STIFFNESS + 2 * n, g)
    coupling = g + n
    dissipated = 0.0
    for j in range(n):
        k, b, v = U[p + STIFFNESS + j], U[p + STIFFNESS + n + j], U[dq + j]
        U[tau + j] = U[g + j] + k * (U[h + j] - U[q + j]) - b * v
        U[coupling + j] = k * (U[h + j] - U[q + j]) - b * v
        dissipated += b * v * v
    keep_book(U, port, U[p + DT], coupling, dq, n, dissipated)


def margin(config: Config, network: dict, scenario) -> float | None:
    """rho = 4 B^2 / (K^2 (a_f + a_b)^2), the least over the joints; None when no sample was ever late."""
    ages = network["forward"]["max_age"] + network["backward"]["max_age"]
    if ages <= 0.0:
        return None
    stiffness, damping = config.stiffness, config.damping
    n = max(len(v) if isinstance(v, tuple) else 1 for v in (stiffness, damping))
    return smallest([4.0 * b ** 2 / (k ** 2 * ages ** 2)
                     for k, b in zip(per_joint(stiffness, n), per_joint(damping, n))])
