"""The paper's adaptive law (NOTES.md, eqs. 6-9 and 13), with sigma-modification leakage (MODELS.md 1).

    r = q' + lambda q                                                  (eq. 6)
    tau = K (r_held - r) - Y(q, q') theta_hat                          (eq. 9, causal form)
    theta_hat(k+1) = theta_hat(k) + dt (Gamma Y(k)^T r(k) - sigma (theta_hat(k) - theta_hat(0)))

theta_hat is integrated by explicit Euler: tau(k) uses theta_hat(k). Gamma =
adaptation_gain I; sigma = controller.leakage (0: the paper). l1 and g are
known, so the gravity columns of Y use this arm's own link length. Its keys
sit at the top of ``[controller]`` (lambda, coupling_gain, adaptation_gain,
theta_hat0, leakage).
"""

from __future__ import annotations

from telesurg.control.base import Packed, SideContext
from telesurg.dynamics import regressor_terms
from telesurg.kernel import kernel

NAME = "adaptive"
CODE = 0
Config = None
LOGS_THETA_HAT = True

# Parameters
LAMBDA, GAIN, STEP_GAIN, G_OVER_L1, STEP_LEAK, THETA0 = 0, 1, 2, 3, 4, 5
PARAMS = 8
# State: theta_hat (3)


def pack(controller, side: SideContext) -> Packed:
    dt = side.timestep
    params = [controller.lambda_, controller.coupling_gain, dt * controller.adaptation_gain,
              side.g_over_l1, dt * controller.leakage, *controller.theta_hat0]
    return Packed(params, list(controller.theta_hat0))


@kernel
def message(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3):
    """r = q' + lambda q (rad/s), eq. 6."""
    lam = P[p + LAMBDA]
    return dq1 + lam * q1, dq2 + lam * q2, 0.0, 0.0


@kernel
def torque(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3):
    """tau(k) from theta_hat(k) (eq. 9); then theta_hat(k+1) (eq. 13, sign fixed, plus leakage)."""
    lam = P[p + LAMBDA]
    r1 = dq1 + lam * q1
    r2 = dq2 + lam * q2
    y11, y12, y13, y21, y22 = regressor_terms(q1, q2, dq1, dq2, lam, P[p + G_OVER_L1])
    th1, th2, th3 = S[s], S[s + 1], S[s + 2]
    k = P[p + GAIN]
    tau1 = k * (h0 - r1) - (y11 * th1 + y12 * th2 + y13 * th3)
    tau2 = k * (h1 - r2) - (y21 * th1 + y22 * th2)
    g = P[p + STEP_GAIN]
    leak = P[p + STEP_LEAK]
    S[s] = th1 + g * (y11 * r1 + y21 * r2) - leak * (th1 - P[p + THETA0])
    S[s + 1] = th2 + g * (y12 * r1 + y22 * r2) - leak * (th2 - P[p + THETA0 + 1])
    S[s + 2] = th3 + g * (y13 * r1) - leak * (th3 - P[p + THETA0 + 2])
    return tau1, tau2


def margin(config, network, scenario) -> float | None:
    return None
