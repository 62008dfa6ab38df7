"""Analytic dynamics of the paper's 2-link planar arm (NOTES.md, eq. 3).

Pure functions of arrays: nothing here knows about MuJoCo. Each quantity has a
scalar kernel (``*_terms``, :mod:`telesurg.kernel` form) used by the per-step
controllers of both engines, and an array form for everyone else. Both forms
share the kernel, so there is one implementation.

Conventions: q = (q1, q2) in rad, q1 from the horizontal, counter-clockwise
positive, q2 relative to link 1. Point masses m1, m2 (kg) at the link tips,
link lengths l1, l2 (m). Tip coordinates are in the arm's vertical plane,
relative to the shoulder: (horizontal, vertical).
"""

from __future__ import annotations

from math import cos, sin

import numpy as np
from numpy.typing import ArrayLike, NDArray

from telesurg.kernel import kernel

Array = NDArray[np.float64]


def theta_from_masses(m1: float, m2: float, l1: float, l2: float) -> Array:
    """Dynamic parameters theta = [m2 l2^2, m2 l1 l2, (m1 + m2) l1^2] (Section 5)."""
    return np.array([m2 * l2 * l2, m2 * l1 * l2, (m1 + m2) * l1 * l1])


@kernel
def mass_matrix_terms(q2: float, th1: float, th2: float, th3: float) -> tuple[float, float, float]:
    """(M11, M12, M22) of M(q); M22 = theta1 (NOTES.md corrects the paper's m1 l2^2)."""
    c2 = cos(q2)
    return th3 + th1 + 2.0 * th2 * c2, th1 + th2 * c2, th1


def mass_matrix(q: ArrayLike, theta: ArrayLike) -> Array:
    """Joint-space inertia M(q) (kg m^2), shape (2, 2)."""
    q = np.asarray(q, dtype=float)
    m11, m12, m22 = mass_matrix_terms(q[1], *np.asarray(theta, dtype=float))
    return np.array([[m11, m12], [m12, m22]])


def coriolis_matrix(q: ArrayLike, dq: ArrayLike, theta: ArrayLike) -> Array:
    """C(q, q') with M' - 2C skew-symmetric (NOTES.md), shape (2, 2)."""
    q = np.asarray(q, dtype=float)
    dq = np.asarray(dq, dtype=float)
    h = float(np.asarray(theta, dtype=float)[1]) * sin(q[1])
    return np.array([[-h * dq[1], -h * (dq[0] + dq[1])], [h * dq[0], 0.0]])


@kernel
def gravity_terms(
    q1: float, q2: float, th2: float, th3: float, g_over_l1: float
) -> tuple[float, float]:
    """G(q) = (g / l1) [theta3 c1 + theta2 c12, theta2 c12] (N m)."""
    c12 = cos(q1 + q2)
    return g_over_l1 * (th3 * cos(q1) + th2 * c12), g_over_l1 * th2 * c12


def gravity_torque(q: ArrayLike, theta: ArrayLike, l1: float, g: float) -> Array:
    """Gravity torque G(q) (N m), shape (2,)."""
    q = np.asarray(q, dtype=float)
    theta = np.asarray(theta, dtype=float)
    return np.array(gravity_terms(q[0], q[1], theta[1], theta[2], g / l1))


@kernel
def tip_terms(
    q1: float, q2: float, dq1: float, dq2: float, l1: float, l2: float
) -> tuple[float, float, float, float]:
    """Tip position and velocity (x, y, x', y') in the arm's plane (m, m/s)."""
    c1, s1 = cos(q1), sin(q1)
    c12, s12 = cos(q1 + q2), sin(q1 + q2)
    a = l1 * c1 + l2 * c12
    b = l1 * s1 + l2 * s12
    # J = [[-b, -l2 s12], [a, l2 c12]]
    return a, b, -b * dq1 - l2 * s12 * dq2, a * dq1 + l2 * c12 * dq2


def tip_position(q: ArrayLike, l1: float, l2: float) -> Array:
    """Forward kinematics: tip = [l1 c1 + l2 c12, l1 s1 + l2 s12] (m)."""
    q = np.asarray(q, dtype=float)
    return np.array(tip_terms(q[0], q[1], 0.0, 0.0, l1, l2)[:2])


def tip_jacobian(q: ArrayLike, l1: float, l2: float) -> Array:
    """J(q) = d tip / d q (m/rad), shape (2, 2)."""
    q = np.asarray(q, dtype=float)
    s1, c1 = sin(q[0]), cos(q[0])
    s12, c12 = sin(q[0] + q[1]), cos(q[0] + q[1])
    return np.array(
        [[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]]
    )


@kernel
def regressor_terms(
    q1: float, q2: float, dq1: float, dq2: float, lam: float, g_over_l1: float
) -> tuple[float, float, float, float, float]:
    """Non-zero entries (Y11, Y12, Y13, Y21, Y22) of Y(q, q'); Y23 = 0.

    Y theta = M(q) lambda q' + C(q, q') lambda q - G(q): NOTES.md's consistent
    replacement for the paper's eqs. 7 and 17.
    """
    c2, s2 = cos(q2), sin(q2)
    gc12 = g_over_l1 * cos(q1 + q2)
    y11 = lam * (dq1 + dq2)
    y12 = lam * (2.0 * c2 * dq1 + c2 * dq2 - s2 * dq2 * q1 - s2 * (dq1 + dq2) * q2) - gc12
    y13 = lam * dq1 - g_over_l1 * cos(q1)
    y22 = lam * (c2 * dq1 + s2 * dq1 * q1) - gc12
    return y11, y12, y13, y11, y22


@kernel
def regressor_terms_per_joint(
    q1: float, q2: float, dq1: float, dq2: float, lam1: float, lam2: float, g_over_l1: float
) -> tuple[float, float, float, float, float]:
    """(Y11, Y12, Y13, Y21, Y22) of Y(q, q') theta = M(q) Lambda q' + C(q, q') Lambda q - G(q), with
    Lambda = diag(lambda_1, lambda_2) (1/s): each joint's own rate (MODELS.md section 1: every gain of a law
    is one number or one per joint).

    With a = Lambda q' and b = Lambda q: Y11 = Y21 = a1 + a2 (theta1 in M), Y12 = 2 c2 a1 + c2 a2 -
    s2 q2' b1 - s2 (q1' + q2') b2 - (g/l1) c12, Y13 = a1 - (g/l1) c1, Y22 = c2 a1 + s2 q1' b1 - (g/l1) c12.
    Equal rates take :func:`regressor_terms` itself, so a scalar lambda keeps its bits.
    """
    if lam1 == lam2:
        return regressor_terms(q1, q2, dq1, dq2, lam1, g_over_l1)
    c2, s2 = cos(q2), sin(q2)
    gc12 = g_over_l1 * cos(q1 + q2)
    a1, a2, b1, b2 = lam1 * dq1, lam2 * dq2, lam1 * q1, lam2 * q2
    y11 = a1 + a2
    y12 = 2.0 * c2 * a1 + c2 * a2 - s2 * dq2 * b1 - s2 * (dq1 + dq2) * b2 - gc12
    y13 = a1 - g_over_l1 * cos(q1)
    y22 = c2 * a1 + s2 * dq1 * b1 - gc12
    return y11, y12, y13, y11, y22


def regressor(q: ArrayLike, dq: ArrayLike, lam: float, l1: float, g: float) -> Array:
    """Regressor Y(q, q'), shape (2, 3), columns theta1..theta3."""
    q = np.asarray(q, dtype=float)
    dq = np.asarray(dq, dtype=float)
    y11, y12, y13, y21, y22 = regressor_terms(q[0], q[1], dq[0], dq[1], lam, g / l1)
    return np.array([[y11, y12, y13], [y21, y22, 0.0]])
