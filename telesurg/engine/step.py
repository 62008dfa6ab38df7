"""The closed-loop step, written once: both engines run this composer of the models' kernels.

:func:`control_call` is what ``mjcb_control`` runs on every call MuJoCo makes
-- the native engine compiles it into a numba ``@cfunc``, the python engine
calls it as plain Python over a list. It keeps no state of its own: everything
is in the buffer ``U`` (layout in telesurg.layout). It

- returns at once on a later call of the same step (RK4 calls the callback
  four times a step, its 4th stage at t + h: calls are counted, so only the
  first call of each step samples; the outputs written then are held);
- re-initialises the run when MuJoCo's time is back at 0 after steps were
  taken (``mujoco.rollout`` does not reset userdata between rollouts);
- is inert once the run has diverged, failed or ended.

:func:`sample_step` is the order of the docs/concepts/closed-loop.md::

    1. q, q' of both arms; their tips' positions and velocities
    2. F_h(k) from the operator, F_e(k) from the tissue
    3. channels: receive what became playable at k; messages; send packet k
    4. tau_m(k), tau_s(k); the laws advance their state
    5. write tau, F_h at the master tip, -F_e at the slave tip, +F_e on the tissue
    6. events, accumulators, and at sampled steps the bounds and the row

A user's component (python engine) takes the place of its kernel through
telesurg.engine.hooks.
"""

from __future__ import annotations

from telesurg import metrics
from telesurg.arms import kernels as arm
from telesurg.control import law_message, law_torque, task
from telesurg.engine.checks import sample_out_of_bounds, torques_in_bounds
from telesurg.engine.hooks import (
    STAGE_MESSAGE,
    STAGE_OPERATOR,
    STAGE_RECEIVE,
    STAGE_SEND,
    STAGE_TISSUE,
    STAGE_TORQUE,
    user_stage,
)
from telesurg.kernel import kernel
from telesurg.layout import (
    B_ALLOWANCE,
    B_IN,
    B_OUT,
    DIVERGED,
    EVENT_WIDTH,
    H_ACCUMULATORS,
    H_BOOK,
    H_CALLS,
    H_CALLS_PER_STEP,
    H_CT,
    H_DIVERGED_T,
    H_DT,
    H_EVENT_CAP,
    H_EVENT_COUNT,
    H_EVENTS,
    H_FINAL,
    H_IMAGE,
    H_LAST_STEP,
    H_LOG_COUNT,
    H_LOG_EVERY,
    H_LOG_MAP,
    H_MASTER,
    H_MESSAGE,
    H_MOTION,
    H_NQ,
    H_P_BACKWARD,
    H_P_FORWARD,
    H_P_MOTION,
    H_P_OPERATOR,
    H_P_TISSUE,
    H_PASSIVITY_ACC,
    H_PAYLOAD,
    H_R_ACTIVE,
    H_R_AGE_B,
    H_R_AGE_F,
    H_R_CONTACT,
    H_R_FE,
    H_R_FH,
    H_R_HEIGHT,
    H_R_PENETRATION,
    H_R_QPOS,
    H_R_REMOTE,
    H_R_SYNC,
    H_R_TASK,
    H_R_TISSUE_POS,
    H_R_TISSUE_QUAT,
    H_REASON,
    H_ROW,
    H_ROW_CAP,
    H_ROW_COUNT,
    H_ROW_WIDTH,
    H_ROWS,
    H_S_BACKWARD,
    H_S_FORWARD,
    H_S_OPERATOR,
    H_S_TISSUE,
    H_SAMPLE_EVERY,
    H_SLAVE,
    H_STATE,
    H_STATE_SIZE,
    H_STATUS,
    H_STEP,
    H_TASK,
    H_TASK_ACC,
    H_TISSUE_AXIS,
    H_TISSUE_BODY,
    H_UNILATERAL,
    H_USER_CHANNEL,
    H_USER_OPERATOR,
    H_USER_TISSUE,
    H_WAVE,
    H_XFRC_T,
    H_ZERO,
    P_FORCE_SQ,
    P_TRANSPARENCY_N,
    P_TRANSPARENCY_SQ,
    P_VIOLATION_M,
    R_STEP,
    R_T,
    REASON_NONFINITE,
    REASON_TORQUE,
    REASON_WARNING,
    RUNNING,
    SIDE_ARM,
    SIDE_DIM,
    SIDE_DQ,
    SIDE_FORCE,
    SIDE_LAW,
    SIDE_LAW_S,
    SIDE_N,
    SIDE_NTHETA,
    SIDE_OUT,
    SIDE_Q,
    SIDE_QUAT,
    SIDE_ROLE,
    SIDE_SCRATCH,
    SIDE_TASK,
    SIDE_TAU,
    SIDE_THETA,
    SIDE_TIP,
    SIDE_TIPV,
    SIDE_USER,
    SIDE_WORK,
)
from telesurg.motion import motion
from telesurg.network import channel
from telesurg.operator import operator_force
from telesurg.tissue import contact

PLANAR = 0.0  # H_TISSUE_AXIS: the tissue in planar2's plane; else in space (telesurg.tissue.contact)


@kernel
def reinitialise(U):
    """A new run: the state from its image, the bookkeeping to zero."""
    state, image, size = int(U[H_STATE]), int(U[H_IMAGE]), int(U[H_STATE_SIZE])
    for i in range(size):
        U[state + i] = U[image + i]
    for h in (H_STATUS, H_DIVERGED_T, H_REASON, H_CALLS, H_STEP, H_FINAL, H_ROW_COUNT, H_EVENT_COUNT):
        U[h] = 0.0


@kernel
def diverge(U, reason, t):
    """Mark the run diverged at sim time t (s) for the REASON_* code ``reason``: it stops stepping."""
    U[H_STATUS] = DIVERGED
    U[H_REASON] = float(reason)
    U[H_DIVERGED_T] = t


@kernel
def control_call(U, time, qpos, qvel, ctrl, xfrc, xpos, xquat, xmat, xaxis, xanchor, site_xpos, site_xmat, qM,
                 warnings):
    """One mjcb_control call (see the module docstring)."""
    if time == 0.0 and U[H_STEP] != 0.0 and U[H_FINAL] == 0.0:
        reinitialise(U)
    calls = U[H_CALLS]
    U[H_CALLS] = 0.0 if calls + 1.0 >= U[H_CALLS_PER_STEP] else calls + 1.0
    if calls != 0.0 or U[H_STATUS] != RUNNING:
        return
    k = int(U[H_STEP])
    last = int(U[H_LAST_STEP])
    if k > last or (k == last and U[H_FINAL] == 0.0):
        return
    sample_step(U, k, qpos, qvel, ctrl, xfrc, xpos, xquat, xmat, xaxis, xanchor, site_xpos, site_xmat, qM, warnings)


@kernel
def push_event(U, t, kind):
    """Record a contact event (t in s; ``kind`` 1.0 made, 0.0 lost) in the event ring; dropped when full."""
    n = int(U[H_EVENT_COUNT])
    if n < int(U[H_EVENT_CAP]):
        e = int(U[H_EVENTS]) + n * EVENT_WIDTH
        U[e] = t
        U[e + 1] = kind
        U[H_EVENT_COUNT] = n + 1.0


@kernel
def silence(U, ctrl, xfrc, master, slave):
    """Zero this step's outputs: what is left of the chunk integrates unforced."""
    arm.clear_torques(U, int(U[master + SIDE_ARM]), ctrl)
    arm.clear_torques(U, int(U[slave + SIDE_ARM]), ctrl)
    arm.clear_tip_force(U, int(U[master + SIDE_ARM]), xfrc)
    arm.clear_tip_force(U, int(U[slave + SIDE_ARM]), xfrc)
    ft = int(U[H_XFRC_T])
    for i in range(6):
        xfrc[ft + i] = 0.0


@kernel
def sense(U, side, qpos, qvel, xaxis, xanchor, site_xpos):
    """One side's q, q' (rad, rad/s; m, m/s for a slide), tip and tip velocity (m, m/s) into its port.

    From the step's MjData (telesurg.arms.kernels.sense), before any model runs.
    """
    arm.sense(U, int(U[side + SIDE_ARM]), U, int(U[side + SIDE_WORK]), qpos, qvel, xaxis, xanchor, site_xpos,
              U, int(U[side + SIDE_Q]), int(U[side + SIDE_DQ]), int(U[side + SIDE_TIP]), int(U[side + SIDE_TIPV]))


@kernel
def sample_step(U, k, qpos, qvel, ctrl, xfrc, xpos, xquat, xmat, xaxis, xanchor, site_xpos, site_xmat, qM,
                warnings):
    """Step k: sample, run every model once, write the outputs, log, account."""
    dt = U[H_DT]
    t = k * dt
    final = U[H_FINAL] != 0.0
    sampled = final or k % int(U[H_SAMPLE_EVERY]) == 0
    master, slave = int(U[H_MASTER]), int(U[H_SLAVE])
    row = int(U[H_ROW])
    n_m, n_s = int(U[master + SIDE_N]), int(U[slave + SIDE_N])
    dim_m, dim_s = int(U[master + SIDE_DIM]), int(U[slave + SIDE_DIM])

    # 1. both arms: q, q', the tips
    sense(U, master, qpos, qvel, xaxis, xanchor, site_xpos)
    sense(U, slave, qpos, qvel, xaxis, xanchor, site_xpos)
    task_space = U[H_TASK] != 0.0
    if task_space:  # the tips' rotations, Jacobians and mass matrices (MODELS.md 8)
        task.sense_side(U, master, site_xmat, site_xpos, xaxis, xanchor, qM)
        task.sense_side(U, slave, site_xmat, site_xpos, xaxis, xanchor, qM)

    # 2. operator and tissue
    fh, fe = int(U[H_R_FH]), int(U[H_R_FE])
    if U[H_USER_OPERATOR] != 0.0:
        user_stage(U, STAGE_OPERATOR, 0, k)
    else:
        operator_force(U, int(U[H_P_OPERATOR]), U, int(U[H_S_OPERATOR]), t, U, int(U[master + SIDE_TIP]), U,
                       int(U[master + SIDE_TIPV]), U, fh)
    active, surface, surface_rate = motion(int(U[H_MOTION]), U, int(U[H_P_MOTION]), t)
    pt, st = int(U[H_P_TISSUE]), int(U[H_S_TISSUE])
    was_in_contact = U[st + contact.IN_CONTACT]
    tip, tipv = int(U[slave + SIDE_TIP]), int(U[slave + SIDE_TIPV])
    if U[H_USER_TISSUE] != 0.0:
        user_stage(U, STAGE_TISSUE, 1, k)
        active = U[int(U[H_R_ACTIVE])]
    elif U[H_TISSUE_AXIS] == PLANAR:
        fex, fey = contact.tissue_force(U, pt, U, st, U[tip], U[tip + 1], U[tipv], U[tipv + 1], active, surface,
                                        surface_rate)
        U[fe] = fex
        U[fe + 1] = fey
    else:
        contact.spatial_force(U, pt, U, st, U, tip, tipv, fe, active, surface, surface_rate)

    # 3. network: what arrived, the messages, what leaves
    pf, sf = int(U[H_P_FORWARD]), int(U[H_S_FORWARD])
    pb, sb = int(U[H_P_BACKWARD]), int(U[H_S_BACKWARD])
    user_channel = U[H_USER_CHANNEL] != 0.0
    if user_channel:
        user_stage(U, STAGE_RECEIVE, 0, k)
        user_stage(U, STAGE_RECEIVE, 1, k)
    else:
        channel.receive(U, pf, U, sf, k)
        channel.receive(U, pb, U, sb, k)
    for side in (master, slave):
        if U[side + SIDE_USER] != 0.0:
            user_stage(U, STAGE_MESSAGE, U[side + SIDE_ROLE], k)
        else:
            law_message(int(U[side + SIDE_LAW]), U, side)
    out_m, out_s = int(U[master + SIDE_OUT]), int(U[slave + SIDE_OUT])
    q_m, tip_m = int(U[master + SIDE_Q]), int(U[master + SIDE_TIP])
    message = int(U[H_MESSAGE])
    for j in range(n_m):  # the master's payload: its message, then its q and tip
        U[out_m + message + j] = U[q_m + j]
    for i in range(dim_m):
        U[out_m + message + n_m + i] = U[tip_m + i]
    book = int(U[H_BOOK])
    if book >= 0:  # each packet carries its sender's E_in through step k - 1 (MODELS.md 9.1)
        U[out_m + book] = U[int(U[master + SIDE_LAW_S]) + B_IN]
        U[out_s + book] = U[int(U[slave + SIDE_LAW_S]) + B_IN]
    width = int(U[H_PAYLOAD])
    if k == 0:
        zero = U[H_WAVE] != 0.0
        channel.hold_initial(U, sf, U, out_m, width, zero, int(U[H_ZERO]))
        channel.hold_initial(U, sb, U, out_s, width, zero, int(U[H_ZERO]))
    if user_channel:
        user_stage(U, STAGE_SEND, 0, k)
        user_stage(U, STAGE_SEND, 1, k)
    else:
        channel.send(U, pf, U, 0, U, sf, k, U, out_m)
        channel.send(U, pb, U, 0, U, sb, k, U, out_s)
    held_f, held_b = U[sf + channel.HELD_STEP], U[sb + channel.HELD_STEP]
    age_f = k - (held_f if held_f > 0.0 else 0.0)
    age_b = k - (held_b if held_b > 0.0 else 0.0)

    # 4. torques; theta_hat(k) is logged before torque() advances it
    for side in (master, slave):
        if sampled:
            theta, state = int(U[side + SIDE_THETA]), int(U[side + SIDE_LAW_S])
            for i in range(int(U[side + SIDE_NTHETA])):
                U[theta + i] = U[state + i]
        if U[side + SIDE_USER] != 0.0:
            user_stage(U, STAGE_TORQUE, U[side + SIDE_ROLE], k)
        else:
            law_torque(int(U[side + SIDE_LAW]), U, side, xpos, xmat)
    if not (torques_in_bounds(U, master) and torques_in_bounds(U, slave)):
        diverge(U, REASON_TORQUE, t)
        silence(U, ctrl, xfrc, master, slave)
        return

    # 5. outputs, held over the step
    arm_m, arm_s = int(U[master + SIDE_ARM]), int(U[slave + SIDE_ARM])
    arm.write_torques(U, arm_m, ctrl, U, int(U[master + SIDE_TAU]))
    arm.write_torques(U, arm_s, ctrl, U, int(U[slave + SIDE_TAU]))
    height = U[st + contact.HEIGHT]
    ctrl[int(U[H_CT])] = height - U[st + contact.REST]  # the drawn tissue body follows HEIGHT about its rest
    arm.apply_tip_force(U, arm_m, xfrc, U, fh)
    if task_space:
        arm.apply_tip_torque(U, arm_m, xfrc, U, int(U[H_R_TASK]) + task.R_HAND_TORQUE)
    on_slave = int(U[slave + SIDE_FORCE])
    for i in range(dim_s):
        U[on_slave + i] = -U[fe + i]
    arm.apply_tip_force(U, arm_s, xfrc, U, on_slave)
    ft = int(U[H_XFRC_T])
    if dim_s == 2:
        xfrc[ft + 2] = U[fe + 1]
    else:
        for i in range(3):
            xfrc[ft + i] = U[fe + i]

    # 6. events and accounting
    passivity = int(U[H_PASSIVITY_ACC])
    if book >= 0:  # each side's E_out(k) - A(k), the largest so far
        for i, side in enumerate((master, slave)):
            law_state = int(U[side + SIDE_LAW_S])
            excess = U[law_state + B_OUT] - U[law_state + B_ALLOWANCE]
            if excess > U[passivity + P_VIOLATION_M + i]:
                U[passivity + P_VIOLATION_M + i] = excess
    in_contact = U[st + contact.IN_CONTACT]
    if U[H_UNILATERAL] != 0.0 and in_contact != was_in_contact:
        push_event(U, t, in_contact)
    m = int(U[H_ACCUMULATORS])
    metrics.accumulate_every_sample(U, m, age_f, age_b, in_contact)
    if not final:
        if task_space:  # the hand's torque on the handle is the operator's too
            U[m + metrics.OPERATOR_IN] += dt * metrics.dot(U, int(U[H_R_TASK]) + task.R_HAND_TORQUE, U,
                                                           int(U[master + SIDE_TASK]) + task.W_OMEGA, 3)
        metrics.accumulate_step(U, m, dt, U, fh, int(U[master + SIDE_TIPV]), fe, tipv, dim_m, dim_s)
    U[H_STEP] = k + 1.0
    if not sampled:
        return

    # 7. a sample: bounds, the log row, the summary's statistics
    reason = sample_out_of_bounds(U, master, slave, fh, dim_m, fe, dim_s)
    if reason != REASON_NONFINITE:  # a non-finite sample is never logged
        hf = sf + channel.HELD
        q_s, sync = int(U[slave + SIDE_Q]), int(U[H_R_SYNC])
        if task_space:  # the tip's tracking error e_p = p* - p_s
            target = int(U[H_R_TASK]) + task.R_TARGET
            for i in range(3):
                U[sync + i] = U[target + i] - U[tip + i]
        else:
            for j in range(n_s):
                U[sync + j] = U[hf + message + j] - U[q_s + j]
        penetration = U[st + contact.PENETRATION] if U[H_UNILATERAL] != 0.0 else 0.0
        if final or k % int(U[H_LOG_EVERY]) == 0:
            metrics.accumulate_sample(U, m, t, U, sync, fe, dim_s, penetration if penetration > 0.0 else 0.0,
                                      U, int(U[master + SIDE_THETA]), int(U[slave + SIDE_THETA]))
            if task_space:
                task.accumulate(U, int(U[H_TASK_ACC]), sync, 3)
            elif n_m == n_s and (U[H_UNILATERAL] == 0.0 or in_contact != 0.0):
                # transparency (MODELS.md 9.4): tau_h = J_m^T F_h against tau_e = J_s^T F_e, in contact
                th, te = int(U[master + SIDE_SCRATCH]), int(U[slave + SIDE_SCRATCH])
                arm.jacobian_transpose(U, int(U[master + SIDE_ARM]), U, int(U[master + SIDE_WORK]), U, q_m,
                                       tip_m, U, fh, th)
                arm.jacobian_transpose(U, int(U[slave + SIDE_ARM]), U, int(U[slave + SIDE_WORK]), U, q_s,
                                       tip, U, fe, te)
                for j in range(n_s):
                    U[passivity + P_TRANSPARENCY_SQ] += (U[th + j] - U[te + j]) * (U[th + j] - U[te + j])
                    U[passivity + P_FORCE_SQ] += U[te + j] * U[te + j]
                U[passivity + P_TRANSPARENCY_N] += 1.0
        n = int(U[H_ROW_COUNT])
        if n < int(U[H_ROW_CAP]):
            U[row + R_STEP] = float(k)
            U[row + R_T] = t
            U[int(U[H_R_HEIGHT])] = height
            remote = int(U[H_R_REMOTE])
            for i in range(dim_m):
                U[remote + i] = U[hf + message + n_m + i]
            U[int(U[H_R_AGE_F])] = age_f * dt
            U[int(U[H_R_AGE_B])] = age_b * dt
            U[int(U[H_R_PENETRATION])] = penetration
            U[int(U[H_R_CONTACT])] = in_contact
            U[int(U[H_R_ACTIVE])] = active
            tb = int(U[H_TISSUE_BODY])
            at = int(U[H_R_TISSUE_POS])
            for i in range(3):
                U[at + i] = xpos[3 * tb + i]
            at = int(U[H_R_TISSUE_QUAT])
            for i in range(4):
                U[at + i] = xquat[4 * tb + i]
            log_map = int(U[H_LOG_MAP])
            for i in range(int(U[H_LOG_COUNT])):  # the law's own fields: its energy book, its estimates
                dst, src = int(U[log_map + 3 * i]), int(U[log_map + 3 * i + 1])
                for j in range(int(U[log_map + 3 * i + 2])):
                    U[dst + j] = U[src + j]
            for side in (master, slave):
                quat = int(U[side + SIDE_QUAT])
                if quat >= 0:
                    arm.tip_quaternion(U, int(U[side + SIDE_ARM]), site_xmat, U, quat)
            at = int(U[H_R_QPOS])
            for i in range(int(U[H_NQ])):
                U[at + i] = qpos[i]
            width = int(U[H_ROW_WIDTH])
            r = int(U[H_ROWS]) + n * width
            for i in range(width):
                U[r + i] = U[row + i]
            U[H_ROW_COUNT] = n + 1.0
    if reason == 0 and warnings > 0:
        reason = REASON_WARNING
    if reason != 0:
        diverge(U, reason, t)
