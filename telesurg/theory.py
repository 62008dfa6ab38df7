"""Theorem 2's ultimate bound, evaluated (paper Section 4, corrected per NOTES.md).

Without delay, the state is X = [q_m, q_s, q_m', q_s', e_m, e_s] in R^12 with
e_m = q_m - q_s and e_s = q_s - q_m, and the Lyapunov function is ::

    V1 = r_m^T M_m r_m + r_s^T M_s r_s + 2 beta_m lambda |q_m|^2
         + 2 beta_s lambda |q_s|^2 + K lambda (|e_m|^2 + |e_s|^2),

r = q' + lambda q, lambda a scalar gain (Lambda = lambda I). V1 is a quadratic
form X^T P(q) X whose matrix is block diagonal: for each arm, in (q, q'), ::

    B(q) = [[lambda^2 M(q) + 2 beta lambda I, lambda M(q)],
            [lambda M(q),                     M(q)      ]],

and K lambda I on the four error coordinates. With M = U diag(mu) U^T, B splits
into the 2x2 blocks [[lambda^2 mu + 2 beta lambda, lambda mu], [lambda mu, mu]]
with trace lambda^2 mu + 2 beta lambda + mu and determinant 2 beta lambda mu.
So with p_min, p_max the extreme eigenvalues of P over the workspace (mu over
the eigenvalues of M(q) for every q2, since M depends on q2 only), ::

    c1(s) = p_min s^2 <= V1 <= p_max s^2 = c2(s),  c1^-1(c2(s)) = sqrt(p_max / p_min) s.

The paper's eq. 15 gives ``V1' <= -K_min |X|^2 + 2 alpha_1 |X|`` with ::

    K_min = min(2 K lambda^2, 2 K, 2 beta_m, 2 beta_s, 2 beta_m lambda^2, 2 beta_s lambda^2),

so V1' < 0 outside ``|X| = 2 alpha_1 / (K_min omega)``, 0 < omega < 1, and the
ultimate bound is ::

    |X| <= c1^-1(c2(2 alpha_1 / (K_min omega))) = sqrt(p_max / p_min) 2 alpha_1 / (K_min omega).

Choices the paper leaves open, made explicit here:

- beta_m, beta_s: eq. 5 writes the operator and tissue as F = alpha -/+ beta r,
  where r's leading term is q'. Our models (NOTES.md) are Cartesian impedances;
  beta is identified with their velocity gains, beta_m = B_h (operator damping)
  and beta_s = alpha (tissue damping). Both are parameters.
- alpha_1 bounds the active inputs entering V1' as 2 r^T tau_active. Eq. 15
  writes ``2 alpha (q' + lambda q) <= 2 alpha |X|``, which drops the factor
  ``|r| <= sqrt(1 + lambda^2) |(q, q')|`` and the Jacobian that maps a tip force to
  joint torques (``|J^T f| <= sigma_max(J) |f|``, sigma_max over the workspace). We
  keep both: alpha_1 = sqrt(1 + lambda^2) sigma_max (a_m + a_s), where
  ``a_m = A |d|`` bounds the operator's intent F_h*, and a_s bounds
  alpha'_s = gamma F_e' - a(t) for the force driven by the active term: from
  gamma F' + F = a, alpha'_s = -F_a, whose steady amplitude per axis is
  A_a / sqrt(1 + (gamma omega_a)^2), so a_s = sqrt(2) A_a / sqrt(1 + (gamma omega_a)^2).
- omega in (0, 1) is a free parameter of the proof (default 0.5).

The bound mixes rad and rad/s, as X does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from telesurg.dynamics import mass_matrix, theta_from_masses, tip_jacobian
from telesurg.scenario import ArmConfig, Scenario

#: Grid over q2 for M's and J's extremes (M and sigma(J) depend on q2 only).
WORKSPACE_GRID = np.linspace(-math.pi, math.pi, 3601)


def block_eigenvalues(mu: float, lam: float, beta: float) -> tuple[float, float]:
    """Eigenvalues of [[lam^2 mu + 2 beta lam, lam mu], [lam mu, mu]], ascending."""
    trace = lam * lam * mu + 2.0 * beta * lam + mu
    det = 2.0 * beta * lam * mu
    root = math.sqrt(max(trace * trace - 4.0 * det, 0.0))
    # The small root in the stable form det / large, not (trace - root) / 2.
    large = 0.5 * (trace + root)
    return det / large, large


def quadratic_form_bounds(mu_min: float, mu_max: float, lam: float, beta: float) -> tuple[float, float]:
    """(min, max) eigenvalue of one arm's block B over M's eigenvalues in [mu_min, mu_max].

    The small eigenvalue grows with mu and so does the large one, so the
    extremes sit at the ends of the interval.
    """
    return block_eigenvalues(mu_min, lam, beta)[0], block_eigenvalues(mu_max, lam, beta)[1]


def mass_eigenvalue_range(arm: ArmConfig) -> tuple[float, float]:
    """Smallest and largest eigenvalue of M(q) over every q2 (kg m^2)."""
    theta = theta_from_masses(arm.m1, arm.m2, arm.l1, arm.l2)
    eig = np.array([np.linalg.eigvalsh(mass_matrix((0.0, q2), theta)) for q2 in WORKSPACE_GRID])
    return float(eig.min()), float(eig.max())


def jacobian_gain(arm: ArmConfig) -> float:
    """Largest singular value of J(q) over the workspace (m/rad)."""
    return max(float(np.linalg.norm(tip_jacobian((0.0, q2), arm.l1, arm.l2), 2)) for q2 in WORKSPACE_GRID)


def k_min(coupling_gain: float, lam: float, beta_m: float, beta_s: float) -> float:
    """K_min of Theorem 2 for a scalar lambda (lambda_min(Lambda) = lambda)."""
    l2 = lam * lam
    return min(2 * coupling_gain * l2, 2 * coupling_gain, 2 * beta_m, 2 * beta_s, 2 * beta_m * l2,
               2 * beta_s * l2)


@dataclass(frozen=True)
class UltimateBound:
    """Every number that goes into Theorem 2's bound, and the bound."""

    p_min: float
    p_max: float
    k_min: float
    alpha_1: float
    omega: float
    beta_m: float
    beta_s: float
    operator_active: float  # a_m, N
    tissue_active: float  # a_s, N
    sigma_max: float  # m/rad
    radius: float  # 2 alpha_1 / (K_min omega), where V1' turns negative
    bound: float  # c1^-1(c2(radius))


def theorem2_bound(scenario: Scenario, omega: float = 0.5, beta_m: float | None = None,
                   beta_s: float | None = None) -> UltimateBound:
    """Evaluate c1^-1(c2(2 alpha_1 / (K_min omega))) for a scenario (module doc)."""
    if not 0.0 < omega < 1.0:
        raise ValueError(f"omega must be in (0, 1), got {omega}")
    c, o, ts = scenario.controller, scenario.operator, scenario.tissue
    lam = c.lambda_
    beta_m = o.damping if beta_m is None else beta_m
    beta_s = ts.damping if beta_s is None else beta_s
    blocks = []
    for arm, beta in ((scenario.master, beta_m), (scenario.slave, beta_s)):
        blocks.append(quadratic_form_bounds(*mass_eigenvalue_range(arm), lam, beta))
    error_block = c.coupling_gain * lam
    p_min = min(min(b[0] for b in blocks), error_block)
    p_max = max(max(b[1] for b in blocks), error_block)
    operator_active = abs(o.intent_amplitude) * math.hypot(*o.intent_direction)
    tissue_active = math.sqrt(2.0) * abs(ts.active_amplitude) / math.hypot(
        1.0, ts.relaxation_time * ts.active_omega)
    sigma = max(jacobian_gain(scenario.master), jacobian_gain(scenario.slave))
    alpha_1 = math.sqrt(1.0 + lam * lam) * sigma * (operator_active + tissue_active)
    kmin = k_min(c.coupling_gain, lam, beta_m, beta_s)
    radius = 2.0 * alpha_1 / (kmin * omega) if kmin > 0 else math.inf
    return UltimateBound(p_min, p_max, kmin, alpha_1, omega, beta_m, beta_s, operator_active,
                         tissue_active, sigma, radius, math.sqrt(p_max / p_min) * radius)


# -- analytic stability conditions under delay, for a sweep's maps ----------------------------------

@dataclass(frozen=True)
class StabilityCondition:
    """A law's delay-independent stability (or passivity) condition as a margin: >= 1 holds.

    ``keys``: the scenario keys it reads (gains and the configured one-way delays T_f, T_b);
    ``margin(values)`` takes them as numbers or arrays (broadcast) and returns the margin, or None
    where the condition draws no boundary (per-joint gains that differ; a gain derived from the delays).
    """

    law: str
    keys: tuple[str, ...]
    label: str
    margin: object  # Callable[[Mapping[str, Any]], np.ndarray | None]


def _one_gain(value):
    """A gain as one number or array; None for per-joint values that differ (no single boundary)."""
    if value is None:
        return None
    if isinstance(value, tuple):
        return value[0] if len(set(value)) == 1 else None
    return value


def _round_trip(values) -> np.ndarray:
    return np.asarray(values["channel.forward_delay"], dtype=float) + np.asarray(values["channel.backward_delay"],
                                                                                 dtype=float)


def pd_margin(values) -> np.ndarray | None:
    """rho = 4 B^2 / (K^2 (T_f + T_b)^2) (Nuno et al. 2009; MODELS.md section 1, pd)."""
    k, b = _one_gain(values["controller.pd.stiffness"]), _one_gain(values["controller.pd.damping"])
    if k is None or b is None:
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        return 4.0 * np.asarray(b, dtype=float) ** 2 / (np.asarray(k, dtype=float) ** 2 * _round_trip(values) ** 2)


def passive_pd_margin(values) -> np.ndarray | None:
    """K_dis / ((T_f + T_b)/2 K_P) (Lee and Spong 2006; MODELS.md section 1, passive_pd). None when
    K_dis is derived from the configured delays: then it is 1 at every point."""
    k_p = _one_gain(values["controller.passive_pd.stiffness"])
    k_dis = _one_gain(values["controller.passive_pd.dissipation"])
    if k_p is None or k_dis is None:
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(k_dis, dtype=float) / (0.5 * _round_trip(values) * np.asarray(k_p, dtype=float))


#: The laws with an analytic condition a stability map draws as its boundary (margin = 1).
STABILITY = {
    "pd": StabilityCondition("pd", ("controller.pd.stiffness", "controller.pd.damping", "channel.forward_delay",
                                    "channel.backward_delay"), "Nuno et al.: 4 B² = K² (T_f + T_b)²", pd_margin),
    "passive_pd": StabilityCondition(
        "passive_pd", ("controller.passive_pd.stiffness", "controller.passive_pd.dissipation",
                       "channel.forward_delay", "channel.backward_delay"),
        "Lee and Spong: K_dis = (T_f + T_b) K_P / 2", passive_pd_margin),
}


def scenario_value(scenario: Scenario, key: str):
    """The value of a dotted scenario key (``section.key`` or ``section.table.key``)."""
    value = scenario
    for part in key.split("."):
        value = getattr(value, part)
    return value
