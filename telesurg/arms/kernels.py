"""What the loop asks of an arm each step, in kernel form, dispatched on the arm's kinematics.

Two kinds (``P[p + chain.KIND]``):

- ``PLANAR2``: the paper's arm (NOTES.md eq. 3), in closed form: tip
  coordinates in its vertical plane, (horizontal, vertical) from the
  shoulder (task dimension 2), gravity G(q; theta) with the paper's three
  parameters, the tip force on link 2's centre of mass, which is the tip;
- ``CHAIN``: any arm file (telesurg.arms.mjcf), from MuJoCo's kinematics of
  the step (telesurg.arms.chain): the tip site relative to the arm's mount, in
  world axes (task dimension 3), G(q; theta) for theta's 10 parameters per
  body, the tip force on a massless body at the tip site.

Both read their joints from the same parameter block (telesurg.arms.mjcf.ArmStructure.pack).
"""

from __future__ import annotations

import math

from telesurg.arms import chain
from telesurg.dynamics import gravity_terms, tip_terms
from telesurg.kernel import kernel

PLANAR2, CHAIN = 0.0, 1.0

# planar2's extras (P[p + A_EXTRA] ...)
L1, L2, G_OVER_L1 = 0, 1, 2


@kernel
def sense(P, p, W, w, qpos, qvel, xaxis, xanchor, site_xpos, Q, q, dq, tip, tipv):
    """Step k's q, q' into Q[q:], Q[dq:]; the tip's position (m) into Q[tip:] and velocity (m/s) into Q[tipv:]."""
    n = int(P[p + chain.N])
    qa, da = p + int(P[p + chain.A_QPOS]), p + int(P[p + chain.A_DOF])
    for j in range(n):
        Q[q + j] = qpos[int(P[qa + j])]
        Q[dq + j] = qvel[int(P[da + j])]
    if P[p + chain.KIND] == PLANAR2:
        e = p + int(P[p + chain.A_EXTRA])
        x, y, vx, vy = tip_terms(Q[q], Q[q + 1], Q[dq], Q[dq + 1], P[e + L1], P[e + L2])
        Q[tip] = x
        Q[tip + 1] = y
        Q[tipv] = vx
        Q[tipv + 1] = vy
        return
    chain.motion_axes(P, p, W, w, xaxis, xanchor)
    s = 3 * int(P[p + chain.TIP_SITE])
    x, y, z = site_xpos[s], site_xpos[s + 1], site_xpos[s + 2]
    vx, vy, vz, wx, wy, wz = chain.tip_velocity(P, p, W, w, Q, dq, x, y, z)
    Q[tip] = x - P[p + chain.BASE_X]
    Q[tip + 1] = y - P[p + chain.BASE_Y]
    Q[tip + 2] = z - P[p + chain.BASE_Z]
    Q[tipv] = vx
    Q[tipv + 1] = vy
    Q[tipv + 2] = vz


@kernel
def gravity(P, p, W, w, xpos, xmat, Q, q, T, t, out):
    """G(q; theta) into Q[out:out+n] for parameters T[t:] (planar2: its 3; a chain: 10 per body + n).

    Needs :func:`sense` first (a chain's joint axes).
    """
    if P[p + chain.KIND] == PLANAR2:
        e = p + int(P[p + chain.A_EXTRA])
        g1, g2 = gravity_terms(Q[q], Q[q + 1], T[t + 1], T[t + 2], P[e + G_OVER_L1])
        Q[out] = g1
        Q[out + 1] = g2
        return
    chain.gravity(P, p, W, w, xpos, xmat, T, t, out, Q)


@kernel
def apply_tip_force(P, p, xfrc, Q, f):
    """The force Q[f:f+d] (N) on the tip, held in xfrc_applied until the next step (MuJoCo maps it
    through the arm at every stage of the step). planar2: its plane is the world's x-z plane."""
    b = 6 * int(P[p + chain.TIP_FRAME])
    if P[p + chain.KIND] == PLANAR2:
        xfrc[b] = Q[f]
        xfrc[b + 2] = Q[f + 1]
        return
    xfrc[b] = Q[f]
    xfrc[b + 1] = Q[f + 1]
    xfrc[b + 2] = Q[f + 2]


@kernel
def apply_tip_torque(P, p, xfrc, Q, f):
    """The torque Q[f:f+3] (N m, world axes) on a chain arm's tip frame, held like the force."""
    b = 6 * int(P[p + chain.TIP_FRAME])
    xfrc[b + 3] = Q[f]
    xfrc[b + 4] = Q[f + 1]
    xfrc[b + 5] = Q[f + 2]


@kernel
def clear_tip_force(P, p, xfrc):
    b = 6 * int(P[p + chain.TIP_FRAME])
    for i in range(6):
        xfrc[b + i] = 0.0


@kernel
def write_torques(P, p, ctrl, Q, tau):
    """Q[tau:tau+n] to the motors, each clipped to its torque limit (the logged torque is the applied one)."""
    n = int(P[p + chain.N])
    ca, la = p + int(P[p + chain.A_CTRL]), p + int(P[p + chain.A_LIMIT])
    for j in range(n):
        limit = P[la + j]
        value = Q[tau + j]
        if value > limit:
            value = limit
        elif value < -limit:
            value = -limit
        Q[tau + j] = value
        ctrl[int(P[ca + j])] = value


@kernel
def clear_torques(P, p, ctrl):
    n = int(P[p + chain.N])
    ca = p + int(P[p + chain.A_CTRL])
    for j in range(n):
        ctrl[int(P[ca + j])] = 0.0


@kernel
def tip_quaternion(P, p, site_xmat, Q, out):
    """The tip site's orientation in the world as a unit quaternion (w, x, y, z) into Q[out:out+4]."""
    mat_to_quat(site_xmat, 9 * int(P[p + chain.TIP_SITE]), Q, out)


@kernel
def mat_to_quat(R, r, Q, out):
    """Rotation matrix R[r:r+9] (row-major) to a unit quaternion (w, x, y, z) into Q[out:out+4]: MuJoCo's
    mju_mat2Quat, branch for branch (the largest component from the diagonal, then normalised)."""
    m0, m1, m2 = R[r], R[r + 1], R[r + 2]
    m3, m4, m5 = R[r + 3], R[r + 4], R[r + 5]
    m6, m7, m8 = R[r + 6], R[r + 7], R[r + 8]
    if m0 + m4 + m8 > 0.0:
        w = 0.5 * math.sqrt(1.0 + m0 + m4 + m8)
        x, y, z = 0.25 * (m7 - m5) / w, 0.25 * (m2 - m6) / w, 0.25 * (m3 - m1) / w
    elif m0 > m4 and m0 > m8:
        x = 0.5 * math.sqrt(1.0 + m0 - m4 - m8)
        w, y, z = 0.25 * (m7 - m5) / x, 0.25 * (m1 + m3) / x, 0.25 * (m2 + m6) / x
    elif m4 > m8:
        y = 0.5 * math.sqrt(1.0 - m0 + m4 - m8)
        w, x, z = 0.25 * (m2 - m6) / y, 0.25 * (m1 + m3) / y, 0.25 * (m5 + m7) / y
    else:
        z = 0.5 * math.sqrt(1.0 - m0 - m4 + m8)
        w, x, y = 0.25 * (m3 - m1) / z, 0.25 * (m2 + m6) / z, 0.25 * (m5 + m7) / z
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    Q[out] = w / norm
    Q[out + 1] = x / norm
    Q[out + 2] = y / norm
    Q[out + 3] = z / norm
