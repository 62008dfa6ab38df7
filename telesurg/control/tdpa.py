"""Time-domain passivity over the network, TDPN (MODELS.md 9.2).

Hannaford and Ryu, IEEE TRA 2002; Ryu, Kwon and Hannaford, IEEE TRA 2004; Ryu, Artigas and Preusche,
Mechatronics 2010; Artigas et al., IROS 2010 (position-based, drift-free PC). The network is the
two-port between the master's velocity and the slave's command position q_d; each side's passivity
observer keeps the energy book of MODELS.md 9.1 at its network port, and its passivity controller keeps
E_out(k) <= A(k), the other side's E_in in the packet it holds::

    slave (admittance type), step k:
        tau_s = g_s + K (q_d(k) - q_s) - B q_s'
        v = (q_m,held - q_d(k)) / dt ;  P' = -f_s . v ;  W = A_s - (E_out,s(k-1) + dt max(-P', 0))
        if P' < 0 and W < 0:  v = v + W / (dt |f_s|^2) f_s            (E_out,s(k) = A_s)
        q_d(k+1) = q_d(k) + dt v
    master (impedance type), step k:
        P' = f_fb . q_m' ;  W = A_m - (E_out,m(k-1) + dt max(-P', 0))
        beta = -W / (dt |q_m'|^2) if P' < 0, W < 0 and |q_m'| > v_th, else 0
        tau_m = g_m - f_fb - beta q_m' - B q_m'

f_s is the force at the slave's network port: tau_e = J_s^T F_e (``base = "pf"``) or K (q_d(k) - q_s)
(``"pp"``); the master's f_fb is the f_s of the packet it holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from telesurg.config import Gain, spec
from telesurg.control.base import (
    BOOK,
    Gravity,
    Packed,
    SideContext,
    empty_book,
    gravity_compensation,
    gravity_theta,
    held_allowance,
    keep_book,
    measured_torque,
    per_joint,
    squared_norm,
)
from telesurg.kernel import kernel
from telesurg.layout import (
    B_OUT,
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

NAME = "tdpa"
CODE = 7
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = False
MIN_DELAY_STEPS = 0
ENERGY_BOOK = True


@dataclass(frozen=True)
class Config:
    """The ``[controller.tdpa]`` keys (MODELS.md section 9.2).

    ``base`` ("pp": the slave returns its spring's force; "pf": the tissue's), ``stiffness`` K
    (N m/rad), ``damping`` B (N m s/rad), ``velocity_threshold`` v_th (rad/s) and ``gravity``.
    """

    base: Literal["pp", "pf"] = spec("pp", doc="the coupling under the PCs: the slave returns its spring's force "
                                               "K (q_d - q_s) (\"pp\") or the tissue's, J^T F_e (\"pf\")")
    stiffness: Gain = spec(100.0, "N m/rad", gt=0.0, doc="K, the slave's spring to its command q_d")
    damping: Gain = spec(20.0, "N m s/rad", gt=0.0, doc="B, each side's local damping")
    velocity_threshold: float = spec(0.0, "rad/s", ge=0.0, doc="v_th: the master's PC acts only above |q_m'| = v_th")
    gravity: Gravity = spec("estimate", doc="gravity compensation g_i: theta_hat0, the true theta, or none")


# Parameters: side (0 master, 1 slave), dt, base (0 pf, 1 pp), v_th, K (n), B (n), then theta_g
SIDE, DT, BASE, THRESHOLD, JOINTS = 0, 1, 2, 3, 4
# State: the energy book, then q_d (n; the master keeps n unused entries)


def pack(config: Config, side: SideContext) -> Packed:
    """One side's parameters and initial state (the law-module protocol of telesurg.control.base).

    Parameters [side (0 master, 1 slave), dt (s), base (0 pf, 1 pp), v_th (rad/s), K (n, N m/rad),
    B (n, N m s/rad), theta_g]; state: an empty energy book, then the slave's command
    q_d(0) = q_m(0) (n; unused on the master).
    """
    n = side.n
    params = [0.0 if side.side == "master" else 1.0, side.timestep, 1.0 if config.base == "pp" else 0.0,
              config.velocity_threshold, *per_joint(config.stiffness, n), *per_joint(config.damping, n),
              *gravity_theta(config.gravity, side)]
    return Packed(params, [*empty_book(), *side.master_q0])


def theta_logged(side: SideContext) -> int:
    """0: tdpa logs no theta_hat."""
    return 0


@kernel
def port_force(U, port, p, out):
    """f_s(k) into U[out:out+n]: the slave's force at its network port, known before its PC runs."""
    n, q = int(U[port + SIDE_N]), int(U[port + SIDE_Q])
    if U[p + BASE] == 0.0:
        measured_torque(U, port, out)
        return
    qd = int(U[port + SIDE_LAW_S]) + BOOK
    for j in range(n):
        U[out + j] = U[p + JOINTS + j] * (U[qd + j] - U[q + j])


@kernel
def message(U, port):
    """Master: q_m (rad). Slave: f_s (N m). Then zeros to 2 n."""
    p = int(U[port + SIDE_LAW_P])
    n, q, out = int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_OUT])
    if U[p + SIDE] == 0.0:
        for j in range(n):
            U[out + j] = U[q + j]
    else:
        port_force(U, port, p, out)
    for j in range(n):
        U[out + n + j] = 0.0


@kernel
def torque(U, port, xpos, xmat):
    """Each side's torque under its passivity controller (N m) at step k: MODELS.md section 9.2.

    Master (impedance type): P' = f_fb . q_m', W = A_m - (E_out,m(k-1) + dt max(-P', 0)),
    beta = -W / (dt q_m' . q_m') when P' < 0, W < 0 and the speed exceeds v_th (else 0), and
    tau_m = g_m - f_fb - beta q_m' - B q_m'. Slave (admittance type):
    tau_s = g_s + K (q_d(k) - q_s) - B q_s', with the command velocity v = (q_m,held - q_d(k)) / dt
    corrected along f_s when the port would put out more than its allowance, then
    q_d(k+1) = q_d(k) + dt v. Each keeps the energy book on its port (master: -f_fb - beta q_m',
    q_m', d = beta q_m' . q_m'; slave: f_s, v, d = -W / dt).
    """
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S])
    n, q, dq, h, tau, g = (int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_DQ]),
                           int(U[port + SIDE_HELD]), int(U[port + SIDE_TAU]), int(U[port + SIDE_SCRATCH]))
    gravity_compensation(U, port, xpos, xmat, U, p + JOINTS + 2 * n, g)
    dt, stiffness, damping = U[p + DT], p + JOINTS, p + JOINTS + n
    allowance = held_allowance(U, port)
    force, velocity = g + n, g + 2 * n
    if U[p + SIDE] == 0.0:  # the master: impedance-type PC on the held force
        power = 0.0
        for j in range(n):
            power += U[h + j] * U[dq + j]
        pc = allowance - (U[s + B_OUT] + dt * (-power if power < 0.0 else 0.0))
        speed2 = squared_norm(U, dq, n)
        beta = 0.0
        if power < 0.0 and pc < 0.0 and speed2 > 0.0 and math.sqrt(speed2) > U[p + THRESHOLD]:
            beta = -pc / (dt * speed2)
        for j in range(n):
            v = U[dq + j]
            U[force + j] = -U[h + j] - beta * v
            U[tau + j] = U[g + j] + U[force + j] - U[damping + j] * v
        keep_book(U, port, dt, force, dq, n, beta * speed2)
        return
    # the slave: admittance-type PC on the command velocity
    qd = s + BOOK
    port_force(U, port, p, force)
    for j in range(n):
        U[tau + j] = U[g + j] + U[stiffness + j] * (U[qd + j] - U[q + j]) - U[damping + j] * U[dq + j]
        U[velocity + j] = (U[h + j] - U[qd + j]) / dt
    power = 0.0
    for j in range(n):
        power -= U[force + j] * U[velocity + j]
    pc = allowance - (U[s + B_OUT] + dt * (-power if power < 0.0 else 0.0))
    dissipated = 0.0
    if power < 0.0 and pc < 0.0:
        c = pc / (dt * squared_norm(U, force, n))
        for j in range(n):
            U[velocity + j] += c * U[force + j]
        dissipated = -pc / dt
    keep_book(U, port, dt, force, velocity, n, dissipated)
    for j in range(n):
        U[qd + j] += dt * U[velocity + j]


def margin(config: Config, network: dict, scenario) -> float | None:
    """None: summary.json reports no stability margin for tdpa (its passivity violation instead)."""
    return None
