"""The surgeon at the master (NOTES.md, eq. 5 and Section 5).

    F_h = F_h*(t) - (K_h (x - x_home) + B_h x' + M_h x''),   F_h*(t) = A sin(omega t) d

An operator model is anything with ``force(t, tip, tip_velocity) -> (Fx, Fy)``,
called once per physics step with the master tip's state; it returns F_h for
that step, applied at the master tip, and advances its own state.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import sin
from typing import Protocol


class OperatorModel(Protocol):
    def force(
        self, t: float, tip: tuple[float, float], tip_velocity: tuple[float, float]
    ) -> tuple[float, float]:
        """Return F_h(k) for the step starting at t; advance to k + 1."""
        ...


@dataclass(frozen=True)
class ImpedanceParams:
    """Operator impedance and intent (Section 5 values as defaults)."""

    stiffness: float = 100.0  # K_h, N/m
    damping: float = 2.0  # B_h, N s/m
    mass: float = 0.01  # M_h, kg
    intent_amplitude: float = 5.0  # A, N
    intent_omega: float = 0.1  # omega, rad/s
    intent_direction: tuple[float, float] = (1.0, 1.0)  # d, applied per component


class ImpedanceOperator:
    """Active intent minus a passive impedance about the tip's start, x_home.

    x'' is the tip acceleration over the previous step, (x'(k) - x'(k-1)) / dt,
    and zero at k = 0: the controller never reads the current step's
    acceleration, which would make the force depend on itself.
    """

    __slots__ = ("params", "_gains", "_home", "_last_velocity")

    def __init__(self, params: ImpedanceParams, timestep: float) -> None:
        self.params = params
        p = params
        # M_h x'' = (M_h / dt) (x'(k) - x'(k-1))
        self._gains = (p.stiffness, p.damping, p.mass / timestep, p.intent_amplitude,
                       p.intent_omega, *p.intent_direction)
        self._home: tuple[float, float] | None = None
        self._last_velocity: tuple[float, float] = (0.0, 0.0)

    def force(
        self, t: float, tip: tuple[float, float], tip_velocity: tuple[float, float]
    ) -> tuple[float, float]:
        if self._home is None:
            self._home = (tip[0], tip[1])
            self._last_velocity = tip_velocity
        kh, bh, mh_dt, amplitude, omega, dx, dy = self._gains
        home, last = self._home, self._last_velocity
        intent = amplitude * sin(omega * t)
        vx, vy = tip_velocity
        fx = intent * dx - (kh * (tip[0] - home[0]) + bh * vx + mh_dt * (vx - last[0]))
        fy = intent * dy - (kh * (tip[1] - home[1]) + bh * vy + mh_dt * (vy - last[1]))
        self._last_velocity = tip_velocity
        return fx, fy
