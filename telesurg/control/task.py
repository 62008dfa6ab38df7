"""Task-space teleoperation, written once for its laws (MODELS.md sections 8 and 9.6).

The master (an MTM-class console) and the slave (a PSM-class instrument) are coupled at their tips,
not joint to joint, so their joint counts may differ. This module holds what the three laws share,
in kernel form (telesurg.kernel):

- :func:`sense_side`: each step, a side's tip rotation R, its geometric Jacobian J (6 x n, from the
  step's joint axes and anchors: MuJoCo's mj_jacSite), its angular velocity and its mass matrix M
  (MuJoCo's ``mjData.M`` of the step), into the side's task workspace;
- the dVRK mapping at the slave (:func:`slave_mapping`): relative, scaled, clutched translation,
  absolute (or relative) orientation, the gripper to the jaw;
- the slave's operational-space control (:func:`slave_torque`, Khatib 1987, with a damped-least-
  squares term), and the master's rendering of F_m through J_m^T (:func:`master_torque`);
- the architectures' messages and force laws (``KIND``: task_pf, task_pp, task_wave, and the passivity
  laws of MODELS.md 9.6: task_tdpa's PCs, task_tank's tanks, task_mmt's model, task_four_channel's
  channels), each keeping the energy book at its network's ports;
- the hand's hold on the handle's orientation (:func:`hand_torque`) and the task metrics.

The law files ``task_*.py`` are this module with their ``KIND`` and their keys.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from telesurg.arms import chain
from telesurg.arms.kernels import mat_to_quat
from telesurg.config import spec
from telesurg.control.base import (
    Gravity,
    Packed,
    SideContext,
    gravity_compensation,
    gravity_theta,
    held_allowance,
    keep_book,
    squared_norm,
    tank_exchange,
    tank_outgoing,
    tank_scale,
)
from telesurg.control.mmt import E_NORMAL, E_REST, E_SAMPLES, E_THETA, ESTIMATOR, estimate, initial_estimator
from telesurg.kernel import kernel
from telesurg.layout import (
    B_ALLOWANCE,
    B_IN,
    B_OUT,
    B_TANK,
    BOOK,
    H_DT,
    H_R_FE,
    H_R_TASK,
    H_STEP,
    SIDE_ARM,
    SIDE_DQ,
    SIDE_HELD,
    SIDE_LAW_P,
    SIDE_LAW_S,
    SIDE_MEASURED,
    SIDE_N,
    SIDE_OUT,
    SIDE_Q,
    SIDE_SCRATCH,
    SIDE_TASK,
    SIDE_TAU,
    SIDE_TIP,
    SIDE_TIPV,
    SIDE_WORK,
    TASK_MESSAGE,
    TASK_ROW_FIELDS,
    TASK_ZERO_WAVE,
)
from telesurg.linalg import cholesky, cholesky_solve
from telesurg.operator.waypoints import target as waypoint_target

PF, PP, WAVE, TDPA, TANK, MMT, FOUR = 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0  # TDPA, TANK: force reflection under
# a PC or a tank; MMT: the master renders the slave's model of the tissue; FOUR: Lawrence's four channels
# (MODELS.md 9.6)

# -- the messages (both directions padded to MESSAGE) -----------------------------------------------
# master -> slave: the wave u_m (task_wave, else 0), p_m, R_m (row-major), v_m, w_m, c(k), grip angle
F_WAVE, F_P, F_R, F_V, F_W, F_CLUTCH, F_GRIP = 0, 3, 6, 15, 18, 21, 22
# slave -> master: the wave v_s, p_s, R_s, F_e, the anchors a_s and a_m, the slave's release epoch
B_WAVE, B_P, B_R, B_FE, B_AS, B_AM, B_EPOCH = 0, 3, 6, 15, 18, 21, 24
M_SENT = 25  # both directions: task_tank's cumulative energy sent S (MODELS.md 9.6), else 0
M_MODEL = 26  # slave -> master, task_mmt: [valid, k, b, z_0, n (3)] (MODELS.md 9.6), else 0
M_HAND = M_VELOCITY = 26  # task_four_channel: the master's F_h (3), the slave's tip velocity (3)
MESSAGE, ZERO_WAVE = TASK_MESSAGE, TASK_ZERO_WAVE

# -- a side's task workspace (U[port + SIDE_TASK]) --------------------------------------------------
# the rcm site and the shaft's slide joint (-1: none; written by telesurg.engine.components.fill), the
# RCM drift of the step, R (9), w (3), the chain mask (n: 1 on the joints from the root to the tip)
W_RCM, W_SHAFT, W_DRIFT, W_R, W_OMEGA, W_CHAIN = 0, 1, 2, 3, 12, 15


def w_j(n):  # J, 6 x n row-major
    """The offset of J (6 x n, row-major) in a side's task workspace: after the chain mask of n entries."""
    return W_CHAIN + n


def workspace_size(n: int) -> int:
    """R, w, the chain mask, J (6 n), M (n^2), M's index map (n^2), X = M^-1 J^T (6 n), A (36),
    f (6), y (n), g (n), the rcm site."""
    return W_CHAIN + n + 6 * n + 2 * n * n + 6 * n + 36 + 6 + 2 * n


@kernel
def ws(U, port, which, n):
    """Offset of a workspace block: 0 J, 1 M, 2 the map, 3 X, 4 A, 5 f, 6 y, 7 g."""
    t = int(U[port + SIDE_TASK])
    at = t + W_CHAIN + n
    if which == 0:
        return at
    at += 6 * n
    if which == 1:
        return at
    at += n * n
    if which == 2:
        return at
    at += n * n
    if which == 3:
        return at
    at += 6 * n
    if which == 4:
        return at
    at += 36
    if which == 5:
        return at
    at += 6
    if which == 6:
        return at
    return at + n


WJ, WM, WMAP, WX, WA, WF, WY, WG = range(8)

# -- parameters ---------------------------------------------------------------------------------
(P_SIDE, P_KIND, P_DT, P_SCALE, P_KF, P_FEEDBACK, P_RELATIVE) = range(7)
P_REG = 7  # R, 9 row-major
(P_KP, P_DP, P_KO, P_DO, P_MU, P_BN, P_KJ, P_BJ, P_BM, P_KG, P_BG, P_KM, P_BC, P_WB, P_WKP, P_WKD, P_SQRT_2B,
 P_SQRT_2_OVER_B, P_GRIPPER_SCALE, P_GRIP_JOINT, P_JAW_JOINT, P_KR, P_BR,
 P_A_HOME, P_A_CLUTCH, P_A_GRIP, P_A_ROT, P_A_THETA, P_VTH, P_H0, P_HMIN, P_HMAX, P_RHO, P_FORGET, P_CONTACT,
 P_MIN_SAMPLES, P_CMV, P_CMP, P_CSV, P_CSP, P_C1V, P_C1P, P_C4V, P_C4P, P_C2, P_C3, P_C5, P_C6) = range(16, 64)
FIXED = 64

# -- state (one layout for both sides), after the energy book (MODELS.md 9.1, 9.6) -------------------
(S_STARTED, S_AM, S_AS, S_RALIGN, S_PSTAR, S_RSTAR, S_VSTAR, S_WSTAR, S_CPREV, S_EPOCH, S_XD, S_JAW, S_RM0,
 S_PRESSES, S_LIVE_CLUTCH, S_SENT, S_CREDITED) = (BOOK + v for v in (0, 1, 4, 7, 16, 19, 28, 31, 34, 35, 36, 39,
                                                                  40, 49, 50, 51, 52))
S_ESTIMATOR = BOOK + 53  # task_mmt's estimator block (telesurg.control.mmt's E_* layout)
STATE = S_ESTIMATOR + ESTIMATOR  # S_LIVE_CLUTCH: the pedal as a person presses it live (telesurg.teleop; the python
# engine writes it); S_XD: task_wave's x_d, task_tdpa's command p_d; S_SENT, S_CREDITED: task_tank's S and R

# -- the row's task block (U[H_R_TASK] + ...) ----------------------------------------------------
(R_TARGET, R_TARGET_QUAT, R_ORIENTATION, R_FEEDBACK, R_FEEDBACK_ERROR, R_CLUTCH, R_HELD_CLUTCH, R_JAW,
 R_RCM, R_HAND_TORQUE) = (0, 3, 7, 8, 11, 14, 15, 16, 17, 18)
ROW_FIELDS = TASK_ROW_FIELDS

# -- accumulators (summary.json "task", over logged samples) -------------------------------------
(A_N, A_TRACK_SQ, A_TRACK_PEAK, A_ORI_SQ, A_ORI_PEAK, A_FB_SQ, A_FB_PEAK, A_RCM_PEAK) = range(8)
ACCUMULATORS = 8


# == configs =======================================================================================

@dataclass(frozen=True)
class SlaveGains:
    """The slave's operational-space gains and the keys every task-space law shares (MODELS.md 8)."""

    stiffness: float = spec(2500.0, "1/s^2", gt=0.0, le=1e7,
                            doc="K_p: task_pf/task_pp translational gain, a_p = K_p e_p + D_p (v* - v)")
    damping: float = spec(100.0, "1/s", gt=0.0, le=1e5, doc="D_p: translational damping")
    orientation_stiffness: float = spec(2500.0, "1/s^2", gt=0.0, le=1e7, doc="K_o: orientation gain")
    orientation_damping: float = spec(100.0, "1/s", gt=0.0, le=1e5, doc="D_o: orientation damping")
    singular_damping: float = spec(1e-4, "", ge=0.0, le=1.0,
                                   doc="mu: damped least squares, A = J M^-1 J^T + mu I")
    null_damping: float = spec(0.01, "N m s/rad", ge=0.0, doc="B_n: joint damping in the task's null space")
    jaw_stiffness: float = spec(0.5, "N m/rad", ge=0.0, doc="K_j: the slave's off-chain joints (the jaw)")
    jaw_damping: float = spec(0.002, "N m s/rad", ge=0.0, doc="B_j")
    master_damping: float = spec(0.002, "N m s/rad", ge=0.0, doc="B_m: the master's joint damping")
    grip_stiffness: float = spec(0.02, "N m/rad", ge=0.0, doc="K_g: the hand's grip on the master's gripper")
    grip_damping: float = spec(0.0005, "N m s/rad", ge=0.0, doc="B_g")
    gravity: Gravity = spec("true", doc="gravity compensation of both arms: their own model, theta_hat0, or none")


@dataclass(frozen=True)
class PPGains(SlaveGains):
    """The ``[controller.task_pp]`` keys: the slave's gains, and the master's spring to the slave's pose.

    MODELS.md section 8, ``task_pp``: ``master_stiffness`` K_m (N/m) and ``coupling_damping`` B_c
    (N s/m) in F_m = K_m (a_m,h + R^T (p_s,h - a_s,h) / s - p_m) - B_c v_m.
    """

    master_stiffness: float = spec(200.0, "N/m", ge=0.0, doc="task_pp: K_m, the master's spring to the slave")
    coupling_damping: float = spec(5.0, "N s/m", ge=0.0, doc="task_pp: B_c, the master's damping")


@dataclass(frozen=True)
class WaveGains(SlaveGains):
    """The ``[controller.task_wave]`` keys: the slave's gains, with its wave port's own.

    MODELS.md section 8, ``task_wave``: ``stiffness`` K_p (N/m) and ``damping`` K_d (N s/m) of the
    slave's coupling to x_d, and the wave ``impedance`` b (N s/m) per world axis.
    """

    stiffness: float = spec(300.0, "N/m", gt=0.0, le=1e7, doc="task_wave: K_p, the slave's spring to x_d")
    damping: float = spec(20.0, "N s/m", gt=0.0, le=1e5, doc="task_wave: K_d, the slave's damper")
    impedance: float = spec(20.0, "N s/m", gt=0.0, le=1e6, doc="task_wave: wave impedance b per axis")


@dataclass(frozen=True)
class TDPAGains(SlaveGains):
    """The ``[controller.task_tdpa]`` keys: the slave's gains and the master PC's velocity threshold.

    MODELS.md section 9.6, ``task_tdpa``: ``velocity_threshold`` v_th (m/s), below which the
    master's passivity controller does not act.
    """

    velocity_threshold: float = spec(0.0, "m/s", ge=0.0,
                                     doc="task_tdpa: v_th, the master's PC acts only above |x_m'| = v_th")


@dataclass(frozen=True)
class MMTGains(SlaveGains):
    """The ``[controller.task_mmt]`` keys: the slave's gains and its estimator's.

    MODELS.md section 9.6, ``task_mmt`` (the estimator of section 9.5): ``forgetting`` lambda,
    ``covariance`` p_0, ``contact_force`` F_c (N) and ``min_samples``.
    """

    forgetting: float = spec(0.999, "", gt=0.0, le=1.0, doc="task_mmt: lambda, the RLS forgetting factor")
    covariance: float = spec(1e4, "", gt=0.0, doc="task_mmt: p_0, the estimator's P(0) = p_0 I")
    contact_force: float = spec(0.05, "N", ge=0.0, doc="task_mmt: F_c, a sample is taken while |F_e| > F_c")
    min_samples: int = spec(20, "", ge=1, doc="task_mmt: contact samples before the master renders the model")


@dataclass(frozen=True)
class FourChannelGains(SlaveGains):
    """The ``[controller.task_four_channel]`` keys: the slave's gains and Lawrence's channels per axis.

    MODELS.md section 9.6, ``task_four_channel``: the local controllers C_m, C_s (velocity gains in
    N s/m, position gains in N/m), the local force feedback C_5, C_6 (dimensionless),
    ``transparent`` and ``nominal_damping`` b (N s/m); with ``transparent = false``, C_1, C_4 (PDs)
    and C_2, C_3 (each 0 when unset).
    """

    cm_velocity: float = spec(20.0, "N s/m", doc="task_four_channel: Cm_v, the master's local gain on v^_m")
    cm_position: float = spec(200.0, "N/m", doc="task_four_channel: Cm_p, on x^_m")
    cs_velocity: float = spec(20.0, "N s/m", doc="task_four_channel: Cs_v, the slave's local gain on v_s")
    cs_position: float = spec(200.0, "N/m", doc="task_four_channel: Cs_p, on x_s")
    c5: float = spec(0.0, "", doc="task_four_channel: C_5, the slave's local force feedback (on F_e)")
    c6: float = spec(0.0, "", doc="task_four_channel: C_6, the master's local force feedback (on F^_h)")
    transparent: bool = spec(True, doc="task_four_channel: derive C_1..C_4 from Lawrence's conditions")
    nominal_damping: float = spec(0.0, "N s/m", ge=0.0, doc="task_four_channel: b, the nominal Z per axis")
    c1_velocity: float | None = spec(None, "N s/m", doc="C1_v (transparent = false; unset: 0)")
    c1_position: float | None = spec(None, "N/m", doc="C1_p (transparent = false; unset: 0)")
    c4_velocity: float | None = spec(None, "N s/m", doc="C4_v (transparent = false; unset: 0)")
    c4_position: float | None = spec(None, "N/m", doc="C4_p (transparent = false; unset: 0)")
    c2: float | None = spec(None, "", doc="C_2 (transparent = false; unset: 0)")
    c3: float | None = spec(None, "", doc="C_3 (transparent = false; unset: 0)")


@dataclass(frozen=True)
class TankGains(SlaveGains):
    """The ``[controller.task_tank]`` keys: the slave's gains and each side's energy tank.

    MODELS.md section 9.6, ``task_tank`` (the tank rule of section 9.3): ``tank_initial`` H_0,
    ``tank_min`` H_min, ``tank_max`` H_max (J) and ``transfer`` rho (per packet).
    """

    tank_initial: float = spec(0.5, "J", gt=0.0, doc="task_tank: H_0, each tank at t = 0")
    tank_min: float = spec(0.01, "J", ge=0.0, doc="task_tank: H_min, below which no desired output takes a tank")
    tank_max: float = spec(1.0, "J", gt=0.0, doc="task_tank: H_max, above which a fraction goes to the other side")
    transfer: float = spec(0.05, "", gt=0.0, le=1.0, doc="task_tank: rho, the fraction of H - H_max per packet")


def pack(kind: float, config: SlaveGains, side: SideContext) -> Packed:
    """A side's parameters (FIXED, then home, clutch, grip, the hand's rotation rows, theta_g)."""
    teleop = side.teleop
    scale = teleop.scale
    k_f = scale if kind == WAVE else teleop.resolved_force_scale
    wave = isinstance(config, WaveGains)
    b = config.impedance if wave else 1.0
    params = [0.0] * FIXED
    params[P_SIDE] = 0.0 if side.side == "master" else 1.0
    params[P_KIND] = kind
    params[P_DT] = side.timestep
    params[P_SCALE] = scale
    params[P_KF] = k_f
    params[P_FEEDBACK] = 1.0 if teleop.force_feedback else 0.0
    params[P_RELATIVE] = 1.0 if teleop.orientation == "relative" else 0.0
    params[P_REG:P_REG + 9] = np.asarray(teleop.registration, dtype=float).ravel().tolist()
    params[P_KP], params[P_DP] = config.stiffness, config.damping
    params[P_KO], params[P_DO] = config.orientation_stiffness, config.orientation_damping
    params[P_MU], params[P_BN] = config.singular_damping, config.null_damping
    params[P_KJ], params[P_BJ], params[P_BM] = config.jaw_stiffness, config.jaw_damping, config.master_damping
    params[P_KG], params[P_BG] = config.grip_stiffness, config.grip_damping
    if isinstance(config, PPGains):
        params[P_KM], params[P_BC] = config.master_stiffness, config.coupling_damping
    params[P_WB], params[P_WKP], params[P_WKD] = b, config.stiffness, config.damping
    params[P_SQRT_2B], params[P_SQRT_2_OVER_B] = math.sqrt(2.0 * b), math.sqrt(2.0 / b)
    params[P_GRIPPER_SCALE] = teleop.gripper_scale
    params[P_GRIP_JOINT] = float(side.joint_index(teleop.gripper_joint)) if side.side == "master" else -1.0
    # the jaw follows the master's gripper; without one it is held at home like any other off-chain joint
    has_gripper = teleop.gripper_joint in side.peer_joint_names
    params[P_JAW_JOINT] = float(side.joint_index(teleop.jaw_joint)) if side.side == "slave" and has_gripper else -1.0
    params[P_KR], params[P_BR] = side.rotational_stiffness, side.rotational_damping
    state = [0.0] * STATE
    if isinstance(config, TDPAGains):
        params[P_VTH] = config.velocity_threshold
    if isinstance(config, MMTGains):
        params[P_FORGET], params[P_CONTACT] = config.forgetting, config.contact_force
        params[P_MIN_SAMPLES] = float(config.min_samples)
        state[S_ESTIMATOR:S_ESTIMATOR + ESTIMATOR] = initial_estimator(config.covariance)
    if isinstance(config, FourChannelGains):
        from telesurg.control.four_channel import channels

        c = {name: values[0] for name, values in channels(config, 1).items()}
        (params[P_CMV], params[P_CMP], params[P_CSV], params[P_CSP], params[P_C1V], params[P_C1P], params[P_C4V],
         params[P_C4P], params[P_C2], params[P_C3], params[P_C5], params[P_C6]) = (
            c["cm_velocity"], c["cm_position"], c["cs_velocity"], c["cs_position"], c["c1_velocity"],
            c["c1_position"], c["c4_velocity"], c["c4_position"], c["c2"], c["c3"], c["c5"], c["c6"])
    if isinstance(config, TankGains):
        params[P_H0], params[P_HMIN] = config.tank_initial, config.tank_min
        params[P_HMAX], params[P_RHO] = config.tank_max, config.transfer
        state[B_TANK] = config.tank_initial
        state[B_ALLOWANCE] = config.tank_initial - config.tank_min
    tail: list[float] = []
    params[P_A_HOME] = float(FIXED + len(tail))
    tail += list(side.home)
    params[P_A_CLUTCH] = float(FIXED + len(tail))
    tail += [float(len(teleop.clutch)), *[float(v) for pair in teleop.clutch for v in pair]]
    params[P_A_GRIP] = float(FIXED + len(tail))
    tail += [float(len(teleop.grip)), *[float(v) for row in teleop.grip for v in row]]
    params[P_A_ROT] = float(FIXED + len(tail))
    rows = [row for row in side.hand_rotation]
    tail += [float(len(rows)), *[float(v) for row in rows for v in row]]
    params[P_A_THETA] = float(FIXED + len(tail))
    tail += list(gravity_theta(config.gravity, side))
    return Packed(params + tail, state)


def packer(kind: float):
    """A law file's ``pack``: this module's :func:`pack` for its architecture."""
    def pack_side(config: SlaveGains, side: SideContext) -> Packed:
        return pack(kind, config, side)

    return pack_side


def theta_logged(side: SideContext) -> int:
    """The task-space laws log no parameter estimate."""
    return 0


def margin(config: SlaveGains, network: dict, scenario) -> float | None:
    """No closed-form stability margin: summary.json's controller.margin is null."""
    return None


# == small vector kernels ==========================================================================

@kernel
def clutch_pressed(U, p, s, t):
    """1.0 while the pedal is pressed: t in one of teleop.clutch's [t0, t1), or a person pressing it."""
    if U[s + S_LIVE_CLUTCH] != 0.0:
        return 1.0
    c = p + int(U[p + P_A_CLUTCH])
    for i in range(int(U[c])):
        if U[c + 1 + 2 * i] <= t < U[c + 2 + 2 * i]:
            return 1.0
    return 0.0


@kernel
def rotate(R, r, x, y, z):
    """R[r:r+9] (row-major) times (x, y, z)."""
    return (R[r] * x + R[r + 1] * y + R[r + 2] * z, R[r + 3] * x + R[r + 4] * y + R[r + 5] * z,
            R[r + 6] * x + R[r + 7] * y + R[r + 8] * z)


@kernel
def rotate_t(R, r, x, y, z):
    """R[r:r+9]^T times (x, y, z)."""
    return (R[r] * x + R[r + 3] * y + R[r + 6] * z, R[r + 1] * x + R[r + 4] * y + R[r + 7] * z,
            R[r + 2] * x + R[r + 5] * y + R[r + 8] * z)


@kernel
def matmul(A, a, ta, B, b, tb, C, c):
    """C = op(A) op(B) for 3 x 3 row-major blocks, op the transpose when ta / tb is 1."""
    for i in range(3):
        for j in range(3):
            s = 0.0
            for k in range(3):
                x = A[a + k * 3 + i] if ta == 1 else A[a + i * 3 + k]
                y = B[b + j * 3 + k] if tb == 1 else B[b + k * 3 + j]
                s += x * y
            C[c + i * 3 + j] = s


@kernel
def orientation_error(R, r, D, d):
    """e_o = (1/2) sum_i R[:, i] x D[:, i] (rad, world axes): Luh, Walker and Paul 1980."""
    ex, ey, ez = 0.0, 0.0, 0.0
    for i in range(3):
        ax, ay, az = R[r + i], R[r + 3 + i], R[r + 6 + i]
        bx, by, bz = D[d + i], D[d + 3 + i], D[d + 6 + i]
        ex += ay * bz - az * by
        ey += az * bx - ax * bz
        ez += ax * by - ay * bx
    return 0.5 * ex, 0.5 * ey, 0.5 * ez


@kernel
def rotation_angle(R, r, D, d):
    """The angle (rad) of R^T D: acos((trace - 1) / 2), clamped to [0, pi]."""
    trace = 0.0
    for i in range(9):
        trace += R[r + i] * D[d + i]
    c = 0.5 * (trace - 1.0)
    if c > 1.0:
        c = 1.0
    elif c < -1.0:
        c = -1.0
    return math.acos(c)


@kernel
def exp_rotation(x, y, z, Q, q):
    """Rodrigues: the rotation of axis-angle (x, y, z) (rad) into Q[q:q+9], row-major."""
    angle = math.sqrt(x * x + y * y + z * z)
    if angle < 1e-12:
        for i in range(9):
            Q[q + i] = 1.0 if i % 4 == 0 else 0.0
        return
    ux, uy, uz = x / angle, y / angle, z / angle
    c, s = math.cos(angle), math.sin(angle)
    v = 1.0 - c
    Q[q] = c + ux * ux * v
    Q[q + 1] = ux * uy * v - uz * s
    Q[q + 2] = ux * uz * v + uy * s
    Q[q + 3] = uy * ux * v + uz * s
    Q[q + 4] = c + uy * uy * v
    Q[q + 5] = uy * uz * v - ux * s
    Q[q + 6] = uz * ux * v - uy * s
    Q[q + 7] = uz * uy * v + ux * s
    Q[q + 8] = c + uz * uz * v


# == sensing =======================================================================================

@kernel
def sense_side(U, port, site_xmat, site_xpos, xaxis, xanchor, qM):
    """R, w, J, M and the RCM drift of one side at this step into its task workspace (after the arm's
    sense). The drift is the distance of the rcm site from the shaft's line (the slide joint's axis
    through its anchor): zero for a rigid remote centre of motion, whatever the pose."""
    n = int(U[port + SIDE_N])
    t = int(U[port + SIDE_TASK])
    a, w = int(U[port + SIDE_ARM]), int(U[port + SIDE_WORK])
    site = int(U[a + chain.TIP_SITE])
    for i in range(9):
        U[t + W_R + i] = site_xmat[9 * site + i]
    px, py, pz = site_xpos[3 * site], site_xpos[3 * site + 1], site_xpos[3 * site + 2]
    jac = ws(U, port, WJ, n)
    for i in range(6 * n):
        U[jac + i] = 0.0
    parent = a + int(U[a + chain.A_PARENT])
    dq = int(U[port + SIDE_DQ])
    wx, wy, wz = 0.0, 0.0, 0.0
    j = int(U[a + chain.TIP_DOF])
    while j >= 0:
        o = w + 6 * j
        sx, sy, sz = U[o], U[o + 1], U[o + 2]
        U[jac + j] = U[o + 3] + (sy * pz - sz * py)
        U[jac + n + j] = U[o + 4] + (sz * px - sx * pz)
        U[jac + 2 * n + j] = U[o + 5] + (sx * py - sy * px)
        U[jac + 3 * n + j] = sx
        U[jac + 4 * n + j] = sy
        U[jac + 5 * n + j] = sz
        rate = U[dq + j]
        wx += sx * rate
        wy += sy * rate
        wz += sz * rate
        j = int(U[parent + j])
    U[t + W_OMEGA] = wx
    U[t + W_OMEGA + 1] = wy
    U[t + W_OMEGA + 2] = wz
    m, mp = ws(U, port, WM, n), ws(U, port, WMAP, n)
    for i in range(n * n):
        at = int(U[mp + i])
        U[m + i] = qM[at] if at >= 0 else 0.0
    rcm, shaft = int(U[t + W_RCM]), int(U[t + W_SHAFT])
    if rcm >= 0 and shaft >= 0:
        ux, uy, uz = xaxis[3 * shaft], xaxis[3 * shaft + 1], xaxis[3 * shaft + 2]
        dx = site_xpos[3 * rcm] - xanchor[3 * shaft]
        dy = site_xpos[3 * rcm + 1] - xanchor[3 * shaft + 1]
        dz = site_xpos[3 * rcm + 2] - xanchor[3 * shaft + 2]
        cx, cy, cz = dy * uz - dz * uy, dz * ux - dx * uz, dx * uy - dy * ux
        U[t + W_DRIFT] = math.sqrt(cx * cx + cy * cy + cz * cz)


# == the master ====================================================================================

@kernel
def grip_target(U, port, p, t, home):
    """teleop.grip at t (rad): minimum-jerk between its rows (telesurg.operator.waypoints' rule), holding
    after the last; ``home`` when it has none. Evaluated into the master's free f block."""
    g = p + int(U[p + P_A_GRIP])
    if int(U[g]) == 0:
        return home
    out = ws(U, port, WF, int(U[port + SIDE_N]))
    waypoint_target(U, g, t, 1, U, out)
    return U[out]


@kernel
def master_message(U, port, t):
    """The master's message at step k (MODELS.md section 8): [w_m (3), p_m (3), R_m (9), v_m (3), w (3), c(k), g(k)].

    w_m is task_wave's wave u_m = sqrt(2b) x_m' - v_w (in sqrt(W), per axis; 0 for the other laws),
    p_m the tip (m), R_m its rotation (row-major), v_m its linear velocity (m/s), w its
    angular velocity (rad/s), c(k) the clutch and g(k) the gripper's angle (rad; 0 without one).
    Then zeros to the message's width, except task_tank's cumulative energy sent S (J; entry 25)
    and task_four_channel's F_h (N; entries 26-28), MODELS.md section 9.6.
    """
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S])
    tw = int(U[port + SIDE_TASK])
    out, tip, tipv, h = (int(U[port + SIDE_OUT]), int(U[port + SIDE_TIP]), int(U[port + SIDE_TIPV]),
                         int(U[port + SIDE_HELD]))
    c = clutch_pressed(U, p, s, t)
    if U[p + P_KIND] == WAVE:
        scale, r = U[p + P_SCALE], p + P_REG
        xx, xy, xz = 0.0, 0.0, 0.0
        if c == 0.0:
            xx, xy, xz = rotate(U, r, scale * U[tipv], scale * U[tipv + 1], scale * U[tipv + 2])
        c2b = U[p + P_SQRT_2B]
        U[out + F_WAVE] = c2b * xx - U[h + B_WAVE]
        U[out + F_WAVE + 1] = c2b * xy - U[h + B_WAVE + 1]
        U[out + F_WAVE + 2] = c2b * xz - U[h + B_WAVE + 2]
    else:
        for i in range(3):
            U[out + F_WAVE + i] = 0.0
    for i in range(3):
        U[out + F_P + i] = U[tip + i]
        U[out + F_V + i] = U[tipv + i]
        U[out + F_W + i] = U[tw + W_OMEGA + i]
    for i in range(9):
        U[out + F_R + i] = U[tw + W_R + i]
    U[out + F_CLUTCH] = c
    joint = int(U[p + P_GRIP_JOINT])
    U[out + F_GRIP] = U[int(U[port + SIDE_Q]) + joint] if joint >= 0 else 0.0
    for i in range(F_GRIP + 1, MESSAGE):
        U[out + i] = 0.0
    if U[p + P_KIND] == TANK:
        U[out + M_SENT] = U[s + S_SENT] + tank_outgoing(U, s, U[p + P_RHO], U[p + P_HMAX])
    if U[p + P_KIND] == FOUR:
        hand = int(U[port + SIDE_MEASURED])
        for i in range(3):
            U[out + M_HAND + i] = U[hand + i]


@kernel
def master_torque(U, port, xpos, xmat, t):
    """tau_m = g_m + J_m^T [F_m; 0] - B_m q' + the grip; F_m by the law (MODELS.md 8)."""
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S])
    n = int(U[port + SIDE_N])
    tw = int(U[port + SIDE_TASK])
    q, dq, tau, h = int(U[port + SIDE_Q]), int(U[port + SIDE_DQ]), int(U[port + SIDE_TAU]), int(U[port + SIDE_HELD])
    tip, tipv = int(U[port + SIDE_TIP]), int(U[port + SIDE_TIPV])
    kind, r = U[p + P_KIND], p + P_REG
    c = clutch_pressed(U, p, s, t)
    if U[s + S_STARTED] == 0.0:
        U[s + S_STARTED] = 1.0
        U[s + S_CPREV] = c
        U[s + S_PRESSES] = c
        for i in range(9):
            U[s + S_RM0 + i] = U[tw + W_R + i]
    elif c != U[s + S_CPREV]:
        if c == 0.0:
            U[s + S_EPOCH] += 1.0
        else:
            U[s + S_PRESSES] += 1.0
        U[s + S_CPREV] = c
    hand_torque(U, port, t)
    fx, fy, fz = 0.0, 0.0, 0.0
    if c == 0.0 and U[p + P_FEEDBACK] != 0.0:
        if kind == PF or kind == TDPA or kind == TANK:
            kf = U[p + P_KF]
            fx, fy, fz = rotate_t(U, r, -kf * U[h + B_FE], -kf * U[h + B_FE + 1], -kf * U[h + B_FE + 2])
        elif kind == MMT:
            if U[h + M_MODEL] != 0.0 and U[h + B_EPOCH] == U[s + S_EPOCH]:
                fx, fy, fz = rendered_model(U, p, s, h, tip, tipv)
        elif kind == FOUR:
            if U[h + B_EPOCH] == U[s + S_EPOCH]:
                fx, fy, fz = master_channels(U, port, p, h, tip, tipv)
        elif kind == PP:
            if U[h + B_EPOCH] == U[s + S_EPOCH]:
                scale = U[p + P_SCALE]
                dx, dy, dz = rotate_t(U, r, (U[h + B_P] - U[h + B_AS]) / scale,
                                      (U[h + B_P + 1] - U[h + B_AS + 1]) / scale,
                                      (U[h + B_P + 2] - U[h + B_AS + 2]) / scale)
                km, bc = U[p + P_KM], U[p + P_BC]
                fx = km * (U[h + B_AM] + dx - U[tip]) - bc * U[tipv]
                fy = km * (U[h + B_AM + 1] + dy - U[tip + 1]) - bc * U[tipv + 1]
                fz = km * (U[h + B_AM + 2] + dz - U[tip + 2]) - bc * U[tipv + 2]
        else:
            scale, b, c2b = U[p + P_SCALE], U[p + P_WB], U[p + P_SQRT_2B]
            xx, xy, xz = rotate(U, r, scale * U[tipv], scale * U[tipv + 1], scale * U[tipv + 2])
            cx = b * xx - c2b * U[h + B_WAVE]
            cy = b * xy - c2b * U[h + B_WAVE + 1]
            cz = b * xz - c2b * U[h + B_WAVE + 2]
            fx, fy, fz = rotate_t(U, r, -scale * cx, -scale * cy, -scale * cz)
    dt = U[p + P_DT]
    dissipated = 0.0
    if kind == TDPA:  # the impedance-type PC (MODELS.md 9.6)
        power = -(fx * U[tipv] + fy * U[tipv + 1] + fz * U[tipv + 2])
        pc = held_allowance(U, port) - (U[s + B_OUT] + dt * (-power if power < 0.0 else 0.0))
        speed2 = squared_norm(U, tipv, 3)
        if power < 0.0 and pc < 0.0 and speed2 > 0.0 and math.sqrt(speed2) > U[p + P_VTH]:
            beta = -pc / (dt * speed2)
            fx, fy, fz = fx - beta * U[tipv], fy - beta * U[tipv + 1], fz - beta * U[tipv + 2]
            dissipated = beta * speed2
    elif kind == TANK:  # the passivity layer: send, receive, then pay for F_d . x_m' (MODELS.md 9.3, 9.6)
        tank_exchange(U, s, U[p + P_RHO], U[p + P_HMAX], s + S_SENT, s + S_CREDITED, U[h + M_SENT])
        scale = tank_scale(U[s + B_TANK], U[p + P_HMIN], dt * (fx * U[tipv] + fy * U[tipv + 1] + fz * U[tipv + 2]))
        fx, fy, fz = scale * fx, scale * fy, scale * fz
        U[s + B_TANK] -= dt * (fx * U[tipv] + fy * U[tipv + 1] + fz * U[tipv + 2])
    row = int(U[H_R_TASK])
    U[row + R_FEEDBACK] = fx
    U[row + R_FEEDBACK + 1] = fy
    U[row + R_FEEDBACK + 2] = fz
    keep_book(U, port, dt, row + R_FEEDBACK, tipv, 3, dissipated)
    if kind == TANK:
        tank_allowance(U, p, s)
    kf = U[p + P_KF]
    ex, ey, ez = rotate_t(U, r, kf * U[h + B_FE], kf * U[h + B_FE + 1], kf * U[h + B_FE + 2])
    U[row + R_FEEDBACK_ERROR] = fx + ex
    U[row + R_FEEDBACK_ERROR + 1] = fy + ey
    U[row + R_FEEDBACK_ERROR + 2] = fz + ez
    U[row + R_CLUTCH] = c
    g = ws(U, port, WG, n)
    gravity_compensation(U, port, xpos, xmat, U, p + int(U[p + P_A_THETA]), g)
    jac = ws(U, port, WJ, n)
    bm, kg, bg = U[p + P_BM], U[p + P_KG], U[p + P_BG]
    home = p + int(U[p + P_A_HOME])
    grip = int(U[p + P_GRIP_JOINT])
    chain_mask = tw + W_CHAIN
    for j in range(n):
        if U[chain_mask + j] != 0.0:
            U[tau + j] = U[g + j] + (U[jac + j] * fx + U[jac + n + j] * fy + U[jac + 2 * n + j] * fz) - bm * U[dq + j]
        else:
            target = grip_target(U, port, p, t, U[home + j]) if j == grip else U[home + j]
            U[tau + j] = U[g + j] + kg * (target - U[q + j]) - bg * U[dq + j]


# == the slave =====================================================================================

@kernel
def slave_start(U, port):
    """Teleoperation starts (k = 0, at the torque stage, once the t = 0 master sample is held): the
    anchors a_m from it, a_s and the target from the slave's own pose, R_align (MODELS.md 8)."""
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S])
    tw, tip, h = int(U[port + SIDE_TASK]), int(U[port + SIDE_TIP]), int(U[port + SIDE_HELD])
    U[s + S_STARTED] = 1.0
    for i in range(3):
        U[s + S_AM + i] = U[h + F_P + i]
        U[s + S_AS + i] = U[tip + i]
        U[s + S_PSTAR + i] = U[tip + i]
        U[s + S_XD + i] = U[tip + i]
        U[s + S_VSTAR + i] = 0.0
        U[s + S_WSTAR + i] = 0.0
    for i in range(9):
        U[s + S_RSTAR + i] = U[tw + W_R + i]
    align_orientation(U, p, s, h, tw + W_R)
    U[s + S_CPREV] = U[h + F_CLUTCH]
    U[s + S_EPOCH] = 0.0
    U[s + S_JAW] = jaw_target(U, p, h) if int(U[p + P_JAW_JOINT]) >= 0 else 0.0


@kernel
def align_orientation(U, p, s, h, rs):
    """R_align = (R R_m,h)^T U[rs:rs+9], so that R R_m,h R_align is that rotation."""
    # R R_m,h into R_ALIGN's slot first, then R_align = (that)^T R_s, through the target's slot
    matmul(U, p + P_REG, 0, U, h + F_R, 0, U, s + S_RALIGN)
    a00, a01, a02 = U[s + S_RALIGN], U[s + S_RALIGN + 1], U[s + S_RALIGN + 2]
    a10, a11, a12 = U[s + S_RALIGN + 3], U[s + S_RALIGN + 4], U[s + S_RALIGN + 5]
    a20, a21, a22 = U[s + S_RALIGN + 6], U[s + S_RALIGN + 7], U[s + S_RALIGN + 8]
    for j in range(3):
        b0, b1, b2 = U[rs + j], U[rs + 3 + j], U[rs + 6 + j]
        U[s + S_RALIGN + j] = a00 * b0 + a10 * b1 + a20 * b2
        U[s + S_RALIGN + 3 + j] = a01 * b0 + a11 * b1 + a21 * b2
        U[s + S_RALIGN + 6 + j] = a02 * b0 + a12 * b1 + a22 * b2


@kernel
def jaw_target(U, p, h):
    """q_jaw* = k_g g_h, or the jaw's home angle when the master sends no grip."""
    jaw = int(U[p + P_JAW_JOINT])
    if jaw < 0:
        return 0.0
    return U[p + P_GRIPPER_SCALE] * U[h + F_GRIP]


@kernel
def wave_coupling(U, port, axis):
    """F_c,s on one axis (N): the slave's spring and damper on the wave-commanded velocity and x_d."""
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S])
    tip, tipv, h = int(U[port + SIDE_TIP]), int(U[port + SIDE_TIPV]), int(U[port + SIDE_HELD])
    b, kp, kd = U[p + P_WB], U[p + P_WKP], U[p + P_WKD]
    u = U[h + F_WAVE + axis]
    spring = kp * (U[s + S_XD + axis] - U[tip + axis])
    return (kd * (U[p + P_SQRT_2B] * u / b - U[tipv + axis]) + spring) / (1.0 + kd / b)


@kernel
def slave_message(U, port):
    """The slave's message at step k (MODELS.md section 8): [w_s (3), p_s (3), R_s (9), F_e (3), a_s (3), a_m (3), E_s].

    w_s is task_wave's wave v_s,w = u_s - sqrt(2/b) F_c,s (0 for the other laws), p_s the tip (m),
    R_s its rotation (row-major), F_e(k) the tissue's force (N), a_s and a_m the mapping's anchors
    (m) and E_s its release epoch, as they were after step k - 1 (at k = 0: zero anchors, epoch -1,
    and x_d(0) = p_s(0) set for the wave). Then task_tank's S (J; entry 25), task_mmt's model
    [valid, k, b, z_0, n (3)] (entries 26-32) or task_four_channel's tip velocity (m/s; entries
    26-28), MODELS.md section 9.6.
    """
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S])
    tw, tip, h, out = (int(U[port + SIDE_TASK]), int(U[port + SIDE_TIP]), int(U[port + SIDE_HELD]),
                       int(U[port + SIDE_OUT]))
    fe = int(U[H_R_FE])
    started = U[s + S_STARTED] != 0.0
    if not started:  # step 0's message: x_d(0) = p_s(0); no anchors yet (epoch -1)
        for i in range(3):
            U[s + S_XD + i] = U[tip + i]
    if U[p + P_KIND] == WAVE:
        c = U[p + P_SQRT_2_OVER_B]
        for i in range(3):
            U[out + B_WAVE + i] = U[h + F_WAVE + i] - c * wave_coupling(U, port, i)
    else:
        for i in range(3):
            U[out + B_WAVE + i] = 0.0
    for i in range(3):
        U[out + B_P + i] = U[tip + i]
        U[out + B_FE + i] = U[fe + i]
        U[out + B_AS + i] = U[s + S_AS + i]
        U[out + B_AM + i] = U[s + S_AM + i]
    for i in range(9):
        U[out + B_R + i] = U[tw + W_R + i]
    U[out + B_EPOCH] = U[s + S_EPOCH] if started else -1.0
    U[out + M_SENT] = U[s + S_SENT] + tank_outgoing(U, s, U[p + P_RHO], U[p + P_HMAX]) if U[p + P_KIND] == TANK else 0.0
    e = s + S_ESTIMATOR
    mmt = U[p + P_KIND] == MMT
    k = U[e + E_THETA] if mmt else 0.0
    U[out + M_MODEL] = 1.0 if mmt and U[e + E_SAMPLES] >= U[p + P_MIN_SAMPLES] and k > 0.0 else 0.0
    U[out + M_MODEL + 1] = k
    U[out + M_MODEL + 2] = U[e + E_THETA + 1] if mmt else 0.0
    U[out + M_MODEL + 3] = U[e + E_REST] if mmt else 0.0
    for i in range(3):
        U[out + M_MODEL + 4 + i] = U[e + E_NORMAL + i] if mmt else 0.0
    if U[p + P_KIND] == FOUR:
        tipv = int(U[port + SIDE_TIPV])
        for i in range(3):
            U[out + M_VELOCITY + i] = U[tipv + i]


@kernel
def slave_mapping(U, port):
    """The dVRK mapping on the held master sample: p*, R*, v*, w* into the state (MODELS.md 8)."""
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S])
    h = int(U[port + SIDE_HELD])
    r = p + P_REG
    if U[h + F_CLUTCH] != 0.0:
        for i in range(3):
            U[s + S_VSTAR + i] = 0.0
            U[s + S_WSTAR + i] = 0.0
    else:
        if U[s + S_CPREV] != 0.0:  # a release: re-anchor where the target is
            for i in range(3):
                U[s + S_AM + i] = U[h + F_P + i]
                U[s + S_AS + i] = U[s + S_PSTAR + i]
            U[s + S_EPOCH] += 1.0
            if U[p + P_RELATIVE] != 0.0:
                align_orientation(U, p, s, h, s + S_RSTAR)
        scale = U[p + P_SCALE]
        dx, dy, dz = rotate(U, r, scale * (U[h + F_P] - U[s + S_AM]), scale * (U[h + F_P + 1] - U[s + S_AM + 1]),
                            scale * (U[h + F_P + 2] - U[s + S_AM + 2]))
        U[s + S_PSTAR] = U[s + S_AS] + dx
        U[s + S_PSTAR + 1] = U[s + S_AS + 1] + dy
        U[s + S_PSTAR + 2] = U[s + S_AS + 2] + dz
        vx, vy, vz = rotate(U, r, scale * U[h + F_V], scale * U[h + F_V + 1], scale * U[h + F_V + 2])
        U[s + S_VSTAR] = vx
        U[s + S_VSTAR + 1] = vy
        U[s + S_VSTAR + 2] = vz
        wx, wy, wz = rotate(U, r, U[h + F_W], U[h + F_W + 1], U[h + F_W + 2])
        U[s + S_WSTAR] = wx
        U[s + S_WSTAR + 1] = wy
        U[s + S_WSTAR + 2] = wz
        # R* = R R_m,h R_align, through the rotation target's slot
        matmul(U, r, 0, U, h + F_R, 0, U, s + S_RSTAR)
        a00, a01, a02 = U[s + S_RSTAR], U[s + S_RSTAR + 1], U[s + S_RSTAR + 2]
        a10, a11, a12 = U[s + S_RSTAR + 3], U[s + S_RSTAR + 4], U[s + S_RSTAR + 5]
        a20, a21, a22 = U[s + S_RSTAR + 6], U[s + S_RSTAR + 7], U[s + S_RSTAR + 8]
        al = s + S_RALIGN
        for j in range(3):
            b0, b1, b2 = U[al + j], U[al + 3 + j], U[al + 6 + j]
            U[s + S_RSTAR + j] = a00 * b0 + a01 * b1 + a02 * b2
            U[s + S_RSTAR + 3 + j] = a10 * b0 + a11 * b1 + a12 * b2
            U[s + S_RSTAR + 6 + j] = a20 * b0 + a21 * b1 + a22 * b2
        if int(U[p + P_JAW_JOINT]) >= 0:
            U[s + S_JAW] = jaw_target(U, p, h)
    U[s + S_CPREV] = U[h + F_CLUTCH]


@kernel
def slave_torque(U, port, xpos, xmat):
    """The mapping, then tau_s = g_s + J^T (f + F) - y + tau_off (MODELS.md 8)."""
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S])
    n = int(U[port + SIDE_N])
    tw = int(U[port + SIDE_TASK])
    q, dq, tau = int(U[port + SIDE_Q]), int(U[port + SIDE_DQ]), int(U[port + SIDE_TAU])
    tip, tipv, h = int(U[port + SIDE_TIP]), int(U[port + SIDE_TIPV]), int(U[port + SIDE_HELD])
    kind = U[p + P_KIND]
    if U[s + S_STARTED] == 0.0:
        slave_start(U, port)
    slave_mapping(U, port)
    jac, m, x, a, f, y, g = (ws(U, port, WJ, n), ws(U, port, WM, n), ws(U, port, WX, n), ws(U, port, WA, n),
                             ws(U, port, WF, n), ws(U, port, WY, n), ws(U, port, WG, n))
    # a*: translation (task_pf, task_pp) and orientation
    ex, ey, ez = orientation_error(U, tw + W_R, U, s + S_RSTAR)
    ko, do = U[p + P_KO], U[p + P_DO]
    w = tw + W_OMEGA
    U[f + 3] = ko * ex + do * (U[s + S_WSTAR] - U[w])
    U[f + 4] = ko * ey + do * (U[s + S_WSTAR + 1] - U[w + 1])
    U[f + 5] = ko * ez + do * (U[s + S_WSTAR + 2] - U[w + 2])
    fx, fy, fz = 0.0, 0.0, 0.0
    dt = U[p + P_DT]
    command = int(U[port + SIDE_SCRATCH])  # the network port's velocity (3), then the coupling torques (n)
    fe = int(U[H_R_FE])
    dissipated = 0.0
    if kind == WAVE:
        for i in range(3):
            U[f + i] = 0.0
        fx, fy, fz = wave_coupling(U, port, 0), wave_coupling(U, port, 1), wave_coupling(U, port, 2)
    elif kind == FOUR:  # force-level channels on the translation; the OSC asks no translational acceleration
        for i in range(3):
            U[f + i] = 0.0
        fx = slave_channels(U, p, s, h, tip, tipv, fe, 0)
        fy = slave_channels(U, p, s, h, tip, tipv, fe, 1)
        fz = slave_channels(U, p, s, h, tip, tipv, fe, 2)
    elif kind == TDPA:  # the admittance-type PC on the command p_d (MODELS.md 9.6)
        for i in range(3):
            U[command + i] = (U[s + S_PSTAR + i] - U[s + S_XD + i]) / dt
        power = -(U[fe] * U[command] + U[fe + 1] * U[command + 1] + U[fe + 2] * U[command + 2])
        pc = held_allowance(U, port) - (U[s + B_OUT] + dt * (-power if power < 0.0 else 0.0))
        if power < 0.0 and pc < 0.0:
            c = pc / (dt * squared_norm(U, fe, 3))
            for i in range(3):
                U[command + i] += c * U[fe + i]
            dissipated = -pc / dt
        kp, dp = U[p + P_KP], U[p + P_DP]
        for i in range(3):
            U[f + i] = kp * (U[s + S_XD + i] - U[tip + i]) + dp * (U[command + i] - U[tipv + i])
    else:
        kp, dp = U[p + P_KP], U[p + P_DP]
        for i in range(3):
            U[f + i] = kp * (U[s + S_PSTAR + i] - U[tip + i]) + dp * (U[s + S_VSTAR + i] - U[tipv + i])
    # y: the null-space damping, on the chain joints
    bn = U[p + P_BN]
    for j in range(n):
        U[y + j] = bn * U[dq + j] if U[tw + W_CHAIN + j] != 0.0 else 0.0
    # X = M^-1 J^T (M factored in place: its block is rewritten every step)
    cholesky(U, m, n)
    column = g  # g's block is free until gravity is computed below: one column of J^T at a time
    for r in range(6):
        for j in range(n):
            U[column + j] = U[jac + r * n + j]
        cholesky_solve(U, m, n, U, column)
        for j in range(n):
            U[x + j * 6 + r] = U[column + j]
    # A = J X + mu I; rhs = a* + X^T y
    mu = U[p + P_MU]
    for r in range(6):
        for c in range(6):
            total = 0.0
            for j in range(n):
                total += U[jac + r * n + j] * U[x + j * 6 + c]
            U[a + r * 6 + c] = total + (mu if r == c else 0.0)
        extra = 0.0
        for j in range(n):
            extra += U[x + j * 6 + r] * U[y + j]
        U[f + r] += extra
    if cholesky(U, a, 6) == 0.0:
        cholesky_solve(U, a, 6, U, f)
    else:
        for r in range(6):
            U[f + r] = 0.0
    U[f] += fx
    U[f + 1] += fy
    U[f + 2] += fz
    gravity_compensation(U, port, xpos, xmat, U, p + int(U[p + P_A_THETA]), g)
    kj, bj = U[p + P_KJ], U[p + P_BJ]
    home = p + int(U[p + P_A_HOME])
    jaw = int(U[p + P_JAW_JOINT])
    coupling = command + 3  # the OSC's torques on the tip chain (0 off it): what task_tank's tank pays for
    for j in range(n):
        U[coupling + j] = 0.0
        if U[tw + W_CHAIN + j] != 0.0:
            total = 0.0
            for r in range(6):
                total += U[jac + r * n + j] * U[f + r]
            U[coupling + j] = total - U[y + j]
            U[tau + j] = U[g + j] + total - U[y + j]
        else:
            target = U[s + S_JAW] if j == jaw else U[home + j]
            U[tau + j] = U[g + j] + kj * (target - U[q + j]) - bj * U[dq + j]
    if kind == TANK:  # the passivity layer: send, receive, then pay for tau_d . q' (MODELS.md 9.3, 9.6)
        tank_exchange(U, s, U[p + P_RHO], U[p + P_HMAX], s + S_SENT, s + S_CREDITED, U[h + M_SENT])
        asked = 0.0
        for j in range(n):
            asked += U[coupling + j] * U[dq + j]
        scale = tank_scale(U[s + B_TANK], U[p + P_HMIN], dt * asked)
        paid = 0.0
        for j in range(n):
            if U[tw + W_CHAIN + j] != 0.0:
                U[coupling + j] = scale * U[coupling + j]
                U[tau + j] = U[g + j] + U[coupling + j]
                paid += U[coupling + j] * U[dq + j]
        U[s + B_TANK] -= dt * paid
        keep_book(U, port, dt, coupling, dq, n, 0.0)
        tank_allowance(U, p, s)
    elif kind == WAVE:  # x_d(k+1) = x_d(k) + dt x_d'; the book on the wave port (F_c,s, x_d')
        b, c2b = U[p + P_WB], U[p + P_SQRT_2B]
        U[command] = (c2b * U[h + F_WAVE] - fx) / b
        U[command + 1] = (c2b * U[h + F_WAVE + 1] - fy) / b
        U[command + 2] = (c2b * U[h + F_WAVE + 2] - fz) / b
        U[coupling], U[coupling + 1], U[coupling + 2] = fx, fy, fz
        keep_book(U, port, dt, coupling, command, 3, 0.0)
        U[s + S_XD] = U[s + S_XD] + dt * ((c2b * U[h + F_WAVE] - fx) / b)
        U[s + S_XD + 1] = U[s + S_XD + 1] + dt * ((c2b * U[h + F_WAVE + 1] - fy) / b)
        U[s + S_XD + 2] = U[s + S_XD + 2] + dt * ((c2b * U[h + F_WAVE + 2] - fz) / b)
    elif kind == TDPA:  # the book on (F_e, v); p_d(k+1) = p_d(k) + dt v
        keep_book(U, port, dt, fe, command, 3, dissipated)
        for i in range(3):
            U[s + S_XD + i] += dt * U[command + i]
    elif kind == FOUR:  # the book on (F_cs, v_s)
        U[command], U[command + 1], U[command + 2] = fx, fy, fz
        keep_book(U, port, dt, command, tipv, 3, 0.0)
    else:  # task_pf, task_pp, task_mmt: the book on (F_e, v*)
        keep_book(U, port, dt, fe, s + S_VSTAR, 3, 0.0)
        if kind == MMT:
            estimate(U, port, s + S_ESTIMATOR, U[p + P_FORGET], U[p + P_CONTACT])
    # the row: target, its orientation, the errors, the jaw, the RCM
    row = int(U[H_R_TASK])
    for i in range(3):
        U[row + R_TARGET + i] = U[s + S_PSTAR + i]
    mat_to_quat(U, s + S_RSTAR, U, row + R_TARGET_QUAT)
    U[row + R_ORIENTATION] = rotation_angle(U, tw + W_R, U, s + S_RSTAR)
    U[row + R_HELD_CLUTCH] = U[h + F_CLUTCH]
    U[row + R_JAW] = U[s + S_JAW]
    U[row + R_RCM] = U[tw + W_DRIFT]


@kernel
def rendered_model(U, p, s, h, tip, tipv):
    """task_mmt's F_m (MODELS.md 9.6): the held model at the master's own pose mapped into the slave's
    space, p^ = a_s + s R (p_m - a_m), v^ = s R x_m'; F_s = (k (z_0 - z) - b z') n while z = p^ . n < z_0,
    and F_m = k_f R^T F_s."""
    scale, r = U[p + P_SCALE], p + P_REG
    dx, dy, dz = rotate(U, r, scale * (U[tip] - U[h + B_AM]), scale * (U[tip + 1] - U[h + B_AM + 1]),
                        scale * (U[tip + 2] - U[h + B_AM + 2]))
    vx, vy, vz = rotate(U, r, scale * U[tipv], scale * U[tipv + 1], scale * U[tipv + 2])
    nx, ny, nz = U[h + M_MODEL + 4], U[h + M_MODEL + 5], U[h + M_MODEL + 6]
    z = (U[h + B_AS] + dx) * nx + (U[h + B_AS + 1] + dy) * ny + (U[h + B_AS + 2] + dz) * nz
    rest = U[h + M_MODEL + 3]
    if z >= rest:
        return 0.0, 0.0, 0.0
    magnitude = U[h + M_MODEL + 1] * (rest - z) - U[h + M_MODEL + 2] * (vx * nx + vy * ny + vz * nz)
    kf = U[p + P_KF]
    return rotate_t(U, r, kf * magnitude * nx, kf * magnitude * ny, kf * magnitude * nz)


@kernel
def master_channels(U, port, p, h, tip, tipv):
    """task_four_channel's F_m = k_f R^T F~ (MODELS.md 9.6): the master's pose, velocity and hand force in
    the slave's space against the held slave sample."""
    scale, r, kf = U[p + P_SCALE], p + P_REG, U[p + P_KF]
    dx, dy, dz = rotate(U, r, scale * (U[tip] - U[h + B_AM]), scale * (U[tip + 1] - U[h + B_AM + 1]),
                        scale * (U[tip + 2] - U[h + B_AM + 2]))
    vx, vy, vz = rotate(U, r, scale * U[tipv], scale * U[tipv + 1], scale * U[tipv + 2])
    hand = int(U[port + SIDE_MEASURED])
    hx, hy, hz = rotate(U, r, U[hand] / kf, U[hand + 1] / kf, U[hand + 2] / kf)
    cmv, cmp_, c4v, c4p, c2, c6 = U[p + P_CMV], U[p + P_CMP], U[p + P_C4V], U[p + P_C4P], U[p + P_C2], U[p + P_C6]
    own = (U[h + B_AS] + dx, U[h + B_AS + 1] + dy, U[h + B_AS + 2] + dz)
    rate = (vx, vy, vz)
    force = (hx, hy, hz)
    f0 = (-(cmv * rate[0] + cmp_ * own[0]) - (c4v * U[h + M_VELOCITY] + c4p * U[h + B_P])
          + c6 * force[0] - c2 * U[h + B_FE])
    f1 = (-(cmv * rate[1] + cmp_ * own[1]) - (c4v * U[h + M_VELOCITY + 1] + c4p * U[h + B_P + 1])
          + c6 * force[1] - c2 * U[h + B_FE + 1])
    f2 = (-(cmv * rate[2] + cmp_ * own[2]) - (c4v * U[h + M_VELOCITY + 2] + c4p * U[h + B_P + 2])
          + c6 * force[2] - c2 * U[h + B_FE + 2])
    return rotate_t(U, r, kf * f0, kf * f1, kf * f2)


@kernel
def slave_channels(U, p, s, h, tip, tipv, fe, axis):
    """task_four_channel's F_cs on one axis (N, MODELS.md 9.6)."""
    r, kf = p + P_REG, U[p + P_KF]
    row = r + 3 * axis
    hand = (U[row] * U[h + M_HAND] + U[row + 1] * U[h + M_HAND + 1] + U[row + 2] * U[h + M_HAND + 2]) / kf
    return (-(U[p + P_CSV] * U[tipv + axis] + U[p + P_CSP] * U[tip + axis])
            + (U[p + P_C1V] * U[s + S_VSTAR + axis] + U[p + P_C1P] * U[s + S_PSTAR + axis])
            + U[p + P_C3] * hand - U[p + P_C5] * U[fe + axis])


@kernel
def tank_allowance(U, p, s):
    """MODELS.md 9.3's allowance: H_0 - H_min + E_in + R - S (the violation is then H_min - H)."""
    U[s + B_ALLOWANCE] = U[p + P_H0] - U[p + P_HMIN] + U[s + B_IN] + U[s + S_CREDITED] - U[s + S_SENT]


# == the hand on the handle ========================================================================

@kernel
def hand_torque(U, port, t):
    """tau_h = K_r e_h - B_r w_m into the row (N m): the hand holds R_d = Exp(r_d(t)) R_m(0), r_d the
    minimum-jerk axis-angle of the 7-column waypoints (MODELS.md 8). Computed at the master's torque
    stage from step k's state alone, and applied at its tip with F_h."""
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S])
    tw = int(U[port + SIDE_TASK])
    row = int(U[H_R_TASK])
    rows = p + int(U[p + P_A_ROT])
    rx, ry, rz = 0.0, 0.0, 0.0
    if int(U[rows]) > 0:
        waypoint_target(U, rows, t, 3, U, row + R_HAND_TORQUE)
        rx, ry, rz = U[row + R_HAND_TORQUE], U[row + R_HAND_TORQUE + 1], U[row + R_HAND_TORQUE + 2]
    d = ws(U, port, WA, int(U[port + SIDE_N]))  # the master's A block is free: it runs no OSC
    exp_rotation(rx, ry, rz, U, d + 9)
    matmul(U, d + 9, 0, U, s + S_RM0, 0, U, d)
    ex, ey, ez = orientation_error(U, tw + W_R, U, d)
    kr, br = U[p + P_KR], U[p + P_BR]
    w = tw + W_OMEGA
    U[row + R_HAND_TORQUE] = kr * ex - br * U[w]
    U[row + R_HAND_TORQUE + 1] = kr * ey - br * U[w + 1]
    U[row + R_HAND_TORQUE + 2] = kr * ez - br * U[w + 2]


# == the laws' kernels (each law file is these with its KIND) ======================================

@kernel
def message(U, port):
    """This side's message at step k (t_k = k dt, as the composer computes it)."""
    if U[int(U[port + SIDE_LAW_P]) + P_SIDE] == 0.0:
        master_message(U, port, U[H_STEP] * U[H_DT])
    else:
        slave_message(U, port)


@kernel
def torque(U, port, xpos, xmat):
    """This side's torques at step k; the law's state advances to k + 1."""
    if U[int(U[port + SIDE_LAW_P]) + P_SIDE] == 0.0:
        master_torque(U, port, xpos, xmat, U[H_STEP] * U[H_DT])
    else:
        slave_torque(U, port, xpos, xmat)


# == metrics =======================================================================================

@kernel
def accumulate(U, acc, tracking, dim):
    """A logged sample: ``|e_p|``, the orientation error, ``|F_m + k_f R^T F_e,h|`` and the RCM drift."""
    row = int(U[H_R_TASK])
    e = 0.0
    for i in range(dim):
        e += U[tracking + i] * U[tracking + i]
    e = math.sqrt(e)
    o = U[row + R_ORIENTATION]
    fb = 0.0
    for i in range(3):
        fb += U[row + R_FEEDBACK_ERROR + i] * U[row + R_FEEDBACK_ERROR + i]
    fb = math.sqrt(fb)
    U[acc + A_N] += 1.0
    U[acc + A_TRACK_SQ] += e * e
    U[acc + A_ORI_SQ] += o * o
    U[acc + A_FB_SQ] += fb * fb
    if e > U[acc + A_TRACK_PEAK]:
        U[acc + A_TRACK_PEAK] = e
    if o > U[acc + A_ORI_PEAK]:
        U[acc + A_ORI_PEAK] = o
    if fb > U[acc + A_FB_PEAK]:
        U[acc + A_FB_PEAK] = fb
    if U[row + R_RCM] > U[acc + A_RCM_PEAK]:
        U[acc + A_RCM_PEAK] = U[row + R_RCM]
