"""Rigid-body dynamics of any chain of hinge and slide joints, from what MuJoCo has computed, in kernel form.

Pure functions of flat buffers (telesurg.kernel): an arm's parameter block
``P[p:]`` (its joints, bodies and parameters, packed once by
:func:`telesurg.arms.mjcf.ArmStructure.pack`), a workspace ``W[w:]`` they fill
each step, and MuJoCo's own kinematics of the step (``xaxis``, ``xanchor``,
``xpos``, ``xmat``, ``site_xpos`` of MjData, flat), which are valid where
``mjcb_control`` runs and after ``mj_kinematics``.

Spatial vectors (Featherstone, *Rigid Body Dynamics Algorithms*, 2008, ch. 2)
are written in world axes at the world origin: a motion vector is
(omega, v_O), v_O the velocity of the body point at the origin; a force
vector is (n_O, f), n_O the moment about the origin. Joint j's motion
subspace is s_j = (a_j, p_j x a_j) for a hinge of world axis a_j through
p_j, (0, a_j) for a slide.

**The Slotine-Li regressor** (Slotine and Li, IJRR 1987): for every chain,

    Y(q, q', q'_r, q''_r) theta = M(q) q''_r + C(q, q') q'_r + G(q)

with theta the 10 standard inertial parameters of each moving body, in its
own frame -- [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz],
I about the body frame's origin (Pinocchio's order) -- then one armature per
joint. C is the Christoffel-consistent factorization, so that M' - 2C is
skew-symmetric: per body, in body coordinates (Niemeyer and Slotine 1991;
Echeandia and Wensing, "Numerical methods to compute the Coriolis matrix and
Christoffel symbols for rigid-body systems", JCND 2021, eq. 18),

::

    f_b = I_b a_r,b + B(I_b, v_b) v_r,b,   B(I, v) = 1/2 (v x* I - I v x + (I v) xbar*)
        = I_b (a_r,b - 1/2 v_b x v_r,b) + 1/2 (v_b x* I_b v_r,b + v_r,b x* I_b v_b)

with v_b the body's velocity, v_r,b = J_b q'_r and a_r,b = J_b q''_r + J_b' q'_r
- g (gravity as a base acceleration). The joint torques are tau_j = s_j . F_j,
F_j the sum of f_b over the bodies beyond joint j. Tested against MuJoCo's
inverse dynamics (q'_r = q') and Pinocchio's crba, computeCoriolisMatrix and
computeGeneralizedGravity (q'_r != q') in tests/test_arms.py.
"""

from __future__ import annotations

from telesurg.kernel import kernel

# -- the parameter block ------------------------------------------------------------------------
# Scalars, then arrays at the relative offsets P[p + A_*] (ArmStructure.pack writes them).
(KIND, N, NBODY, DIM, TIP_SITE, TIP_DOF, TIP_FRAME, BASE_X, BASE_Y, BASE_Z, GRAVITY,
 A_QPOS, A_DOF, A_JNT, A_TYPE, A_PARENT, A_CTRL, A_LIMIT, A_BODY, A_LAST, A_THETA, A_EXTRA) = range(22)
HEADER = 22

HINGE, SLIDE = 0.0, 1.0

# -- the workspace, 6 N doubles per slot: s_j, then the passes' v_j, v_r,j, a_r,j, u_j, F_j -------
WS_S, WS_V, WS_VR, WS_AR, WS_U, WS_F = range(6)
WORKSPACE_SLOTS = 6


def workspace_size(n: int) -> int:
    """Doubles in an n-joint arm's workspace: WORKSPACE_SLOTS slots of 6 n (a spatial 6-vector per joint)."""
    return WORKSPACE_SLOTS * 6 * n


def theta_size(n: int, nbody: int) -> int:
    """p = 10 per moving body, then one armature per joint."""
    return 10 * nbody + n


@kernel
def slot(P, p, w, which):
    """The offset of workspace slot ``which`` (WS_S, WS_V, WS_VR, WS_AR, WS_U, WS_F) in ``W[w:]``."""
    return w + which * 6 * int(P[p + N])


@kernel
def motion_axes(P, p, W, w, xaxis, xanchor):
    """s_j for every joint, in world axes at the origin, into the workspace's first slot."""
    n = int(P[p + N])
    jnt = p + int(P[p + A_JNT])
    kind = p + int(P[p + A_TYPE])
    for j in range(n):
        i = 3 * int(P[jnt + j])
        ax, ay, az = xaxis[i], xaxis[i + 1], xaxis[i + 2]
        o = w + 6 * j
        if P[kind + j] == HINGE:
            px, py, pz = xanchor[i], xanchor[i + 1], xanchor[i + 2]
            W[o] = ax
            W[o + 1] = ay
            W[o + 2] = az
            W[o + 3] = py * az - pz * ay
            W[o + 4] = pz * ax - px * az
            W[o + 5] = px * ay - py * ax
        else:
            W[o] = 0.0
            W[o + 1] = 0.0
            W[o + 2] = 0.0
            W[o + 3] = ax
            W[o + 4] = ay
            W[o + 5] = az


@kernel
def tip_velocity(P, p, W, w, Q, qd, x, y, z):
    """(v, omega) of the tip point at world position (x, y, z) for joint speeds Q[qd:qd+n] (m/s, rad/s).

    The spatial velocity (omega, v_O) = sum over the tip's joints of s_j q'_j; the point's velocity is
    v_O + omega x (x, y, z). Needs :func:`motion_axes` first.
    """
    wx, wy, wz, vx, vy, vz = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    parent = p + int(P[p + A_PARENT])
    j = int(P[p + TIP_DOF])
    while j >= 0:
        o = w + 6 * j
        rate = Q[qd + j]
        wx += W[o] * rate
        wy += W[o + 1] * rate
        wz += W[o + 2] * rate
        vx += W[o + 3] * rate
        vy += W[o + 4] * rate
        vz += W[o + 5] * rate
        j = int(P[parent + j])
    return (vx + (wy * z - wz * y), vy + (wz * x - wx * z), vz + (wx * y - wy * x), wx, wy, wz)


@kernel
def cross_motion(a0, a1, a2, a3, a4, a5, b0, b1, b2, b3, b4, b5):
    """a x b for motion vectors a = (w, v), b: (w x w_b, w x v_b + v x w_b)."""
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0,
            (a1 * b5 - a2 * b4) + (a4 * b2 - a5 * b1),
            (a2 * b3 - a0 * b5) + (a5 * b0 - a3 * b2),
            (a0 * b4 - a1 * b3) + (a3 * b1 - a4 * b0))


@kernel
def cross_force(a0, a1, a2, a3, a4, a5, f0, f1, f2, f3, f4, f5):
    """a x* f for a motion vector a = (w, v) and a force f = (n, f): (w x n + v x f, w x f)."""
    return ((a1 * f2 - a2 * f1) + (a4 * f5 - a5 * f4),
            (a2 * f0 - a0 * f2) + (a5 * f3 - a3 * f5),
            (a0 * f1 - a1 * f0) + (a3 * f4 - a4 * f3),
            a1 * f5 - a2 * f4, a2 * f3 - a0 * f5, a0 * f4 - a1 * f3)


@kernel
def to_body(R, r, px, py, pz, w0, w1, w2, v0, v1, v2):
    """A motion vector (world axes, at the origin) in body coordinates: (R^T w, R^T (v + w x p)).

    R[r:r+9] is the body's rotation (body to world, row-major, MuJoCo's xmat), p its origin.
    """
    u0 = v0 + (w1 * pz - w2 * py)
    u1 = v1 + (w2 * px - w0 * pz)
    u2 = v2 + (w0 * py - w1 * px)
    return (R[r] * w0 + R[r + 3] * w1 + R[r + 6] * w2,
            R[r + 1] * w0 + R[r + 4] * w1 + R[r + 7] * w2,
            R[r + 2] * w0 + R[r + 5] * w1 + R[r + 8] * w2,
            R[r] * u0 + R[r + 3] * u1 + R[r + 6] * u2,
            R[r + 1] * u0 + R[r + 4] * u1 + R[r + 7] * u2,
            R[r + 2] * u0 + R[r + 5] * u1 + R[r + 8] * u2)


@kernel
def to_world(R, r, px, py, pz, n0, n1, n2, f0, f1, f2):
    """A force vector in body coordinates, back in world axes at the origin: (R n + p x R f, R f)."""
    g0 = R[r] * f0 + R[r + 1] * f1 + R[r + 2] * f2
    g1 = R[r + 3] * f0 + R[r + 4] * f1 + R[r + 5] * f2
    g2 = R[r + 6] * f0 + R[r + 7] * f1 + R[r + 8] * f2
    return ((R[r] * n0 + R[r + 1] * n1 + R[r + 2] * n2) + (py * g2 - pz * g1),
            (R[r + 3] * n0 + R[r + 4] * n1 + R[r + 5] * n2) + (pz * g0 - px * g2),
            (R[r + 6] * n0 + R[r + 7] * n1 + R[r + 8] * n2) + (px * g1 - py * g0),
            g0, g1, g2)


@kernel
def inertia_times(T, t, w0, w1, w2, v0, v1, v2):
    """I x for the body's parameters T[t:t+10] and x = (w, v) in body coordinates.

    I x = (I_O w + mc x v, m v - mc x w), the spatial inertia about the body frame's origin.
    """
    m, cx, cy, cz = T[t], T[t + 1], T[t + 2], T[t + 3]
    ixx, ixy, iyy, ixz, iyz, izz = T[t + 4], T[t + 5], T[t + 6], T[t + 7], T[t + 8], T[t + 9]
    return (ixx * w0 + ixy * w1 + ixz * w2 + (cy * v2 - cz * v1),
            ixy * w0 + iyy * w1 + iyz * w2 + (cz * v0 - cx * v2),
            ixz * w0 + iyz * w1 + izz * w2 + (cx * v1 - cy * v0),
            m * v0 - (cy * w2 - cz * w1),
            m * v1 - (cz * w0 - cx * w2),
            m * v2 - (cx * w1 - cy * w0))


@kernel
def forward_pass(P, p, W, w, Q, qd, qr, qa, ur):
    """Per joint, the passes' v_j = v_parent + s_j q'_j, v_r,j, a_r,j and u_j (world, at the origin).

    a_r,j = a_r,parent + s_j q''_r,j + (v_j x s_j) q'_r,j, starting from the base acceleration -g,
    i.e. (0, 0, 0, 0, 0, g) with gravity along -z; u_j = u_parent + s_j u_r,j (the velocity Y^T is
    taken against). Q[qd:], Q[qr:], Q[qa:], Q[ur:] hold q', q'_r, q''_r and u_r, n each.
    """
    n = int(P[p + N])
    parent = p + int(P[p + A_PARENT])
    s, v, vr, ar, u = (slot(P, p, w, WS_S), slot(P, p, w, WS_V), slot(P, p, w, WS_VR),
                       slot(P, p, w, WS_AR), slot(P, p, w, WS_U))
    g = P[p + GRAVITY]
    for j in range(n):
        o = 6 * j
        up = int(P[parent + j])
        rate, rate_r, accel_r, rate_u = Q[qd + j], Q[qr + j], Q[qa + j], Q[ur + j]
        s0, s1, s2, s3, s4, s5 = W[s + o], W[s + o + 1], W[s + o + 2], W[s + o + 3], W[s + o + 4], W[s + o + 5]
        if up >= 0:
            b = 6 * up
            for i in range(6):
                W[v + o + i] = W[v + b + i]
                W[vr + o + i] = W[vr + b + i]
                W[ar + o + i] = W[ar + b + i]
                W[u + o + i] = W[u + b + i]
        else:
            for i in range(6):
                W[v + o + i] = 0.0
                W[vr + o + i] = 0.0
                W[ar + o + i] = 0.0
                W[u + o + i] = 0.0
            W[ar + o + 5] = g
        W[v + o] += s0 * rate
        W[v + o + 1] += s1 * rate
        W[v + o + 2] += s2 * rate
        W[v + o + 3] += s3 * rate
        W[v + o + 4] += s4 * rate
        W[v + o + 5] += s5 * rate
        c0, c1, c2, c3, c4, c5 = cross_motion(W[v + o], W[v + o + 1], W[v + o + 2], W[v + o + 3], W[v + o + 4],
                                              W[v + o + 5], s0, s1, s2, s3, s4, s5)
        W[ar + o] += s0 * accel_r + c0 * rate_r
        W[ar + o + 1] += s1 * accel_r + c1 * rate_r
        W[ar + o + 2] += s2 * accel_r + c2 * rate_r
        W[ar + o + 3] += s3 * accel_r + c3 * rate_r
        W[ar + o + 4] += s4 * accel_r + c4 * rate_r
        W[ar + o + 5] += s5 * accel_r + c5 * rate_r
        W[vr + o] += s0 * rate_r
        W[vr + o + 1] += s1 * rate_r
        W[vr + o + 2] += s2 * rate_r
        W[vr + o + 3] += s3 * rate_r
        W[vr + o + 4] += s4 * rate_r
        W[vr + o + 5] += s5 * rate_r
        W[u + o] += s0 * rate_u
        W[u + o + 1] += s1 * rate_u
        W[u + o + 2] += s2 * rate_u
        W[u + o + 3] += s3 * rate_u
        W[u + o + 4] += s4 * rate_u
        W[u + o + 5] += s5 * rate_u


@kernel
def body_force(W, v, vr, ar, T, t, R, r, px, py, pz):
    """f_b for one body (Christoffel-consistent, module docstring), in world axes at the origin.

    v, vr, ar are the workspace offsets of the body's v_b, v_r,b and a_r,b (its last joint's);
    T[t:t+10] its parameters; R[r:r+9], p its pose.
    """
    v0, v1, v2, v3, v4, v5 = to_body(R, r, px, py, pz, W[v], W[v + 1], W[v + 2], W[v + 3], W[v + 4], W[v + 5])
    r0, r1, r2, r3, r4, r5 = to_body(R, r, px, py, pz, W[vr], W[vr + 1], W[vr + 2], W[vr + 3], W[vr + 4],
                                     W[vr + 5])
    a0, a1, a2, a3, a4, a5 = to_body(R, r, px, py, pz, W[ar], W[ar + 1], W[ar + 2], W[ar + 3], W[ar + 4],
                                     W[ar + 5])
    return body_force_local(T, t, R, r, px, py, pz, v0, v1, v2, v3, v4, v5, r0, r1, r2, r3, r4, r5,
                            a0, a1, a2, a3, a4, a5)


@kernel
def body_force_local(T, t, R, r, px, py, pz, v0, v1, v2, v3, v4, v5, r0, r1, r2, r3, r4, r5,
                     a0, a1, a2, a3, a4, a5):
    """f_b from the body's v_b, v_r,b and a_r,b in body coordinates; returned in world axes at the origin."""
    c0, c1, c2, c3, c4, c5 = cross_motion(v0, v1, v2, v3, v4, v5, r0, r1, r2, r3, r4, r5)
    f0, f1, f2, f3, f4, f5 = inertia_times(T, t, a0 - 0.5 * c0, a1 - 0.5 * c1, a2 - 0.5 * c2, a3 - 0.5 * c3,
                                           a4 - 0.5 * c4, a5 - 0.5 * c5)
    h0, h1, h2, h3, h4, h5 = inertia_times(T, t, r0, r1, r2, r3, r4, r5)
    d0, d1, d2, d3, d4, d5 = cross_force(v0, v1, v2, v3, v4, v5, h0, h1, h2, h3, h4, h5)
    h0, h1, h2, h3, h4, h5 = inertia_times(T, t, v0, v1, v2, v3, v4, v5)
    e0, e1, e2, e3, e4, e5 = cross_force(r0, r1, r2, r3, r4, r5, h0, h1, h2, h3, h4, h5)
    return to_world(R, r, px, py, pz, f0 + 0.5 * (d0 + e0), f1 + 0.5 * (d1 + e1), f2 + 0.5 * (d2 + e2),
                    f3 + 0.5 * (d3 + e3), f4 + 0.5 * (d4 + e4), f5 + 0.5 * (d5 + e5))


@kernel
def body_force_and_gradient(W, v, vr, ar, u, T, t, R, r, px, py, pz, G, g):
    """f_b (returned, world axes at the origin) and Y_b^T u_b into G[g:g+10], sharing the body-coordinate
    vectors: what the adaptive law needs of each body every step."""
    v0, v1, v2, v3, v4, v5 = to_body(R, r, px, py, pz, W[v], W[v + 1], W[v + 2], W[v + 3], W[v + 4], W[v + 5])
    r0, r1, r2, r3, r4, r5 = to_body(R, r, px, py, pz, W[vr], W[vr + 1], W[vr + 2], W[vr + 3], W[vr + 4],
                                     W[vr + 5])
    a0, a1, a2, a3, a4, a5 = to_body(R, r, px, py, pz, W[ar], W[ar + 1], W[ar + 2], W[ar + 3], W[ar + 4],
                                     W[ar + 5])
    y0, y1, y2, y3, y4, y5 = to_body(R, r, px, py, pz, W[u], W[u + 1], W[u + 2], W[u + 3], W[u + 4], W[u + 5])
    body_gradient_local(v0, v1, v2, v3, v4, v5, r0, r1, r2, r3, r4, r5, a0, a1, a2, a3, a4, a5,
                        y0, y1, y2, y3, y4, y5, G, g)
    return body_force_local(T, t, R, r, px, py, pz, v0, v1, v2, v3, v4, v5, r0, r1, r2, r3, r4, r5,
                            a0, a1, a2, a3, a4, a5)


@kernel
def body_gradient_local(v0, v1, v2, v3, v4, v5, r0, r1, r2, r3, r4, r5, a0, a1, a2, a3, a4, a5,
                        y0, y1, y2, y3, y4, y5, G, g):
    """Y_b^T u_b for one body into G[g:g+10]: the body's block of Y^T u_r (module docstring).

    A_b^T u = K(a~)^T u - 1/2 K(v_r)^T (v x u) - 1/2 K(v)^T (v_r x u), K(x) the 6 x 10 map
    theta_b -> I_b x and a~ = a_r - 1/2 v x v_r, all in body coordinates (u = y here).
    """
    c0, c1, c2, c3, c4, c5 = cross_motion(v0, v1, v2, v3, v4, v5, r0, r1, r2, r3, r4, r5)
    for i in range(10):
        G[g + i] = 0.0
    inertia_gradient(G, g, 1.0, a0 - 0.5 * c0, a1 - 0.5 * c1, a2 - 0.5 * c2, a3 - 0.5 * c3, a4 - 0.5 * c4,
                     a5 - 0.5 * c5, y0, y1, y2, y3, y4, y5)
    m0, m1, m2, m3, m4, m5 = cross_motion(v0, v1, v2, v3, v4, v5, y0, y1, y2, y3, y4, y5)
    inertia_gradient(G, g, -0.5, r0, r1, r2, r3, r4, r5, m0, m1, m2, m3, m4, m5)
    m0, m1, m2, m3, m4, m5 = cross_motion(r0, r1, r2, r3, r4, r5, y0, y1, y2, y3, y4, y5)
    inertia_gradient(G, g, -0.5, v0, v1, v2, v3, v4, v5, m0, m1, m2, m3, m4, m5)


@kernel
def inertia_gradient(G, g, scale, w0, w1, w2, v0, v1, v2, n0, n1, n2, f0, f1, f2):
    """G[g:g+10] += scale K(x)^T y for x = (w, v) and y = (n, f): the gradient of y . (I x) in theta_b."""
    G[g] += scale * (v0 * f0 + v1 * f1 + v2 * f2)
    # d/d(mc) of (mc x v) . n - (mc x w) . f = v x n - w x f
    G[g + 1] += scale * ((v1 * n2 - v2 * n1) - (w1 * f2 - w2 * f1))
    G[g + 2] += scale * ((v2 * n0 - v0 * n2) - (w2 * f0 - w0 * f2))
    G[g + 3] += scale * ((v0 * n1 - v1 * n0) - (w0 * f1 - w1 * f0))
    G[g + 4] += scale * (n0 * w0)
    G[g + 5] += scale * (n0 * w1 + n1 * w0)
    G[g + 6] += scale * (n1 * w1)
    G[g + 7] += scale * (n0 * w2 + n2 * w0)
    G[g + 8] += scale * (n1 * w2 + n2 * w1)
    G[g + 9] += scale * (n2 * w2)


@kernel
def inverse_dynamics(P, p, W, w, xpos, xmat, Q, qd, qr, qa, ur, T, t, tau, G, g, gradient):
    """tau = Y(q, q', q'_r, q''_r) theta into Q[tau:tau+n], and (if ``gradient``) Y^T u_r into G[g:g+p].

    One forward pass over the joints, one body force per moving body, one backward pass (RNEA's
    shape); theta is T[t:t+p]. Needs :func:`motion_axes` first. Every buffer holding joint
    vectors is Q (q', q'_r, q''_r, u_r in, tau out, n each).
    """
    n = int(P[p + N])
    nb = int(P[p + NBODY])
    forward_pass(P, p, W, w, Q, qd, qr, qa, ur)
    s, v, vr, ar, u, F = (slot(P, p, w, WS_S), slot(P, p, w, WS_V), slot(P, p, w, WS_VR), slot(P, p, w, WS_AR),
                          slot(P, p, w, WS_U), slot(P, p, w, WS_F))
    for i in range(6 * n):
        W[F + i] = 0.0
    bodies, last = p + int(P[p + A_BODY]), p + int(P[p + A_LAST])
    for b in range(nb):
        body = int(P[bodies + b])
        j = 6 * int(P[last + b])
        x = 3 * body
        if gradient:
            f0, f1, f2, f3, f4, f5 = body_force_and_gradient(W, v + j, vr + j, ar + j, u + j, T, t + 10 * b, xmat,
                                                             9 * body, xpos[x], xpos[x + 1], xpos[x + 2],
                                                             G, g + 10 * b)
        else:
            f0, f1, f2, f3, f4, f5 = body_force(W, v + j, vr + j, ar + j, T, t + 10 * b, xmat, 9 * body, xpos[x],
                                                xpos[x + 1], xpos[x + 2])
        W[F + j] += f0
        W[F + j + 1] += f1
        W[F + j + 2] += f2
        W[F + j + 3] += f3
        W[F + j + 4] += f4
        W[F + j + 5] += f5
    parent = p + int(P[p + A_PARENT])
    armature = t + 10 * nb
    for j in range(n - 1, -1, -1):
        o = 6 * j
        Q[tau + j] = (W[s + o] * W[F + o] + W[s + o + 1] * W[F + o + 1] + W[s + o + 2] * W[F + o + 2]
                      + W[s + o + 3] * W[F + o + 3] + W[s + o + 4] * W[F + o + 4] + W[s + o + 5] * W[F + o + 5]
                      + T[armature + j] * Q[qa + j])
        up = int(P[parent + j])
        if up >= 0:
            for i in range(6):
                W[F + 6 * up + i] += W[F + o + i]
        if gradient:
            G[g + 10 * nb + j] = Q[qa + j] * Q[ur + j]


@kernel
def gravity(P, p, W, w, xpos, xmat, T, t, tau, out):
    """G(q; theta) = Y(q, 0, 0, 0) theta into out[tau:tau+n] (N m, N): the torques that hold the arm.

    Only the masses and first moments of theta matter: body b's supporting wrench at the origin
    is (h x (0, 0, m g)... ) with h = m x_b + R_b (m c)_b, i.e. n = (h_y g, -h_x g, 0) and
    f = (0, 0, m g). Needs :func:`motion_axes` first; uses the workspace's F slot.
    """
    n = int(P[p + N])
    nb = int(P[p + NBODY])
    s, F = slot(P, p, w, WS_S), slot(P, p, w, WS_F)
    for i in range(6 * n):
        W[F + i] = 0.0
    g = P[p + GRAVITY]
    bodies, last = p + int(P[p + A_BODY]), p + int(P[p + A_LAST])
    for b in range(nb):
        body = int(P[bodies + b])
        j = F + 6 * int(P[last + b])
        x, r, c = 3 * body, 9 * body, t + 10 * b
        m = T[c]
        hx = m * xpos[x] + (xmat[r] * T[c + 1] + xmat[r + 1] * T[c + 2] + xmat[r + 2] * T[c + 3])
        hy = m * xpos[x + 1] + (xmat[r + 3] * T[c + 1] + xmat[r + 4] * T[c + 2] + xmat[r + 5] * T[c + 3])
        W[j] += hy * g
        W[j + 1] -= hx * g
        W[j + 5] += m * g
    parent = p + int(P[p + A_PARENT])
    for j in range(n - 1, -1, -1):
        o = 6 * j
        out[tau + j] = (W[s + o] * W[F + o] + W[s + o + 1] * W[F + o + 1] + W[s + o + 2] * W[F + o + 2]
                        + W[s + o + 3] * W[F + o + 3] + W[s + o + 4] * W[F + o + 4] + W[s + o + 5] * W[F + o + 5])
        up = int(P[parent + j])
        if up >= 0:
            for i in range(6):
                W[F + 6 * up + i] += W[F + o + i]
