"""Heartbeat plus respiration (MODELS.md section 4).

::

    w(t) = sum_h c_h sin(h 2 pi f_c t + phi_h) + sum_h r_h sin(h 2 pi f_r t + psi_h),  h = 1, 2, ...
    a(t) = active_amplitude w(t),   w_s(t) = surface_amplitude w(t),   w_s' from w' analytically

Defaults: heart rate 1.2 Hz and respiration 0.25 Hz (human 1-1.7 Hz and
0.2-0.33 Hz; porcine ~1.5 and ~0.3 Hz, Hoff 2004); harmonic weights
[1.0, 0.5, 0.25, 0.12, 0.06] and [1.2, 0.25]; respiratory heart displacement
4.9 +- 1.9 mm (Shechter 2004). active_omega and surface_omega are not used.
"""

from __future__ import annotations

import math

from telesurg.kernel import kernel

NAME = "cardiac"
CODE = 1

ACTIVE_AMPLITUDE, SURFACE_AMPLITUDE, HEART_RATE, RESPIRATION_RATE, N_CARDIAC, N_RESPIRATION = range(6)
SERIES = 6  # then c (N_CARDIAC), phi (N_CARDIAC), r (N_RESPIRATION), psi (N_RESPIRATION)


def pack(tissue) -> list[float]:
    """The motion's parameters from the ``[tissue]`` table (MODELS.md section 4, ``cardiac``).

    [A_a (N), A_s (m), f_c, f_r (Hz), the counts of c and r, c, phi (rad), r, psi (rad)], the
    phases zeros when not given.
    """
    c, r = tissue.cardiac_harmonics, tissue.respiration_harmonics
    phi = tissue.cardiac_phases or (0.0,) * len(c)
    psi = tissue.respiration_phases or (0.0,) * len(r)
    return [tissue.active_amplitude, tissue.surface_amplitude, tissue.heart_rate, tissue.respiration_rate,
            float(len(c)), float(len(r)), *c, *phi, *r, *psi]


@kernel
def series(P, weights, phases, n, frequency, t):
    """(sum_h w_h sin(h 2 pi f t + phase_h), its time derivative)."""
    value = 0.0
    rate = 0.0
    for i in range(n):
        h = i + 1.0
        omega = h * 2.0 * math.pi * frequency
        angle = omega * t + P[phases + i]
        value += P[weights + i] * math.sin(angle)
        rate += P[weights + i] * omega * math.cos(angle)
    return value, rate


@kernel
def waveform(P, p, t):
    """(w(t), w'(t))."""
    nc, nr = int(P[p + N_CARDIAC]), int(P[p + N_RESPIRATION])
    c = p + SERIES
    r = c + 2 * nc
    w1, d1 = series(P, c, c + nc, nc, P[p + HEART_RATE], t)
    w2, d2 = series(P, r, r + nr, nr, P[p + RESPIRATION_RATE], t)
    return w1 + w2, d1 + d2


@kernel
def motion(P, p, t):
    """(a(t) (N), w_s(t) (m), w_s'(t) (m/s)) at time t (s): heartbeat plus respiration.

    a = A_a w(t), w_s = A_s w(t), w_s' = A_s w'(t) with w(t) the two harmonic series of
    :func:`waveform` (MODELS.md section 4, ``cardiac``).
    """
    w, rate = waveform(P, p, t)
    amplitude = P[p + SURFACE_AMPLITUDE]
    return P[p + ACTIVE_AMPLITUDE] * w, amplitude * w, amplitude * rate
