"""When a run counts as diverged, as kernels both engines call (docs/guide/running.md).

Checked at every step: ``|tau| <= MAX_TORQUE`` for every joint, before MuJoCo
sees the torque. Checked at every sample: the state is finite,
``|q| <= MAX_JOINT_ANGLE``, ``|q'| <= MAX_JOINT_SPEED``,
``|theta_hat| <= MAX_THETA_HAT``, and MuJoCo raised no warning.
"""

from __future__ import annotations

import math

from telesurg.kernel import kernel
from telesurg.layout import (
    REASON_ANGLE,
    REASON_NONFINITE,
    REASON_SPEED,
    REASON_THETA,
    REASON_TORQUE,
    REASON_WARNING,
    SIDE_DQ,
    SIDE_N,
    SIDE_NTHETA,
    SIDE_Q,
    SIDE_TAU,
    SIDE_THETA,
)

MAX_TORQUE = 1e6  # N m, any joint
MAX_JOINT_ANGLE = 100.0  # rad
MAX_JOINT_SPEED = 1000.0  # rad/s
MAX_THETA_HAT = 1e6

REASONS = {
    REASON_TORQUE: f"|tau| > {MAX_TORQUE:g} N m or non-finite",
    REASON_NONFINITE: "non-finite state",
    REASON_ANGLE: f"|q| > {MAX_JOINT_ANGLE:g} rad",
    REASON_SPEED: f"|dq| > {MAX_JOINT_SPEED:g} rad/s",
    REASON_THETA: f"|theta_hat| > {MAX_THETA_HAT:g}",
    REASON_WARNING: "MuJoCo warning",
}


@kernel
def torques_in_bounds(U, side):
    """Every torque of the side finite and within MAX_TORQUE (a chained comparison is False for NaN)."""
    lim = MAX_TORQUE
    tau = int(U[side + SIDE_TAU])
    for j in range(int(U[side + SIDE_N])):
        if not -lim <= U[tau + j] <= lim:
            return False
    return True


@kernel
def total(Q, a, n):
    """The sum of Q[a:a+n]: finite exactly when every entry is (a cheap check of a block's finiteness)."""
    value = 0.0
    for i in range(n):
        value += Q[a + i]
    return value


@kernel
def largest(Q, a, n):
    """The largest magnitude in Q[a:a+n], 0 for n = 0 (a non-finite entry is caught by :func:`total`)."""
    value = 0.0
    for i in range(n):
        value = max(value, abs(Q[a + i]))
    return value


@kernel
def sample_out_of_bounds(U, master, slave, fh, dim_m, fe, dim_s):
    """0 if the sample is within bounds, else the REASON_* code."""
    value = total(U, fh, dim_m) + total(U, fe, dim_s)
    angle, speed, theta = 0.0, 0.0, 0.0
    for side in (master, slave):
        n = int(U[side + SIDE_N])
        q, dq, th, count = int(U[side + SIDE_Q]), int(U[side + SIDE_DQ]), int(U[side + SIDE_THETA]), \
            int(U[side + SIDE_NTHETA])
        value += total(U, q, n) + total(U, dq, n) + total(U, th, count)
        angle = max(angle, largest(U, q, n))
        speed = max(speed, largest(U, dq, n))
        theta = max(theta, largest(U, th, count))
    if not math.isfinite(value):
        return REASON_NONFINITE
    if angle > MAX_JOINT_ANGLE:
        return REASON_ANGLE
    if speed > MAX_JOINT_SPEED:
        return REASON_SPEED
    if theta > MAX_THETA_HAT:
        return REASON_THETA
    return 0
