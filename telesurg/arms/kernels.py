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
from telesurg.dynamics import gravity_terms, mass_matrix_terms, tip_terms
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
def jacobian_transpose(P, p, W, w, Q, q, tip, F, f, out):
    """tau = J(q)^T F into Q[out:out+n]: the joint torques of the force F[f:f+dim] (N) at the tip, J the
    tip's linear Jacobian (planar2: NOTES.md's 2x2 at Q[q:]; a chain: from the step's joint axes, the
    tip at Q[tip:] from the mount, a joint off the tip's path taking 0). Needs :func:`sense` first."""
    n = int(P[p + chain.N])
    if P[p + chain.KIND] == PLANAR2:
        e = p + int(P[p + chain.A_EXTRA])
        l1, l2 = P[e + L1], P[e + L2]
        q1, q12 = Q[q], Q[q] + Q[q + 1]
        a = l1 * math.cos(q1) + l2 * math.cos(q12)
        b = l1 * math.sin(q1) + l2 * math.sin(q12)
        fx, fy = F[f], F[f + 1]
        Q[out] = -b * fx + a * fy  # J = [[-b, -l2 s12], [a, l2 c12]] (telesurg.dynamics.tip_terms)
        Q[out + 1] = -l2 * math.sin(q12) * fx + l2 * math.cos(q12) * fy
        return
    for j in range(n):
        Q[out + j] = 0.0
    x = Q[tip] + P[p + chain.BASE_X]
    y = Q[tip + 1] + P[p + chain.BASE_Y]
    z = Q[tip + 2] + P[p + chain.BASE_Z]
    fx, fy, fz = F[f], F[f + 1], F[f + 2]
    parent = p + int(P[p + chain.A_PARENT])
    j = int(P[p + chain.TIP_DOF])
    while j >= 0:
        o = w + 6 * j
        cx = W[o + 3] + (W[o + 1] * z - W[o + 2] * y)
        cy = W[o + 4] + (W[o + 2] * x - W[o] * z)
        cz = W[o + 5] + (W[o] * y - W[o + 1] * x)
        Q[out + j] = cx * fx + cy * fy + cz * fz
        j = int(P[parent + j])


@kernel
def rigid_body(P, p, W, w, xpos, xmat, Q, q, dq, v, a, T, t, out, scratch):
    """M(q) a + C(q, q') v into Q[out:out+n] (no gravity) for parameters T[t:] (planar2: its 3; a chain:
    10 per body + n), v = Q[v:], a = Q[a:]; C the Christoffel-consistent factorization (section 7).
    ``scratch``: n doubles of Q. Needs :func:`sense` first."""
    if P[p + chain.KIND] == PLANAR2:
        m11, m12, m22 = mass_matrix_terms(Q[q + 1], T[t], T[t + 1], T[t + 2])
        h = T[t + 1] * math.sin(Q[q + 1])
        d1, d2, v1, v2, a1, a2 = Q[dq], Q[dq + 1], Q[v], Q[v + 1], Q[a], Q[a + 1]
        Q[out] = m11 * a1 + m12 * a2 + (-h * d2 * v1 - h * (d1 + d2) * v2)
        Q[out + 1] = m12 * a1 + m22 * a2 + h * d1 * v1
        return
    chain.inverse_dynamics(P, p, W, w, xpos, xmat, Q, dq, v, a, v, T, t, out, Q, scratch, False)
    chain.gravity(P, p, W, w, xpos, xmat, T, t, scratch, Q)
    for j in range(int(P[p + chain.N])):
        Q[out + j] -= Q[scratch + j]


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
    """Zero the force and torque (xfrc_applied, 6 entries) on the arm's tip frame."""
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
    """Zero the arm's motor controls (each joint's ctrl)."""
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
