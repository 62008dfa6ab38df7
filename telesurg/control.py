"""Bilateral controllers (NOTES.md, eqs. 6 to 9 and 13).

A side controller is anything with two methods, both called once per physics
step with that side's joint state:

- ``message(q, dq)``: what this side sends over the network now;
- ``torque(q, dq, received)``: the joint torques for this step, given what
  arrived from the other side; it then advances the controller's own state.

To try another law, write a class with these two methods and hand one per side
to :class:`telesurg.loop.ClosedLoop`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from telesurg.dynamics import regressor_terms

Vec2 = tuple[float, float]


class SideController(Protocol):
    def message(self, q: Vec2, dq: Vec2) -> tuple[float, ...]:
        ...

    def torque(self, q: Vec2, dq: Vec2, received: tuple[float, ...]) -> Vec2:
        ...


class AdaptiveSide:
    """The paper's adaptive law for one side, as corrected in NOTES.md.

        r = q' + lambda q                                 (eq. 6)
        tau = K (r_remote(t - T) - r) - Y(q, q') theta_hat  (eq. 9, causal form)
        theta_hat' = Gamma Y^T r                           (eq. 13, sign fixed)

    theta_hat is integrated by explicit Euler: the torque at step k uses
    theta_hat(k), then theta_hat(k+1) = theta_hat(k) + dt Gamma Y(k)^T r(k).
    Gamma = adaptation_gain * I. l1 and g are known (only theta is not), so
    the gravity columns of Y use this arm's link length.
    """

    __slots__ = ("lam", "coupling_gain", "_step_gain", "_g_over_l1", "theta_hat")

    def __init__(
        self,
        lam: float,
        coupling_gain: float,
        adaptation_gain: float,
        theta_hat0: Sequence[float],
        l1: float,
        gravity: float,
        timestep: float,
    ) -> None:
        self.lam = lam
        self.coupling_gain = coupling_gain
        self._step_gain = timestep * adaptation_gain
        self._g_over_l1 = gravity / l1
        self.theta_hat: tuple[float, float, float] = tuple(float(v) for v in theta_hat0)

    def message(self, q: Vec2, dq: Vec2) -> tuple[float, float]:
        """r = q' + lambda q (rad/s)."""
        lam = self.lam
        return dq[0] + lam * q[0], dq[1] + lam * q[1]

    def torque(self, q: Vec2, dq: Vec2, received: tuple[float, ...]) -> Vec2:
        lam = self.lam
        q1, q2 = q
        dq1, dq2 = dq
        r1 = dq1 + lam * q1
        r2 = dq2 + lam * q2
        y11, y12, y13, y21, y22 = regressor_terms(q1, q2, dq1, dq2, lam, self._g_over_l1)
        th1, th2, th3 = self.theta_hat
        k = self.coupling_gain
        tau1 = k * (received[0] - r1) - (y11 * th1 + y12 * th2 + y13 * th3)
        tau2 = k * (received[1] - r2) - (y21 * th1 + y22 * th2)
        g = self._step_gain
        self.theta_hat = (th1 + g * (y11 * r1 + y21 * r2),
                          th2 + g * (y12 * r1 + y22 * r2),
                          th3 + g * (y13 * r1))
        return tau1, tau2

    @property
    def theta_hat_array(self) -> np.ndarray:
        return np.array(self.theta_hat)
