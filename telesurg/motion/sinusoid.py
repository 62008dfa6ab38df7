"""The paper's motion (NOTES.md, Section 5): a(t) = A_a sin(omega_a t), w_s(t) = A_s sin(omega_s t).

Keys (top of ``[tissue]``): active_amplitude, active_omega, surface_amplitude, surface_omega.
"""

from __future__ import annotations

import math

from telesurg.kernel import kernel

NAME = "sinusoid"
CODE = 0

ACTIVE_AMPLITUDE, ACTIVE_OMEGA, SURFACE_AMPLITUDE, SURFACE_OMEGA = 0, 1, 2, 3


def pack(tissue) -> list[float]:
    """The motion's parameters from the ``[tissue]`` table: [A_a (N), omega_a (rad/s), A_s (m), omega_s (rad/s)]."""
    return [tissue.active_amplitude, tissue.active_omega, tissue.surface_amplitude, tissue.surface_omega]


@kernel
def motion(P, p, t):
    """(a(t) (N), w_s(t) (m), w_s'(t) (m/s)) at time t (s): the paper's sinusoids.

    a = A_a sin(omega_a t) (NOTES.md, Tissue: 0.1 sin(2 t) N), w_s = A_s sin(omega_s t) and its
    derivative A_s omega_s cos(omega_s t) (MODELS.md section 4, ``sinusoid``).
    """
    amplitude, omega = P[p + SURFACE_AMPLITUDE], P[p + SURFACE_OMEGA]
    return (P[p + ACTIVE_AMPLITUDE] * math.sin(P[p + ACTIVE_OMEGA] * t),
            amplitude * math.sin(omega * t), amplitude * omega * math.cos(omega * t))
