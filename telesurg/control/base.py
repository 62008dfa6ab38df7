"""What every law is packed from, and the python engine's wrapper around a law's kernels.

A law module (one per file in this folder) defines:

- ``NAME`` (its ``controller.law`` name) and ``CODE`` (its number in the native dispatch);
- ``Config``: the frozen dataclass of its ``[controller.<name>]`` table (None for the
  adaptive law, whose keys sit at the top of ``[controller]``);
- ``pack(config, side) -> Packed``: its parameter and initial state lists for one side;
- the kernels ``message(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3) -> (m0, m1, m2, m3)``
  (what this side sends; ``h`` is the held message from the other side) and
  ``torque(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3) -> (tau1, tau2)``, which also
  advances the law's state by one step;
- ``LOGS_THETA_HAT``: whether the state's first three entries are a theta_hat to log;
- ``margin(config, summary_network, scenario)``: its stability margin for summary.json, or None.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from telesurg.dynamics import theta_from_masses
from telesurg.kernel import Packed

Gravity = Literal["estimate", "true", "none"]


@dataclass(frozen=True)
class SideContext:
    """What one side's law may know: its own arm, the timestep, gravity and the configured delays."""

    side: Literal["master", "slave"]
    timestep: float  # s
    gravity: float  # m/s^2
    l1: float  # m, true link lengths (known to every law, as the paper assumes)
    l2: float
    true_theta: tuple[float, float, float]  # kg m^2, from the arm's true masses
    theta_hat0: tuple[float, float, float]  # controller.theta_hat0
    master_q0: tuple[float, float]  # rad, the master's start (the wave slave's q_sd(0))
    forward_delay: float  # s, configured base delays
    backward_delay: float

    @property
    def g_over_l1(self) -> float:
        return self.gravity / self.l1


def side_context(scenario, side: str) -> SideContext:
    arm = getattr(scenario, side)
    c = scenario.controller
    return SideContext(side, scenario.simulation.timestep, scenario.simulation.gravity, arm.l1, arm.l2,
                       tuple(theta_from_masses(arm.m1, arm.m2, arm.l1, arm.l2).tolist()),
                       c.theta_hat0, scenario.master.q0, scenario.channel.forward_delay,
                       scenario.channel.backward_delay)


def gravity_theta(mode: Gravity, side: SideContext) -> tuple[float, float]:
    """(theta2, theta3) of the gravity compensation G(q; theta_g): MODELS.md section 1."""
    if mode == "true":
        return side.true_theta[1], side.true_theta[2]
    if mode == "estimate":
        return side.theta_hat0[1], side.theta_hat0[2]
    return 0.0, 0.0


class KernelLaw:
    """A built-in law as the python engine's controller: its kernels called over Python lists."""

    __slots__ = ("module", "params", "state", "_message", "_torque", "logs_theta_hat")

    def __init__(self, module, packed: Packed) -> None:
        self.module = module
        self.params = list(packed.params)
        self.state = list(packed.state)
        self._message, self._torque = module.message, module.torque
        self.logs_theta_hat = module.LOGS_THETA_HAT

    def message(self, q, dq, received) -> tuple[float, float, float, float]:
        return self._message(self.params, 0, self.state, 0, q[0], q[1], dq[0], dq[1], *received[:4])

    def torque(self, q, dq, received) -> tuple[float, float]:
        return self._torque(self.params, 0, self.state, 0, q[0], q[1], dq[0], dq[1], *received[:4])

    @property
    def theta_hat(self) -> tuple[float, float, float] | None:
        return tuple(self.state[:3]) if self.logs_theta_hat else None
