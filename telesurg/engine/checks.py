"""When a run counts as diverged, as kernels both engines call (documented in the README).

Checked at every step: |tau| <= MAX_TORQUE for every joint, before MuJoCo
sees the torque. Checked at every sample: the state is finite, |q| <=
MAX_JOINT_ANGLE, |q'| <= MAX_JOINT_SPEED, |theta_hat| <= MAX_THETA_HAT, and
MuJoCo raised no warning.
"""

from __future__ import annotations

import math

from telesurg.engine.layout import (
    REASON_ANGLE,
    REASON_NONFINITE,
    REASON_SPEED,
    REASON_THETA,
    REASON_TORQUE,
    REASON_WARNING,
)
from telesurg.kernel import kernel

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
def torque_in_bounds(a, b, c, d):
    """All four torques finite and within MAX_TORQUE (a chained comparison is False for NaN)."""
    lim = MAX_TORQUE
    return -lim <= a <= lim and -lim <= b <= lim and -lim <= c <= lim and -lim <= d <= lim


@kernel
def sample_out_of_bounds(qm1, qm2, qs1, qs2, dqm1, dqm2, dqs1, dqs2, tm1, tm2, tm3, ts1, ts2, ts3,
                         fhx, fhy, fex, fey):
    """0 if the sample is within bounds, else the REASON_* code."""
    total = (qm1 + qm2 + qs1 + qs2 + dqm1 + dqm2 + dqs1 + dqs2 + tm1 + tm2 + tm3 + ts1 + ts2 + ts3
             + fhx + fhy + fex + fey)
    if not math.isfinite(total):
        return REASON_NONFINITE
    if max(abs(qm1), abs(qm2), abs(qs1), abs(qs2)) > MAX_JOINT_ANGLE:
        return REASON_ANGLE
    if max(abs(dqm1), abs(dqm2), abs(dqs1), abs(dqs2)) > MAX_JOINT_SPEED:
        return REASON_SPEED
    if max(abs(tm1), abs(tm2), abs(tm3), abs(ts1), abs(ts2), abs(ts3)) > MAX_THETA_HAT:
        return REASON_THETA
    return 0
