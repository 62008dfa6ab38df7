"""Model-mediated teleoperation (MODELS.md 9.5; Mitra and Niemeyer, Presence 2008).

The slave tracks the master's delayed position (as pd) and, while in contact, estimates the tissue as a
Kelvin-Voigt wall along the contact normal n by recursive least squares with forgetting (Ljung and
Soderstrom 1983)::

    f = -F_e . n = k (z_0 - z) - b z',  z = p_s . n;   phi = [-z, -z', 1], theta = [k, b, k z_0]
    g = P phi / (lambda + phi^T P phi);  theta += g (f - phi^T theta);  P = (P - g phi^T P) / lambda

and sends the model (k, b, z_0, n). The master renders it from its own state at step k, with no delayed
force in its loop::

    F_m = (k (z_0 - z_m) - b z_m') n  while z_m = p_m . n < z_0 (and the model is valid), else 0
    tau_m = g_m + J_m^T F_m - B q_m'
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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
    per_joint,
)
from telesurg.kernel import kernel
from telesurg.layout import (
    SIDE_ARM,
    SIDE_DIM,
    SIDE_DQ,
    SIDE_HELD,
    SIDE_LAW_P,
    SIDE_LAW_S,
    SIDE_MEASURED,
    SIDE_N,
    SIDE_OUT,
    SIDE_Q,
    SIDE_SCRATCH,
    SIDE_TAU,
    SIDE_TIP,
    SIDE_TIPV,
    SIDE_WORK,
)

NAME = "mmt"
CODE = 10
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = False
MIN_DELAY_STEPS = 0
ENERGY_BOOK = True


@dataclass(frozen=True)
class Config:
    """The ``[controller.mmt]`` keys (MODELS.md section 9.5).

    ``stiffness`` K (N m/rad) and ``damping`` B (N m s/rad), the slave's tracking and each side's
    damping; the estimator's ``forgetting`` lambda, ``covariance`` p_0, ``contact_force`` F_c (N)
    and ``min_samples``; ``gravity``.
    """

    stiffness: Gain = spec(100.0, "N m/rad", gt=0.0, doc="K, the slave's tracking of the held master position")
    damping: Gain = spec(20.0, "N m s/rad", gt=0.0, doc="B, each side's local damping")
    forgetting: float = spec(0.999, "", gt=0.0, le=1.0, doc="lambda, the RLS forgetting factor")
    covariance: float = spec(1e4, "", gt=0.0, doc="p_0: the estimator's initial covariance P(0) = p_0 I")
    contact_force: float = spec(0.05, "N", ge=0.0, doc="F_c: the estimator takes a sample while |F_e| > F_c")
    min_samples: int = spec(20, "", ge=1, doc="contact samples before the master renders the model")
    gravity: Gravity = spec("estimate", doc="gravity compensation g_i: theta_hat0, the true theta, or none")


# Parameters: side, dt, lambda, F_c, min_samples, K (n), B (n), then theta_g
SIDE, DT, FORGET, CONTACT, MIN_SAMPLES, JOINTS = range(6)
# The estimator's block (task_mmt keeps the same): theta (3), P (9, row-major), the normal's sum N (3),
# n (3), z_0, samples
E_THETA, E_COV, E_NSUM, E_NORMAL, E_REST, E_SAMPLES = 0, 3, 12, 15, 18, 19
ESTIMATOR = 20
# State: the energy book, the estimator, then the master's rendered force F_m (3). Both sides share it.
THETA = BOOK + E_THETA
COV = BOOK + E_COV
NSUM = BOOK + E_NSUM
NORMAL = BOOK + E_NORMAL
REST = BOOK + E_REST
SAMPLES = BOOK + E_SAMPLES
RENDERED = BOOK + ESTIMATOR
STATE = RENDERED + 3
#: The slave's entries summary.json reports: k, b, z_0 and the samples taken
SUMMARY_STATE = (THETA, THETA + 1, REST, SAMPLES)
# The slave's message
M_VALID, M_K, M_B, M_REST, M_NORMAL = range(5)


def initial_estimator(covariance: float) -> list[float]:
    """theta(0) = 0, P(0) = p_0 I, no normal, no sample."""
    block = [0.0] * ESTIMATOR
    for i in range(3):
        block[E_COV + 4 * i] = covariance
    return block


def pack(config: Config, side: SideContext) -> Packed:
    """One side's parameters and initial state (the law-module protocol of telesurg.control.base).

    Parameters [side (0 master, 1 slave), dt (s), lambda, F_c (N), min_samples, K (n, N m/rad),
    B (n, N m s/rad), theta_g]; state: an empty energy book, the estimator (theta = 0,
    P = p_0 I: :func:`initial_estimator`), then the master's rendered force F_m (3, N), 0.
    """
    n = side.n
    params = [0.0 if side.side == "master" else 1.0, side.timestep, config.forgetting, config.contact_force,
              float(config.min_samples), *per_joint(config.stiffness, n), *per_joint(config.damping, n),
              *gravity_theta(config.gravity, side)]
    return Packed(params, [*empty_book(), *initial_estimator(config.covariance), 0.0, 0.0, 0.0])


def theta_logged(side: SideContext) -> int:
    """0: mmt logs no theta_hat (its model is logged as ``mmt.*``)."""
    return 0


def message_width(n: int, dim: int) -> int:
    """The master's q_m (n); the slave's [valid, k, b, z_0, n (dim)]: the wider of the two."""
    return max(2 * n, 4 + dim)


def log_fields(n: int, dim: int) -> list[tuple[str, int, int, int, str]]:
    """(row field, width, side, state entry, description) of what the law logs beyond its energy book."""
    return [("mmt.stiffness", 1, 1, THETA, "k, the estimated stiffness along the normal, N/m"),
            ("mmt.damping", 1, 1, THETA + 1, "b, the estimated damping, N s/m"),
            ("mmt.rest", 1, 1, REST, "z_0, the estimated rest height along the normal, m"),
            ("mmt.normal", dim, 1, NORMAL, "n, the estimated contact normal (unit; 0 before contact)"),
            ("mmt.samples", 1, 1, SAMPLES, "contact samples the estimator has taken"),
            ("mmt.rendered_force", dim, 0, RENDERED, "F_m, the force the master renders from the model, N")]


@kernel
def message(U, port):
    """Master: q_m (rad). Slave: [valid, k, b, z_0, n], the estimate through step k - 1. Zero-padded."""
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S])
    n, q, out, dim = int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_OUT]), int(U[port + SIDE_DIM])
    width = 2 * n if 2 * n > 4 + dim else 4 + dim
    for i in range(width):
        U[out + i] = 0.0
    if U[p + SIDE] == 0.0:
        for j in range(n):
            U[out + j] = U[q + j]
        return
    k = U[s + THETA]
    U[out + M_VALID] = 1.0 if U[s + SAMPLES] >= U[p + MIN_SAMPLES] and k > 0.0 else 0.0
    U[out + M_K] = k
    U[out + M_B] = U[s + THETA + 1]
    U[out + M_REST] = U[s + REST]
    for i in range(dim):
        U[out + M_NORMAL + i] = U[s + NORMAL + i]


@kernel
def estimate(U, port, e, lam, contact_force):
    """One RLS step on the contact sample of step k (MODELS.md 9.5), if ``|F_e| > contact_force``, on the
    estimator block at U[e:] (E_* offsets), with forgetting factor lam."""
    dim, fe, tip, tipv = (int(U[port + SIDE_DIM]), int(U[port + SIDE_MEASURED]), int(U[port + SIDE_TIP]),
                          int(U[port + SIDE_TIPV]))
    size = 0.0
    for i in range(dim):
        size += U[fe + i] * U[fe + i]
    if math.sqrt(size) <= contact_force:
        return
    total = 0.0
    for i in range(dim):
        U[e + E_NSUM + i] -= U[fe + i]
        total += U[e + E_NSUM + i] * U[e + E_NSUM + i]
    total = math.sqrt(total)
    z, rate, f = 0.0, 0.0, 0.0
    for i in range(dim):
        u = U[e + E_NSUM + i] / total
        U[e + E_NORMAL + i] = u
        z += U[tip + i] * u
        rate += U[tipv + i] * u
        f -= U[fe + i] * u
    phi0, phi1, phi2 = -z, -rate, 1.0
    c = e + E_COV
    # P phi, phi^T P phi
    pp0 = U[c] * phi0 + U[c + 1] * phi1 + U[c + 2] * phi2
    pp1 = U[c + 3] * phi0 + U[c + 4] * phi1 + U[c + 5] * phi2
    pp2 = U[c + 6] * phi0 + U[c + 7] * phi1 + U[c + 8] * phi2
    denominator = lam + phi0 * pp0 + phi1 * pp1 + phi2 * pp2
    g0, g1, g2 = pp0 / denominator, pp1 / denominator, pp2 / denominator
    t = e + E_THETA
    error = f - (phi0 * U[t] + phi1 * U[t + 1] + phi2 * U[t + 2])
    U[t] += g0 * error
    U[t + 1] += g1 * error
    U[t + 2] += g2 * error
    # P = (P - g (phi^T P)) / lambda; phi^T P is (P^T phi)^T
    r0 = phi0 * U[c] + phi1 * U[c + 3] + phi2 * U[c + 6]
    r1 = phi0 * U[c + 1] + phi1 * U[c + 4] + phi2 * U[c + 7]
    r2 = phi0 * U[c + 2] + phi1 * U[c + 5] + phi2 * U[c + 8]
    for a in range(3):
        ga = g0 if a == 0 else (g1 if a == 1 else g2)
        U[c + 3 * a] = (U[c + 3 * a] - ga * r0) / lam
        U[c + 3 * a + 1] = (U[c + 3 * a + 1] - ga * r1) / lam
        U[c + 3 * a + 2] = (U[c + 3 * a + 2] - ga * r2) / lam
    U[e + E_SAMPLES] += 1.0
    U[e + E_REST] = U[t + 2] / U[t] if U[t] != 0.0 else 0.0


@kernel
def torque(U, port, xpos, xmat):
    """Each side's model-mediated torque (N m) at step k: MODELS.md section 9.5.

    Slave: tau_s = g_s + K (q_m,held - q_s) - B q_s', its energy book on that port
    (d = B q_s'^2 summed), then one RLS step (:func:`estimate`). Master: the held model rendered
    from its own state, F_m = (k (z_0 - z_m) - b z_m') n (N) while the model is valid and
    z_m = p_m . n < z_0, else 0, and tau_m = g_m + J_m^T F_m - B q_m'; its book on
    (J_m^T F_m, q_m'), d = 0.
    """
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S])
    n, q, dq, h, tau, g = (int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_DQ]),
                           int(U[port + SIDE_HELD]), int(U[port + SIDE_TAU]), int(U[port + SIDE_SCRATCH]))
    gravity_compensation(U, port, xpos, xmat, U, p + JOINTS + 2 * n, g)
    dt, stiffness, damping = U[p + DT], p + JOINTS, p + JOINTS + n
    force = g + n
    if U[p + SIDE] != 0.0:  # the slave: track the held master position, then estimate
        dissipated = 0.0
        for j in range(n):
            v = U[dq + j]
            U[force + j] = U[stiffness + j] * (U[h + j] - U[q + j]) - U[damping + j] * v
            U[tau + j] = U[g + j] + U[force + j]
            dissipated += U[damping + j] * v * v
        keep_book(U, port, dt, force, dq, n, dissipated)
        estimate(U, port, s + BOOK, U[p + FORGET], U[p + CONTACT])
        return
    # the master: render the held model from its own state
    dim, tip, tipv = int(U[port + SIDE_DIM]), int(U[port + SIDE_TIP]), int(U[port + SIDE_TIPV])
    rendered = s + RENDERED
    for i in range(3):
        U[rendered + i] = 0.0
    if U[h + M_VALID] != 0.0:
        z, rate = 0.0, 0.0
        for i in range(dim):
            z += U[tip + i] * U[h + M_NORMAL + i]
            rate += U[tipv + i] * U[h + M_NORMAL + i]
        if z < U[h + M_REST]:
            magnitude = U[h + M_K] * (U[h + M_REST] - z) - U[h + M_B] * rate
            for i in range(dim):
                U[rendered + i] = magnitude * U[h + M_NORMAL + i]
    arm_kernels.jacobian_transpose(U, int(U[port + SIDE_ARM]), U, int(U[port + SIDE_WORK]), U, q, tip, U, rendered,
                                   force)
    for j in range(n):
        U[tau + j] = U[g + j] + U[force + j] - U[damping + j] * U[dq + j]
    keep_book(U, port, dt, force, dq, n, 0.0)


def margin(config: Config, network: dict, scenario) -> float | None:
    """None: summary.json reports no stability margin for mmt."""
    return None
