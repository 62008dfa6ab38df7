"""Tissue models: Kelvin-Boltzmann with an active term (NOTES.md, eqs. 1 and 2).

    gamma F_e' + F_e = beta x + alpha x' + a(t),   a(t) = A_a sin(omega_a t)

A tissue model is anything with ``force(t, tip, tip_velocity) -> (Fx, Fy)``:
called once per physics step with the slave tip's state at time t, it returns
F_e, the force the tip applies to the tissue during that step (the slave feels
-F_e), and then advances its own state by one step. Forces and positions are in
the arm's plane (horizontal, vertical), N and m.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import cos, exp, sin
from typing import Protocol


class TissueModel(Protocol):
    """Environment force model, advanced once per physics step."""

    def force(
        self, t: float, tip: tuple[float, float], tip_velocity: tuple[float, float]
    ) -> tuple[float, float]:
        """Return F_e(k) for the step starting at t; advance to k + 1."""
        ...

    def surface_height(self, t: float) -> float:
        """Vertical position of the tissue surface at t (m, arm plane), for drawing."""
        ...


def relaxation_factor(timestep: float, relaxation_time: float) -> float:
    """e^(-dt/gamma): the exact zero-order-hold discretization of the first-order lag."""
    return exp(-timestep / relaxation_time)


def kelvin_boltzmann_step(force: float, drive: float, decay: float) -> float:
    """F(k+1) = e^(-dt/gamma) F(k) + (1 - e^(-dt/gamma)) u(k), u held over the step."""
    return decay * force + (1.0 - decay) * drive


@dataclass(frozen=True)
class KelvinBoltzmannParams:
    """Parameters of eq. 2 (Section 5 values as defaults)."""

    stiffness: float = 100.76  # beta, N/m
    damping: float = 30.76  # alpha, N s/m
    relaxation_time: float = 0.06  # gamma, s
    active_amplitude: float = 0.1  # A_a, N
    active_omega: float = 2.0  # omega_a, rad/s

    def active(self, t: float) -> float:
        """a(t) = A_a sin(omega_a t) (N)."""
        return self.active_amplitude * sin(self.active_omega * t)


class AttachedTissue:
    """The paper's contact (Section 5): always in contact, eq. 2 per Cartesian axis.

    x is the tip's displacement from its position at the first call (t = 0).
    The force state starts at zero: the tissue is at rest before contact.
    """

    __slots__ = ("params", "_coefficients", "_origin", "_state", "_tip_height")

    def __init__(self, params: KelvinBoltzmannParams, timestep: float) -> None:
        self.params = params
        self._coefficients = (params.stiffness, params.damping,
                              relaxation_factor(timestep, params.relaxation_time),
                              params.active_amplitude, params.active_omega)
        self._origin: tuple[float, float] | None = None
        self._state = (0.0, 0.0)
        self._tip_height = 0.0

    def force(
        self, t: float, tip: tuple[float, float], tip_velocity: tuple[float, float]
    ) -> tuple[float, float]:
        if self._origin is None:
            self._origin = (tip[0], tip[1])
        state, origin = self._state, self._origin
        self._tip_height = tip[1]
        beta, alpha, decay, amplitude, omega = self._coefficients
        a = amplitude * sin(omega * t)
        drive_x = beta * (tip[0] - origin[0]) + alpha * tip_velocity[0] + a
        drive_y = beta * (tip[1] - origin[1]) + alpha * tip_velocity[1] + a
        self._state = (kelvin_boltzmann_step(state[0], drive_x, decay),
                       kelvin_boltzmann_step(state[1], drive_y, decay))
        return state

    def surface_height(self, t: float) -> float:
        # Attached to the tip: the drawn surface goes where the tip takes it.
        return self._tip_height


@dataclass(frozen=True)
class HeartSurface:
    """Rest surface of a beating tissue: y_s(t) = y0 + offset + A sin(omega t), normal +y."""

    offset: float = 0.0  # m, rest surface above the slave tip's start height
    amplitude: float = 0.005  # m
    omega: float = 2.0  # rad/s

    def height(self, t: float, y0: float) -> float:
        return y0 + self.offset + self.amplitude * sin(self.omega * t)

    def speed(self, t: float) -> float:
        return self.amplitude * self.omega * cos(self.omega * t)


class UnilateralTissue:
    """Contact along the surface normal only, only while the tip presses in.

    Penetration p = y_s(t) - y_tip (> 0 in contact). While in contact, eq. 2
    is driven by u = beta p + alpha p' + a(t); out of contact u = 0, so the
    force state relaxes towards zero. The applied normal force is
    max(F(k), 0) in contact and 0 otherwise: the tissue never pulls. The tip
    pushes the tissue down, so F_e = (0, -max(F, 0)).
    """

    def __init__(
        self, params: KelvinBoltzmannParams, surface: HeartSurface, timestep: float
    ) -> None:
        self.params = params
        self.surface = surface
        self._decay = relaxation_factor(timestep, params.relaxation_time)
        self._y0: float | None = None
        self._state = 0.0
        self.in_contact = False
        self.contact_changes: list[tuple[float, bool]] = []  # (t, in contact), drained by the scene log

    def force(
        self, t: float, tip: tuple[float, float], tip_velocity: tuple[float, float]
    ) -> tuple[float, float]:
        p = self.params
        if self._y0 is None:
            self._y0 = tip[1]
        penetration = self.surface.height(t, self._y0) - tip[1]
        contact = penetration > 0.0
        if contact != self.in_contact:
            self.in_contact = contact
            self.contact_changes.append((t, contact))
        state = self._state
        if contact:
            rate = self.surface.speed(t) - tip_velocity[1]
            drive = p.stiffness * penetration + p.damping * rate + p.active(t)
            normal = state if state > 0.0 else 0.0
        else:
            drive = 0.0
            normal = 0.0
        self._state = kelvin_boltzmann_step(state, drive, self._decay)
        return (0.0, -normal)

    def surface_height(self, t: float) -> float:
        return self.surface.height(t, self._y0 if self._y0 is not None else 0.0)
