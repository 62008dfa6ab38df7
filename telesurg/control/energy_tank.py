"""The two-layer approach: a transparency layer under an energy tank on each side (MODELS.md 9.3).

Franken, Stramigioli, Misra, Secchi and Macchelli, IEEE TRO 2011. The transparency layer asks for a
coupling torque tau_d (P+d, ``base = "pd"``, or force reflection, ``"pf"``); the passivity layer pays for
it from the side's tank H. At step k, in this order::

    send:    e = rho max(H - H_max, 0);  H -= e;  S += e        (the packet carries S, cumulative)
    receive: H += S_held - R;  R = S_held                        (each joule credited once)
    pay:     p = dt tau_d . q';  s = (H - H_min) / p if p > 0 and H - p < H_min, else 1
             tau_c = s tau_d;  H -= dt tau_c . q';  tau = g + tau_c

so H never goes below H_min: the passivity violation of MODELS.md 9.1 is max_k (H_min - H(k+1)).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from telesurg.config import Gain, spec
from telesurg.control.base import (
    Gravity,
    Packed,
    SideContext,
    gravity_compensation,
    gravity_theta,
    keep_book,
    measured_torque,
    per_joint,
    tank_exchange,
    tank_outgoing,
    tank_scale,
)
from telesurg.kernel import kernel
from telesurg.layout import (
    B_ALLOWANCE,
    B_IN,
    B_TANK,
    BOOK,
    SIDE_DQ,
    SIDE_HELD,
    SIDE_LAW_P,
    SIDE_LAW_S,
    SIDE_N,
    SIDE_OUT,
    SIDE_Q,
    SIDE_SCRATCH,
    SIDE_TAU,
)

NAME = "energy_tank"
CODE = 8
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = False
MIN_DELAY_STEPS = 0
ENERGY_BOOK = True
TANK = True


@dataclass(frozen=True)
class Config:
    """The ``[controller.energy_tank]`` keys (MODELS.md section 9.3).

    ``base`` ("pd" or "pf"), ``stiffness`` K (N m/rad), ``damping`` B (N m s/rad), ``tank_initial``
    H_0, ``tank_min`` H_min and ``tank_max`` H_max (J), ``transfer`` rho (per packet, 0 < rho <= 1)
    and ``gravity``; refused unless 0 <= H_min < H_0 <= H_max.
    """

    base: Literal["pd", "pf"] = spec("pd", doc="the transparency layer: P+d both ways (\"pd\"), or the slave's "
                                               "P+d and the tissue's force reflected to the master (\"pf\")")
    stiffness: Gain = spec(100.0, "N m/rad", gt=0.0, doc="K of the desired coupling")
    damping: Gain = spec(20.0, "N m s/rad", gt=0.0, doc="B, each side's damping in the desired coupling")
    tank_initial: float = spec(0.5, "J", gt=0.0, doc="H_0, each tank at t = 0")
    tank_min: float = spec(0.01, "J", ge=0.0, doc="H_min: a desired torque that would take H below it is scaled down")
    tank_max: float = spec(1.0, "J", gt=0.0, doc="H_max: a fraction of the energy above it goes to the other side")
    transfer: float = spec(0.05, "", gt=0.0, le=1.0, doc="rho: the fraction of H - H_max sent in each packet")
    gravity: Gravity = spec("estimate", doc="gravity compensation g_i: theta_hat0, the true theta, or none")


# Parameters: side, dt, base (0 pd, 1 pf), H_0, H_min, H_max, rho, K (n), B (n), then theta_g
SIDE, DT, BASE, H0, HMIN, HMAX, RHO, JOINTS = range(8)
# State: the energy book (its tank entry is H), then S (sent, cumulative) and R (credited)
SENT, CREDITED = BOOK, BOOK + 1


def pack(config: Config, side: SideContext) -> Packed:
    """One side's parameters and initial state (the law-module protocol of telesurg.control.base).

    Parameters [side (0 master, 1 slave), dt (s), base (0 pd, 1 pf), H_0, H_min, H_max (J), rho,
    K (n, N m/rad), B (n, N m s/rad), theta_g]; state: the energy book with its tank H = H_0 and
    allowance H_0 - H_min, then S and R (J), both 0.
    """
    n = side.n
    params = [0.0 if side.side == "master" else 1.0, side.timestep, 1.0 if config.base == "pf" else 0.0,
              config.tank_initial, config.tank_min, config.tank_max, config.transfer,
              *per_joint(config.stiffness, n), *per_joint(config.damping, n), *gravity_theta(config.gravity, side)]
    state = [0.0] * (BOOK + 2)
    state[B_TANK] = config.tank_initial
    state[B_ALLOWANCE] = config.tank_initial - config.tank_min
    return Packed(params, state)


def theta_logged(side: SideContext) -> int:
    """0: energy_tank logs no theta_hat."""
    return 0




@kernel
def message(U, port):
    """q_i (rad; the slave's tau_e = J^T F_e, N m, for "pf"), then S(k-1) + e(k) (J), then zeros to 2 n."""
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S])
    n, q, out = int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_OUT])
    if U[p + BASE] != 0.0 and U[p + SIDE] != 0.0:
        measured_torque(U, port, out)
    else:
        for j in range(n):
            U[out + j] = U[q + j]
    for j in range(n):
        U[out + n + j] = 0.0
    U[out + n] = U[s + SENT] + tank_outgoing(U, s, U[p + RHO], U[p + HMAX])


@kernel
def torque(U, port, xpos, xmat):
    """The two-layer torque tau_i = g_i + s tau_d,i (N m) at step k: MODELS.md section 9.3.

    Send and receive on the tank (:func:`telesurg.control.base.tank_exchange`), then the
    transparency layer's tau_d ("pd": K (q_j,held - q_i) - B q_i'; "pf" at the master:
    -tau_e,held - B q_m'), scaled by s (:func:`telesurg.control.base.tank_scale`) so that the tank
    stays at H_min or above; H -= dt tau_c . q' (J). Then the energy book on (tau_c, q'), with
    d = s B q'^2 summed over the joints, and the allowance H_0 - H_min + E_in + R - S.
    """
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S])
    n, q, dq, h, tau, g = (int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_DQ]),
                           int(U[port + SIDE_HELD]), int(U[port + SIDE_TAU]), int(U[port + SIDE_SCRATCH]))
    gravity_compensation(U, port, xpos, xmat, U, p + JOINTS + 2 * n, g)
    dt, stiffness, damping = U[p + DT], p + JOINTS, p + JOINTS + n
    tank_exchange(U, s, U[p + RHO], U[p + HMAX], s + SENT, s + CREDITED, U[h + n])  # send, then receive
    # the transparency layer's desired torque
    desired = g + n
    reflect = U[p + BASE] != 0.0 and U[p + SIDE] == 0.0
    asked = 0.0
    for j in range(n):
        v = U[dq + j]
        if reflect:
            U[desired + j] = -U[h + j] - U[damping + j] * v
        else:
            U[desired + j] = U[stiffness + j] * (U[h + j] - U[q + j]) - U[damping + j] * v
        asked += U[desired + j] * v
    # the passivity layer: scale it down so that H stays at or above H_min
    tank = U[s + B_TANK]
    scale = tank_scale(tank, U[p + HMIN], dt * asked)
    paid = 0.0
    dissipated = 0.0
    for j in range(n):
        v = U[dq + j]
        U[desired + j] = scale * U[desired + j]
        U[tau + j] = U[g + j] + U[desired + j]
        paid += U[desired + j] * v
        dissipated += scale * U[damping + j] * v * v
    U[s + B_TANK] = tank - dt * paid
    keep_book(U, port, dt, desired, dq, n, dissipated)
    U[s + B_ALLOWANCE] = U[p + H0] - U[p + HMIN] + U[s + B_IN] + U[s + CREDITED] - U[s + SENT]


def margin(config: Config, network: dict, scenario) -> float | None:
    """None: summary.json reports no stability margin for energy_tank (its tank's lowest level instead)."""
    return None
