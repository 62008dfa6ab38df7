"""Measures of a run, as pure functions of logged arrays.

Definitions (used in summary.json and docs/guide/outputs.md):

- sync error e(t) = q_master(t - T_f) - q_slave(t), per joint (rad);
- RMS sync error: per joint, sqrt(mean(e^2)) over all logged samples;
- settling time: the earliest logged time t_s such that
  ``max_j |e_j(t)| <= fraction * max_j |e_j(0)|`` for every logged t >= t_s
  (fraction = 0.01 unless stated); null when the error never settles.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

SETTLING_FRACTION = 0.01


def rms(values: ArrayLike) -> np.ndarray:
    """Root mean square along the time axis (axis 0)."""
    v = np.asarray(values, dtype=float)
    return np.sqrt(np.mean(v * v, axis=0))


def settling_time(t: ArrayLike, error: ArrayLike, fraction: float = SETTLING_FRACTION) -> float | None:
    """Earliest t_s after which ``max_j |e_j|`` stays ``<= fraction * max_j |e_j(t_0)|``."""
    e = np.atleast_2d(np.asarray(error, dtype=float).T).T
    return settling_time_to(t, e, fraction * float(np.max(np.abs(e[0]))))


#: The final window over which "ultimate" quantities are measured (s).
ULTIMATE_WINDOW = 5.0


def delayed(t: ArrayLike, values: ArrayLike, delay: float) -> np.ndarray:
    """values(t - delay) on the grid t, holding values(t_0) before t_0 + delay.

    Exact on the grid when delay is a whole number of sample periods; linear
    interpolation between samples otherwise.
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(values, dtype=float)
    if delay == 0.0:
        return v.copy()
    shifted = np.maximum(t - delay, t[0])
    if v.ndim == 1:
        return np.interp(shifted, t, v)
    return np.stack([np.interp(shifted, t, v[:, j]) for j in range(v.shape[1])], axis=1)


def settling_time_to(t: ArrayLike, error: ArrayLike, threshold: float) -> float | None:
    """Earliest t_s after which ``max_j |e_j(t)| <= threshold`` at every sample; None if never."""
    t = np.asarray(t, dtype=float)
    size = np.max(np.abs(np.atleast_2d(np.asarray(error, dtype=float).T).T), axis=1)
    outside = np.nonzero(size > threshold)[0]
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return None if last + 1 >= t.size else float(t[last + 1])


def parameter_settling_time(t: ArrayLike, theta: ArrayLike, rate: float = 0.01) -> float | None:
    """Earliest t_s after which ``|theta'(t)| <= rate |theta(t)|`` (per second) at every sample.

    theta' is the finite difference over one sample period.
    """
    t = np.asarray(t, dtype=float)
    th = np.asarray(theta, dtype=float)
    speed = np.linalg.norm(np.diff(th, axis=0), axis=1) / np.diff(t)
    size = np.linalg.norm(th[1:], axis=1)
    outside = np.nonzero(speed > rate * size)[0]
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return None if last + 2 >= t.size else float(t[last + 2])


def state_norm(q_m, q_s, dq_m, dq_s, e_m, e_s) -> np.ndarray:
    """``|X(t)|`` for X = [q_m, q_s, q_m', q_s', e_m, e_s] (rad and rad/s mixed, as in eq. 15)."""
    x = np.concatenate([np.asarray(a, dtype=float) for a in (q_m, q_s, dq_m, dq_s, e_m, e_s)], axis=1)
    return np.linalg.norm(x, axis=1)


def final_window(t: ArrayLike, window: float = ULTIMATE_WINDOW) -> np.ndarray:
    """Boolean mask of the samples in the last ``window`` seconds."""
    t = np.asarray(t, dtype=float)
    return t >= t[-1] - window


# -- Accumulated as the run goes (kernel form: both engines call these) ------------------------
#
# summary.json's statistics, kept in one flat buffer so memory stays flat
# whatever the duration (MODELS.md section 6). Logged-sample statistics are
# updated at every /telesurg/state sample (including the final one at t =
# duration); physics-step statistics at every step k = 0..n-1; network ages
# and contact at every sampled step 0..n. Scalars first, then the per-joint
# sync error sums, its initial and last values (n each) and the last logged
# theta_hat of each side, sized by the run (initial_accumulators).

from telesurg.kernel import kernel  # noqa: E402

(N_LOGGED, THRESHOLD, SETTLED_AT, UNSETTLED,
 PEAK_FORCE, SUMSQ_FORCE, STEPS_ABOVE, PEAK_PENETRATION, CONTACT_LOSSES, WAS_IN_CONTACT,
 OPERATOR_IN, TISSUE_OUT, LOWEST_NET,
 AGE_SUM_F, AGE_MAX_F, AGE_SUM_B, AGE_MAX_B, AGE_SAMPLES, PHYSICS_STEPS, FORCE_LIMIT,
 JOINTS, THETA_COUNT_M, THETA_COUNT_S) = range(23)
ARRAYS = 23  # then SUMSQ_E (n), E0 (n), E_LAST (n), THETA_M, THETA_S


def sumsq_e(n: int) -> int:
    """The offset (from the accumulators' start) of the sync error's per-joint sums of squares (n, rad^2)."""
    return ARRAYS


def e0(n: int) -> int:
    """The offset of the sync error's initial value e(0) (n joints, rad)."""
    return ARRAYS + n


def e_last(n: int) -> int:
    """The offset of the sync error's last logged value (n joints, rad)."""
    return ARRAYS + 2 * n


def theta_m(n: int) -> int:
    """The offset of the master's last logged theta_hat (after the 3 n sync-error entries)."""
    return ARRAYS + 3 * n


def theta_s(n: int, count_m: int) -> int:
    """The offset of the slave's last logged theta_hat (after the master's ``count_m``)."""
    return ARRAYS + 3 * n + count_m


def initial_accumulators(force_limit: float, joints: int = 2, theta_master: int = 3,
                         theta_slave: int = 3) -> list[float]:
    """The accumulators at t = 0: zeros, with the force limit (N), n and each side's theta_hat count set.

    ``joints`` is n (the sync error's entries: 3 for a task-space law's tip error), ``theta_master``
    and ``theta_slave`` the parameters each side logs (MODELS.md section 6).
    """
    m = [0.0] * (ARRAYS + 3 * joints + theta_master + theta_slave)
    m[FORCE_LIMIT] = force_limit
    m[JOINTS] = float(joints)
    m[THETA_COUNT_M] = float(theta_master)
    m[THETA_COUNT_S] = float(theta_slave)
    return m


@kernel
def norm(Q, f, dim):
    """``|Q[f:f+dim]|``, summed from the first component (two components: exactly sqrt(x x + y y))."""
    total = Q[f] * Q[f]
    for i in range(1, dim):
        total += Q[f + i] * Q[f + i]
    return math.sqrt(total)


@kernel
def dot(A, a, B, b, dim):
    """A[a:a+dim] . B[b:b+dim], summed from the first component."""
    total = A[a] * B[b]
    for i in range(1, dim):
        total += A[a + i] * B[b + i]
    return total


@kernel
def accumulate_sample(M, m, t, Q, e, f, dim, penetration, T, tm, ts):
    """A /telesurg/state sample: sync error RMS, initial and final values, settling; force and penetration.

    Q[e:e+n] is the sync error, Q[f:f+dim] F_e, T[tm:] and T[ts:] each side's theta_hat(k).
    """
    n = int(M[m + JOINTS])
    size = abs(Q[e])
    for j in range(1, n):
        size = max(size, abs(Q[e + j]))
    if M[m + N_LOGGED] == 0.0:
        for j in range(n):
            M[m + ARRAYS + n + j] = Q[e + j]
        M[m + THRESHOLD] = SETTLING_FRACTION * size
        M[m + SETTLED_AT] = t
    M[m + N_LOGGED] += 1.0
    for j in range(n):
        M[m + ARRAYS + j] += Q[e + j] * Q[e + j]
        M[m + ARRAYS + 2 * n + j] = Q[e + j]
    if size > M[m + THRESHOLD]:
        M[m + UNSETTLED] = 1.0
    elif M[m + UNSETTLED] != 0.0:
        M[m + UNSETTLED] = 0.0
        M[m + SETTLED_AT] = t
    force = norm(Q, f, dim)
    if force > M[m + PEAK_FORCE]:
        M[m + PEAK_FORCE] = force
    M[m + SUMSQ_FORCE] += force * force
    if penetration > M[m + PEAK_PENETRATION]:
        M[m + PEAK_PENETRATION] = penetration
    count_m, count_s = int(M[m + THETA_COUNT_M]), int(M[m + THETA_COUNT_S])
    at = m + ARRAYS + 3 * n
    for i in range(count_m):
        M[at + i] = T[tm + i]
    for i in range(count_s):
        M[at + count_m + i] = T[ts + i]


@kernel
def accumulate_step(M, m, dt, Q, fh, vm, fe, vs, dim_m, dim_s):
    """A physics step k < n: the energies (F_h . x_m', F_e . x_s') and the time above the force limit."""
    M[m + OPERATOR_IN] += dt * dot(Q, fh, Q, vm, dim_m)
    M[m + TISSUE_OUT] += dt * dot(Q, fe, Q, vs, dim_s)
    net = M[m + OPERATOR_IN] - M[m + TISSUE_OUT]
    if net < M[m + LOWEST_NET]:
        M[m + LOWEST_NET] = net
    if norm(Q, fe, dim_s) > M[m + FORCE_LIMIT]:
        M[m + STEPS_ABOVE] += 1.0
    M[m + PHYSICS_STEPS] += 1.0


@kernel
def accumulate_every_sample(M, m, age_forward, age_backward, in_contact):
    """Every sampled step 0..n: sample ages (steps) and contact losses."""
    M[m + AGE_SUM_F] += age_forward
    if age_forward > M[m + AGE_MAX_F]:
        M[m + AGE_MAX_F] = age_forward
    M[m + AGE_SUM_B] += age_backward
    if age_backward > M[m + AGE_MAX_B]:
        M[m + AGE_MAX_B] = age_backward
    M[m + AGE_SAMPLES] += 1.0
    if M[m + WAS_IN_CONTACT] != 0.0 and in_contact == 0.0:
        M[m + CONTACT_LOSSES] += 1.0
    M[m + WAS_IN_CONTACT] = in_contact
