"""Lawrence's four-channel architecture, with local force feedback (MODELS.md 9.4).

Lawrence, IEEE TRA 1993; Hashtrudi-Zaad and Salcudean, IJRR 2001. In velocity-domain operators
(C = C_v + C_p / s, a PD on position)::

    master: Z_m x_m' = F_h + F_cm,  F_cm = -C_m x_m' - C_4 x_s' + C_6 F_h - C_2 F_e
    slave:  Z_s x_s' = F_cs - F_e,  F_cs = -C_s x_s' + C_1 x_m' + C_3 F_h - C_5 F_e

Per joint, at step k, x_i = q_i (as every joint-space law couples them; with the transparent channels only
x_m - x_s enters), tau_h = J_m^T F_h, tau_e = J_s^T F_e::

    tau_c,m = -(Cm_v q_m' + Cm_p x_m) - (C4_v q_s',held + C4_p x_s,held) + C_6 tau_h - C_2 tau_e,held
    tau_c,s = -(Cs_v q_s' + Cs_p x_s) + (C1_v q_m',held + C1_p x_m,held) + C_3 tau_h,held - C_5 tau_e
    tau_i = g_i + tau_c,i

``transparent = true`` (the default) takes C_1 = Z_s + C_s, C_2 = 1 + C_6, C_3 = 1 + C_5 and C_4 = -(Z_m +
C_m) from the nominal model: each arm's own rigid-body model (``nominal = "rigid_body"``), Z_i x' = M_i(q_i)
a + C_i(q_i, q_i') v + b v driven by the other side's velocity v and acceleration a (the backward difference
of its q', sent with it), or a damper, Z_i = b (``"damper"``; b = ``nominal_damping``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from telesurg.arms import kernels as arm_kernels
from telesurg.config import Gain, spec
from telesurg.control.base import (
    BOOK,
    Gravity,
    Packed,
    SideContext,
    empty_book,
    gravity_compensation,
    gravity_theta,
    keep_book,
    measured_torque,
    per_joint,
)
from telesurg.kernel import kernel
from telesurg.layout import (
    SIDE_ARM,
    SIDE_DQ,
    SIDE_HELD,
    SIDE_LAW_P,
    SIDE_LAW_S,
    SIDE_N,
    SIDE_OUT,
    SIDE_Q,
    SIDE_SCRATCH,
    SIDE_TAU,
    SIDE_WORK,
)

NAME = "four_channel"
CODE = 9
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = False
MIN_DELAY_STEPS = 0
ENERGY_BOOK = True

#: The channels that ``transparent = true`` derives (giving one with it is refused).
DERIVED = ("c1_velocity", "c1_position", "c4_velocity", "c4_position", "c2", "c3")


@dataclass(frozen=True)
class Config:
    """The ``[controller.four_channel]`` keys (MODELS.md section 9.4).

    The local controllers C_m, C_s (``cm_velocity``, ``cs_velocity`` in N m s/rad; ``cm_position``,
    ``cs_position`` in N m/rad), the local force feedback C_5, C_6 (dimensionless), ``transparent``
    with its ``nominal`` model ("rigid_body" or "damper"), ``nominal_damping`` b (N m s/rad) and
    ``inertia`` alpha (in [0, 1)); with ``transparent = false`` only, the channels C_1, C_4 (as PDs)
    and C_2, C_3 (each 0 when unset); ``gravity``.
    """

    cm_velocity: Gain = spec(20.0, "N m s/rad", doc="Cm_v, the master's local controller: gain on q_m'")
    cm_position: Gain = spec(100.0, "N m/rad", doc="Cm_p, gain on x_m = q_m")
    cs_velocity: Gain = spec(20.0, "N m s/rad", doc="Cs_v, the slave's local controller: gain on q_s'")
    cs_position: Gain = spec(100.0, "N m/rad", doc="Cs_p, gain on x_s = q_s")
    c5: Gain = spec(0.0, "", doc="C_5, the slave's local force feedback (on tau_e)")
    c6: Gain = spec(0.0, "", doc="C_6, the master's local force feedback (on tau_h)")
    transparent: bool = spec(True, doc="derive C_1..C_4 from Lawrence's transparency conditions and the nominal "
                                       "model of the arms")
    nominal: Literal["rigid_body", "damper"] = spec(
        "rigid_body", doc="the nominal Z_i of transparent = true: each arm's own M(q) a + C(q, q') v + b v, or b v")
    nominal_damping: Gain = spec(0.0, "N m s/rad", ge=0.0, doc="b, the nominal damping of each joint in Z_m, Z_s")
    inertia: float = spec(0.5, "", ge=0.0, lt=1.0, doc="alpha: the share of the nominal M a fed forward (rigid_body)")
    c1_velocity: Gain | None = spec(None, "N m s/rad", doc="C1_v (transparent = false; unset: 0)")
    c1_position: Gain | None = spec(None, "N m/rad", doc="C1_p (transparent = false; unset: 0)")
    c4_velocity: Gain | None = spec(None, "N m s/rad", doc="C4_v (transparent = false; unset: 0)")
    c4_position: Gain | None = spec(None, "N m/rad", doc="C4_p (transparent = false; unset: 0)")
    c2: Gain | None = spec(None, "", doc="C_2, the tissue's force to the master (transparent = false; unset: 0)")
    c3: Gain | None = spec(None, "", doc="C_3, the hand's force to the slave (transparent = false; unset: 0)")
    gravity: Gravity = spec("estimate", doc="gravity compensation g_i: theta_hat0, the true theta, or none")


def channels(config: Config, n: int) -> dict[str, list[float]]:
    """Every channel's per-joint gains, those ``transparent`` derives included (MODELS.md 9.4)."""
    j = lambda value: per_joint(0.0 if value is None else value, n)  # noqa: E731
    out = {name: j(getattr(config, name)) for name in ("cm_velocity", "cm_position", "cs_velocity", "cs_position",
                                                        "c5", "c6")}
    if config.transparent:
        b = j(config.nominal_damping)
        out["c1_velocity"] = [z + c for z, c in zip(b, out["cs_velocity"])]
        out["c1_position"] = list(out["cs_position"])
        out["c4_velocity"] = [-(z + c) for z, c in zip(b, out["cm_velocity"])]
        out["c4_position"] = [-c for c in out["cm_position"]]
        out["c2"] = [1.0 + c for c in out["c6"]]
        out["c3"] = [1.0 + c for c in out["c5"]]
    else:
        out.update({name: j(getattr(config, name)) for name in DERIVED})
    return out


# Parameters: dt, rigid (1: the nominal rigid-body term), then per joint (n each): own_v, own_p, cross_v,
# cross_p, local, remote; then the arm's own theta (the nominal model), then theta_g.
#   tau_c = -(own_v q' + own_p x) + (cross_v v_held + cross_p x_held) + rigid (M a_held + C v_held)
#           + local tau_own + remote tau_held
#   master: own = C_m, cross = -C_4, local = C_6, remote = -C_2;  slave: own = C_s, cross = C_1, local = -C_5,
#   remote = C_3.
DT, RIGID, THETA_COUNT, JOINTS = 0, 1, 2, 3
OWN_V, OWN_P, CROSS_V, CROSS_P, LOCAL, REMOTE = range(6)
# State: the energy book, then whether a step has been taken (a(0) = 0) and q'(k-1) (n)
STARTED, PREVIOUS = BOOK, BOOK + 1



def pack(config: Config, side: SideContext) -> Packed:
    """One side's parameters and initial state (the law-module protocol of telesurg.control.base).

    Parameters [dt (s), alpha (the rigid-body nominal's inertia share, else 0), p, then per joint
    own_v, own_p, cross_v, cross_p, local, remote (n each), the arm's true theta (the nominal
    model), theta_g]: the master's own = C_m, cross = -C_4, local = C_6, remote = -C_2; the slave's
    own = C_s, cross = C_1, local = -C_5, remote = C_3 (:func:`channels`). State: an empty energy
    book, whether a step has been taken, and q'(k-1) (n).
    """
    n = side.n
    c = channels(config, n)
    if side.side == "master":
        rows = [c["cm_velocity"], c["cm_position"], [-v for v in c["c4_velocity"]],
                [-v for v in c["c4_position"]], c["c6"], [-v for v in c["c2"]]]
    else:
        rows = [c["cs_velocity"], c["cs_position"], c["c1_velocity"], c["c1_position"], [-v for v in c["c5"]],
                c["c3"]]
    rigid = config.inertia if config.transparent and config.nominal == "rigid_body" else 0.0
    params = ([side.timestep, rigid, float(len(side.true_theta))] + [v for row in rows for v in row]
              + list(side.true_theta) + list(gravity_theta(config.gravity, side)))
    return Packed(params, [*empty_book(), 0.0, *([0.0] * n)])


def theta_logged(side: SideContext) -> int:
    """0: four_channel logs no theta_hat."""
    return 0


def message_width(n: int, dim: int) -> int:
    """x_i, q_i', a_i, tau_meas (n each)."""
    return 4 * n


@kernel
def gain(U, p, n, which, j):
    """Joint j's value of the per-joint parameter row ``which`` (OWN_V, OWN_P, CROSS_V, CROSS_P, LOCAL, REMOTE)."""
    return U[p + JOINTS + which * n + j]


@kernel
def acceleration(U, port, j):
    """a_j(k) = (q_j'(k) - q_j'(k-1)) / dt, the backward difference (0 at k = 0)."""
    p, s, dq = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S]), int(U[port + SIDE_DQ])
    if U[s + STARTED] == 0.0:
        return 0.0
    return (U[dq + j] - U[s + PREVIOUS + j]) / U[p + DT]


@kernel
def message(U, port):
    """x_i = q_i (rad), q_i' (rad/s), a_i (rad/s^2), then tau_h (master) or tau_e (slave) = J^T F (N m)."""
    n, q, dq, out = int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_DQ]), int(U[port + SIDE_OUT])
    for j in range(n):
        U[out + j] = U[q + j]
        U[out + n + j] = U[dq + j]
        U[out + 2 * n + j] = acceleration(U, port, j)
    measured_torque(U, port, out + 3 * n)


@kernel
def torque(U, port, xpos, xmat):
    """tau_i = g_i + tau_c,i with Lawrence's four channels (N m) at step k: MODELS.md section 9.4.

    tau_c = -(own_v q' + own_p x) + (cross_v q'_held + cross_p x_held) + local tau_own +
    remote tau_held, with x = q and tau_own this side's measured J^T F (the parameter rows of
    :func:`pack`); the rigid-body nominal adds M_i(q_i) alpha a_held + C_i(q_i, q_i') q'_held, from
    the arm's true theta. Then the energy book on (tau_c, q'), with d = own_v q'^2 summed over the
    joints, and q'(k) kept for the next step's backward difference.
    """
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S])
    n, q, dq, h, tau, g = (int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_DQ]),
                           int(U[port + SIDE_HELD]), int(U[port + SIDE_TAU]), int(U[port + SIDE_SCRATCH]))
    theta = p + JOINTS + 6 * n
    gravity_compensation(U, port, xpos, xmat, U, theta + int(U[p + THETA_COUNT]), g)
    own, coupling, nominal, spare = g + n, g + 2 * n, g + 3 * n, g + 4 * n
    measured_torque(U, port, own)
    rigid = U[p + RIGID] > 0.0
    if rigid:  # the nominal model driven by the other side's motion: M(q) alpha a_held + C(q, q') v_held
        scaled = g + 5 * n
        for j in range(n):
            U[scaled + j] = U[p + RIGID] * U[h + 2 * n + j]
        arm_kernels.rigid_body(U, int(U[port + SIDE_ARM]), U, int(U[port + SIDE_WORK]), xpos, xmat, U, q, dq,
                               h + n, scaled, U, theta, nominal, spare)
    dissipated = 0.0
    for j in range(n):
        v, x = U[dq + j], U[q + j]
        damping = gain(U, p, n, OWN_V, j)
        U[coupling + j] = (-(damping * v + gain(U, p, n, OWN_P, j) * x)
                           + (gain(U, p, n, CROSS_V, j) * U[h + n + j] + gain(U, p, n, CROSS_P, j) * U[h + j])
                           + gain(U, p, n, LOCAL, j) * U[own + j] + gain(U, p, n, REMOTE, j) * U[h + 3 * n + j])
        if rigid:
            U[coupling + j] += U[nominal + j]
        U[tau + j] = U[g + j] + U[coupling + j]
        dissipated += damping * v * v
    keep_book(U, port, U[p + DT], coupling, dq, n, dissipated)
    for j in range(n):
        U[s + PREVIOUS + j] = U[dq + j]
    U[s + STARTED] = 1.0


def margin(config: Config, network: dict, scenario) -> float | None:
    """None: summary.json reports no stability margin for four_channel."""
    return None
