"""The paper's adaptive law (NOTES.md, eqs. 6-9 and 13), with sigma-modification leakage (MODELS.md 1).

::

    r = q' + lambda q                                                  (eq. 6)
    tau = K (r_held - r) - Y(q, q') theta_hat                          (eq. 9, causal form)
    theta_hat(k+1) = theta_hat(k) + dt (Gamma Y(k)^T r(k) - sigma (theta_hat(k) - theta_hat(0)))

with Y(q, q') theta = M(q) lambda q' + C(q, q') lambda q - G(q). theta_hat is
integrated by explicit Euler: tau(k) uses theta_hat(k). Gamma = adaptation_gain I;
sigma = controller.leakage (0: the paper). Its keys sit at the top of
``[controller]`` (lambda, coupling_gain, adaptation_gain, theta_hat0, leakage).

- **planar2**: the paper's three parameters and its closed-form regressor
  (telesurg.dynamics.regressor_terms_per_joint), l1 and g known.
- **any other arm**: the same law with the general Slotine-Li regressor of
  telesurg.arms.chain, 10 parameters per moving body and one armature per
  joint, about a reference q_ref (``controller.reference``: "home", an MJCF
  arm's default, is its file's home keyframe; "zero" its joints' zero):
  r = q' + lambda (q - q_ref) and Y(q, q') = -Y_SL(q, q', q'_r = -lambda (q -
  q_ref), q''_r = -lambda q'), so tau = K (r_held - r) + Y_SL theta_hat and
  theta_hat(k+1) = theta_hat(k) - dt Gamma Y_SL^T r - dt sigma (theta_hat -
  theta_hat(0)); C is the Christoffel-consistent factorization the proof needs
  (M' - 2C skew). Lambda and K may be given per joint.
"""

from __future__ import annotations

from telesurg.arms import chain
from telesurg.arms.kernels import PLANAR2
from telesurg.control.base import Packed, SideContext, per_joint
from telesurg.dynamics import regressor_terms_per_joint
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

NAME = "adaptive"
CODE = 0
Config = None
LOGS_THETA_HAT = True
ZERO_INITIAL_MESSAGE = False
MIN_DELAY_STEPS = 0

# Parameters: then lambda (n), K (n), q_ref (n), theta_hat(0)
STEP_GAIN, G_OVER_L1, STEP_LEAK, JOINTS = 0, 1, 2, 3
# State: theta_hat (3 on planar2, p otherwise)


def pack(controller, side: SideContext) -> Packed:
    """One side's parameters and initial state, from the top-level ``[controller]`` keys.

    MODELS.md section 1, ``adaptive`` (NOTES.md eqs. 6-9 and 13). Parameters [dt Gamma, g / l1
    (1/s^2; 0 off planar2), dt sigma, lambda (n, 1/s), K (n, N m s/rad), q_ref (n: the arm's home
    for ``reference = "home"``, else zeros), theta_hat(0)]; state: theta_hat(0).
    """
    dt = side.timestep
    n = side.n
    reference = list(side.home) if controller.reference == "home" else [0.0] * n
    params = [dt * controller.adaptation_gain, side.g_over_l1, dt * controller.leakage,
              *per_joint(controller.lambda_, n), *per_joint(controller.coupling_gain, n), *reference,
              *side.theta_hat0]
    return Packed(params, list(side.theta_hat0))


def theta_logged(side: SideContext) -> int:
    """How many parameters the law logs as theta_hat: all of theta_hat(0) (planar2: 3; else p)."""
    return len(side.theta_hat0)


@kernel
def message(U, port):
    """r = q' + lambda q (rad/s), eq. 6, then zeros to 2 n."""
    p = int(U[port + SIDE_LAW_P])
    n, q, dq, out = int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_DQ]), int(U[port + SIDE_OUT])
    reference = p + JOINTS + 2 * n
    for j in range(n):
        U[out + j] = U[dq + j] + U[p + JOINTS + j] * (U[q + j] - U[reference + j])
        U[out + n + j] = 0.0


@kernel
def planar_torque(U, p, s, q, dq, h, tau, lam, k, g, leak, theta0):
    """planar2: the paper's three parameters, its closed-form regressor (telesurg.dynamics), each joint j
    with its own lambda_j and K_j (``lam`` and ``k`` are the buffer offsets of the two per-joint lists)."""
    q1, q2, dq1, dq2, h0, h1 = U[q], U[q + 1], U[dq], U[dq + 1], U[h], U[h + 1]
    lam1, lam2, k1, k2 = U[lam], U[lam + 1], U[k], U[k + 1]
    r1 = dq1 + lam1 * q1
    r2 = dq2 + lam2 * q2
    y11, y12, y13, y21, y22 = regressor_terms_per_joint(q1, q2, dq1, dq2, lam1, lam2, U[p + G_OVER_L1])
    th1, th2, th3 = U[s], U[s + 1], U[s + 2]
    U[tau] = k1 * (h0 - r1) - (y11 * th1 + y12 * th2 + y13 * th3)
    U[tau + 1] = k2 * (h1 - r2) - (y21 * th1 + y22 * th2)
    U[s] = th1 + g * (y11 * r1 + y21 * r2) - leak * (th1 - U[theta0])
    U[s + 1] = th2 + g * (y12 * r1 + y22 * r2) - leak * (th2 - U[theta0 + 1])
    U[s + 2] = th3 + g * (y13 * r1) - leak * (th3 - U[theta0 + 2])


@kernel
def torque(U, port, xpos, xmat):
    """tau(k) from theta_hat(k) (eq. 9); then theta_hat(k+1) (eq. 13, sign fixed, plus leakage)."""
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S])
    n, q, dq, h, tau = (int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_DQ]),
                        int(U[port + SIDE_HELD]), int(U[port + SIDE_TAU]))
    arm = int(U[port + SIDE_ARM])
    lam, k, reference, theta0 = p + JOINTS, p + JOINTS + n, p + JOINTS + 2 * n, p + JOINTS + 3 * n
    g = U[p + STEP_GAIN]
    leak = U[p + STEP_LEAK]
    if U[arm + chain.KIND] == PLANAR2:
        planar_torque(U, p, s, q, dq, h, tau, lam, k, g, leak, theta0)
        return
    # Scratch: q'_r, q''_r, r (n each), Y_SL theta_hat (n), Y_SL^T r (p).
    w = int(U[port + SIDE_SCRATCH])
    qr, qa, r, ytheta, grad = w, w + n, w + 2 * n, w + 3 * n, w + 5 * n
    for j in range(n):
        rate = U[lam + j]
        offset = U[q + j] - U[reference + j]
        U[qr + j] = -rate * offset
        U[qa + j] = -rate * U[dq + j]
        U[r + j] = U[dq + j] + rate * offset
    chain.inverse_dynamics(U, arm, U, int(U[port + SIDE_WORK]), xpos, xmat, U, dq, qr, qa, r, U, s, ytheta,
                           U, grad, True)
    for j in range(n):
        U[tau + j] = U[k + j] * (U[h + j] - U[r + j]) + U[ytheta + j]
    count = 10 * int(U[arm + chain.NBODY]) + n  # chain.theta_size
    for i in range(count):
        theta = U[s + i]
        U[s + i] = theta - g * U[grad + i] - leak * (theta - U[theta0 + i])


def margin(config, network, scenario) -> float | None:
    """None: summary.json reports no stability margin for the adaptive law."""
    return None
