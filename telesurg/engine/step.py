"""The native engine's whole closed-loop step, composed from the models' kernels.

:func:`control_call` is what the native ``mjcb_control`` runs on every call
MuJoCo makes. It keeps no state of its own: everything is in the userdata
buffer ``U`` (layout in telesurg.engine.layout). It

- returns at once on a later call of the same step (RK4 calls the callback
  four times a step, its 4th stage at t + h: calls are counted, so only the
  first call of each step samples; the outputs written then are held);
- re-initialises the run when MuJoCo's time is back at 0 after steps were
  taken (``mujoco.rollout`` does not reset userdata between rollouts);
- is inert once the run has diverged or ended.

:func:`sample_step` is the per-step order of the README's "Discrete-time
semantics", the same as the python engine's telesurg.engine.python.ClosedLoop.
"""

from __future__ import annotations

from telesurg import metrics
from telesurg.control import adaptive, law_message, law_torque
from telesurg.dynamics import tip_terms
from telesurg.engine.checks import sample_out_of_bounds, torque_in_bounds
from telesurg.engine.layout import (
    DIVERGED,
    EVENT_WIDTH,
    H_ACCUMULATORS,
    H_CALLS,
    H_CALLS_PER_STEP,
    H_CM1,
    H_CM2,
    H_CS1,
    H_CS2,
    H_CT,
    H_DIVERGED_T,
    H_DT,
    H_EVENT_CAP,
    H_EVENT_COUNT,
    H_EVENTS,
    H_FINAL,
    H_IMAGE,
    H_L1M,
    H_L1S,
    H_L2M,
    H_L2S,
    H_LAST_STEP,
    H_LAW,
    H_LOG_EVERY,
    H_MOTION,
    H_P_BACKWARD,
    H_P_FORWARD,
    H_P_MASTER,
    H_P_MOTION,
    H_P_OPERATOR,
    H_P_SLAVE,
    H_P_TISSUE,
    H_QM1,
    H_QM2,
    H_QS1,
    H_QS2,
    H_REASON,
    H_ROW_CAP,
    H_ROW_COUNT,
    H_ROW_WIDTH,
    H_ROWS,
    H_S_BACKWARD,
    H_S_FORWARD,
    H_S_MASTER,
    H_S_OPERATOR,
    H_S_SLAVE,
    H_S_TISSUE,
    H_SAMPLE_EVERY,
    H_STATE,
    H_STATE_SIZE,
    H_STATUS,
    H_STEP,
    H_TISSUE_BODY,
    H_UNILATERAL,
    H_VM1,
    H_VM2,
    H_VS1,
    H_VS2,
    H_WAVE,
    H_XFRC_M,
    H_XFRC_S,
    H_XFRC_T,
    R_ACTIVE,
    R_AGE_B,
    R_AGE_F,
    R_CONTACT,
    R_DQM,
    R_DQS,
    R_FE,
    R_FH,
    R_HEIGHT,
    R_PENETRATION,
    R_QM,
    R_QPOS,
    R_QS,
    R_REMOTE,
    R_STEP,
    R_SYNC,
    R_T,
    R_TAUM,
    R_TAUS,
    R_THM,
    R_THS,
    R_TIPM,
    R_TIPS,
    R_TISSUE_POS,
    R_TISSUE_QUAT,
    REASON_NONFINITE,
    REASON_TORQUE,
    REASON_WARNING,
    RUNNING,
)
from telesurg.kernel import kernel
from telesurg.motion import motion
from telesurg.network import channel
from telesurg.operator import operator_force
from telesurg.tissue import contact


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
    U[H_STATUS] = DIVERGED
    U[H_REASON] = float(reason)
    U[H_DIVERGED_T] = t


@kernel
def control_call(U, time, qpos, qvel, ctrl, xfrc, xpos, xquat, warnings):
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
    sample_step(U, k, qpos, qvel, ctrl, xfrc, xpos, xquat, warnings)


@kernel
def push_event(U, t, kind):
    n = int(U[H_EVENT_COUNT])
    if n < int(U[H_EVENT_CAP]):
        e = int(U[H_EVENTS]) + n * EVENT_WIDTH
        U[e] = t
        U[e + 1] = kind
        U[H_EVENT_COUNT] = n + 1.0


@kernel
def sample_step(U, k, qpos, qvel, ctrl, xfrc, xpos, xquat, warnings):
    """Step k: sample, run every model once, write the outputs, log, account."""
    dt = U[H_DT]
    t = k * dt
    final = U[H_FINAL] != 0.0
    qm1, qm2 = qpos[int(U[H_QM1])], qpos[int(U[H_QM2])]
    dqm1, dqm2 = qvel[int(U[H_VM1])], qvel[int(U[H_VM2])]
    qs1, qs2 = qpos[int(U[H_QS1])], qpos[int(U[H_QS2])]
    dqs1, dqs2 = qvel[int(U[H_VS1])], qvel[int(U[H_VS2])]

    # 1. tips, from the true link lengths
    xm, ym, vxm, vym = tip_terms(qm1, qm2, dqm1, dqm2, U[H_L1M], U[H_L2M])
    xs, ys, vxs, vys = tip_terms(qs1, qs2, dqs1, dqs2, U[H_L1S], U[H_L2S])

    # 2. operator and tissue
    fhx, fhy = operator_force(U, int(U[H_P_OPERATOR]), U, int(U[H_S_OPERATOR]), t, xm, ym, vxm, vym)
    active, surface, surface_rate = motion(int(U[H_MOTION]), U, int(U[H_P_MOTION]), t)
    pt, st = int(U[H_P_TISSUE]), int(U[H_S_TISSUE])
    was_in_contact = U[st + contact.IN_CONTACT]
    fex, fey = contact.tissue_force(U, pt, U, st, xs, ys, vxs, vys, active, surface, surface_rate)

    # 3. network: what arrived, the messages, what leaves
    pf, sf = int(U[H_P_FORWARD]), int(U[H_S_FORWARD])
    pb, sb = int(U[H_P_BACKWARD]), int(U[H_S_BACKWARD])
    channel.receive(U, pf, U, sf, k)
    channel.receive(U, pb, U, sb, k)
    law = int(U[H_LAW])
    pm, sm, ps, ss = int(U[H_P_MASTER]), int(U[H_S_MASTER]), int(U[H_P_SLAVE]), int(U[H_S_SLAVE])
    hf, hb = sf + channel.HELD, sb + channel.HELD
    mm0, mm1, mm2, mm3 = law_message(law, U, pm, U, sm, qm1, qm2, dqm1, dqm2, U[hb], U[hb + 1], U[hb + 2],
                                     U[hb + 3])
    ms0, ms1, ms2, ms3 = law_message(law, U, ps, U, ss, qs1, qs2, dqs1, dqs2, U[hf], U[hf + 1], U[hf + 2],
                                     U[hf + 3])
    if k == 0:
        if U[H_WAVE] != 0.0:  # the zero wave
            channel.hold_initial(U, sf, 0.0, 0.0, 0.0, 0.0, qm1, qm2, xm, ym)
            channel.hold_initial(U, sb, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        else:
            channel.hold_initial(U, sf, mm0, mm1, mm2, mm3, qm1, qm2, xm, ym)
            channel.hold_initial(U, sb, ms0, ms1, ms2, ms3, 0.0, 0.0, 0.0, 0.0)
    channel.send(U, pf, U, 0, U, sf, k, mm0, mm1, mm2, mm3, qm1, qm2, xm, ym)
    channel.send(U, pb, U, 0, U, sb, k, ms0, ms1, ms2, ms3, 0.0, 0.0, 0.0, 0.0)
    held_f, held_b = U[sf + channel.HELD_STEP], U[sb + channel.HELD_STEP]
    age_f = k - (held_f if held_f > 0.0 else 0.0)
    age_b = k - (held_b if held_b > 0.0 else 0.0)

    # 4. torques; theta_hat(k) is logged before torque() advances it
    if law == adaptive.CODE:
        tm1, tm2, tm3 = U[sm], U[sm + 1], U[sm + 2]
        ts1, ts2, ts3 = U[ss], U[ss + 1], U[ss + 2]
    else:
        tm1, tm2, tm3, ts1, ts2, ts3 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    taum1, taum2 = law_torque(law, U, pm, U, sm, qm1, qm2, dqm1, dqm2, U[hb], U[hb + 1], U[hb + 2], U[hb + 3])
    taus1, taus2 = law_torque(law, U, ps, U, ss, qs1, qs2, dqs1, dqs2, U[hf], U[hf + 1], U[hf + 2], U[hf + 3])
    cm1, cm2, cs1, cs2, ct = int(U[H_CM1]), int(U[H_CM2]), int(U[H_CS1]), int(U[H_CS2]), int(U[H_CT])
    if not torque_in_bounds(taum1, taum2, taus1, taus2):
        diverge(U, REASON_TORQUE, t)
        ctrl[cm1] = 0.0
        ctrl[cm2] = 0.0
        ctrl[cs1] = 0.0
        ctrl[cs2] = 0.0
        for i in range(6):  # and the tip forces: what is left of the chunk integrates unforced
            xfrc[int(U[H_XFRC_M]) + i] = 0.0
            xfrc[int(U[H_XFRC_S]) + i] = 0.0
            xfrc[int(U[H_XFRC_T]) + i] = 0.0
        return

    # 5. outputs, held over the step
    height = U[st + contact.HEIGHT]
    ctrl[cm1] = taum1
    ctrl[cm2] = taum2
    ctrl[cs1] = taus1
    ctrl[cs2] = taus2
    ctrl[ct] = height - U[st + contact.REST]  # the drawn tissue body follows HEIGHT about its rest
    fm, fs, ft = int(U[H_XFRC_M]), int(U[H_XFRC_S]), int(U[H_XFRC_T])
    xfrc[fm] = fhx
    xfrc[fm + 2] = fhy
    xfrc[fs] = -fex
    xfrc[fs + 2] = -fey
    xfrc[ft + 2] = fey

    # 6. events and accounting
    in_contact = U[st + contact.IN_CONTACT]
    if U[H_UNILATERAL] != 0.0 and in_contact != was_in_contact:
        push_event(U, t, in_contact)
    m = int(U[H_ACCUMULATORS])
    metrics.accumulate_every_sample(U, m, age_f, age_b, in_contact)
    if not final:
        metrics.accumulate_step(U, m, dt, fhx, fhy, vxm, vym, fex, fey, vxs, vys)
    U[H_STEP] = k + 1.0
    if not final and k % int(U[H_SAMPLE_EVERY]) != 0:
        return

    # 7. a sample: bounds, the log row, the summary's statistics
    reason = sample_out_of_bounds(qm1, qm2, qs1, qs2, dqm1, dqm2, dqs1, dqs2, tm1, tm2, tm3, ts1, ts2, ts3,
                                  fhx, fhy, fex, fey)
    if reason != REASON_NONFINITE:  # a non-finite sample is never logged
        e1, e2 = U[hf + 4] - qs1, U[hf + 5] - qs2
        penetration = U[st + contact.PENETRATION] if U[H_UNILATERAL] != 0.0 else 0.0
        if final or k % int(U[H_LOG_EVERY]) == 0:
            metrics.accumulate_sample(U, m, t, e1, e2, fex, fey, penetration if penetration > 0.0 else 0.0,
                                      tm1, tm2, tm3, ts1, ts2, ts3)
        n = int(U[H_ROW_COUNT])
        if n < int(U[H_ROW_CAP]):
            r = int(U[H_ROWS]) + n * int(U[H_ROW_WIDTH])
            U[H_ROW_COUNT] = n + 1.0
            U[r + R_STEP] = float(k)
            U[r + R_T] = t
            U[r + R_QM] = qm1
            U[r + R_QM + 1] = qm2
            U[r + R_DQM] = dqm1
            U[r + R_DQM + 1] = dqm2
            U[r + R_TAUM] = taum1
            U[r + R_TAUM + 1] = taum2
            U[r + R_THM] = tm1
            U[r + R_THM + 1] = tm2
            U[r + R_THM + 2] = tm3
            U[r + R_TIPM] = xm
            U[r + R_TIPM + 1] = ym
            U[r + R_QS] = qs1
            U[r + R_QS + 1] = qs2
            U[r + R_DQS] = dqs1
            U[r + R_DQS + 1] = dqs2
            U[r + R_TAUS] = taus1
            U[r + R_TAUS + 1] = taus2
            U[r + R_THS] = ts1
            U[r + R_THS + 1] = ts2
            U[r + R_THS + 2] = ts3
            U[r + R_TIPS] = xs
            U[r + R_TIPS + 1] = ys
            U[r + R_FH] = fhx
            U[r + R_FH + 1] = fhy
            U[r + R_FE] = fex
            U[r + R_FE + 1] = fey
            U[r + R_SYNC] = e1
            U[r + R_SYNC + 1] = e2
            U[r + R_HEIGHT] = height
            U[r + R_REMOTE] = U[hf + 6]
            U[r + R_REMOTE + 1] = U[hf + 7]
            U[r + R_AGE_F] = age_f * dt
            U[r + R_AGE_B] = age_b * dt
            U[r + R_PENETRATION] = penetration
            U[r + R_CONTACT] = in_contact
            U[r + R_ACTIVE] = active
            tb = int(U[H_TISSUE_BODY])
            for i in range(3):
                U[r + R_TISSUE_POS + i] = xpos[3 * tb + i]
            for i in range(4):
                U[r + R_TISSUE_QUAT + i] = xquat[4 * tb + i]
            for i in range(int(U[H_ROW_WIDTH]) - R_QPOS):
                U[r + R_QPOS + i] = qpos[i]
    if reason == 0 and warnings > 0:
        reason = REASON_WARNING
    if reason != 0:
        diverge(U, reason, t)
