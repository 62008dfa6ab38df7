"""Contact between the slave tip and the tissue (MODELS.md section 3), in kernel form.

- ``attached`` (the paper's): per Cartesian axis, delta is the tip's
  displacement from its position at t = 0 and delta' its velocity; always in
  contact; F_e = (F_x, F_y).
- ``unilateral``: the surface y_s(t) = y_tip(0) + surface_offset + w_s(t)
  moves with the motion's surface waveform; the penetration p = y_s(t_k) -
  y_tip(k) and p' = y_s'(t_k) - y_tip'(k) drive the model along the normal
  only while p > 0, and the applied force is max(F, 0) (the tissue never
  pulls): F_e = (0, -max(F, 0)), the tip pushing the tissue down. Out of
  contact nothing is applied, the active force is not applied, and the model
  is driven with delta = delta' = a = 0 (a stateful model relaxes; the
  fractional history records 0).

F_e is the force the tip applies to the tissue; the slave feels -F_e.
"""

from __future__ import annotations

from telesurg.kernel import kernel
from telesurg.tissue import elastic, fractional, hunt_crossley, kelvin_boltzmann, kelvin_voigt, maxwell

NAN = float("nan")

ATTACHED, UNILATERAL = 0, 1

# Parameters: then the model's own, from MODEL_PARAMS
MODE, OFFSET, MODEL, AXIS = 0, 1, 2, 3
MODEL_PARAMS = 4
# State: then one axis of model state (attached: two, x then y)
STARTED, ORIGIN_X, ORIGIN_Y, TIP0, IN_CONTACT, PENETRATION, REST, HEIGHT = range(8)
AXES = 8


@kernel
def model_force(code, P, p, S, s, delta, rate, a):
    """Dispatch on the model's CODE (the registry's numbers)."""
    if code == kelvin_boltzmann.CODE:
        return kelvin_boltzmann.force(P, p, S, s, delta, rate, a)
    if code == elastic.CODE:
        return elastic.force(P, p, S, s, delta, rate, a)
    if code == kelvin_voigt.CODE:
        return kelvin_voigt.force(P, p, S, s, delta, rate, a)
    if code == maxwell.CODE:
        return maxwell.force(P, p, S, s, delta, rate, a)
    if code == hunt_crossley.CODE:
        return hunt_crossley.force(P, p, S, s, delta, rate, a)
    if code == fractional.CODE:
        return fractional.force(P, p, S, s, delta, rate, a)
    return NAN  # a CODE with no branch here: non-finite, so the run stops, never runs another model


@kernel
def tissue_force(P, p, S, s, x, y, vx, vy, a, surface, surface_rate):
    """F_e(k) = (F_x, F_y) (N) for the slave tip at (x, y), (vx, vy); advances the model.

    ``surface`` and ``surface_rate`` are the motion's surface displacement w_s(t_k)
    and its derivative (the physics uses them in unilateral contact only). Also
    records the penetration, whether the tip is in contact, and the drawn tissue
    height HEIGHT, which the tissue body is servoed to (the 3D scene and video
    show it; nothing physical reads it): unilateral, the surface height;
    attached, the tip height plus w_s(t_k), so the tissue body beats with the
    motion's waveform (the same w(t) as a(t) for ``cardiac`` and the paper's
    sinusoid) around the tip it stays attached to.
    """
    if S[s + STARTED] == 0.0:
        S[s + STARTED] = 1.0
        S[s + ORIGIN_X] = x
        S[s + ORIGIN_Y] = y
        S[s + TIP0] = y
        # The tissue body's rest: its surface where build_plant placed it (offset only when unilateral).
        S[s + REST] = y + P[p + OFFSET] if P[p + MODE] != 0.0 else y
    code = int(P[p + MODEL])
    m = p + MODEL_PARAMS
    axis = int(P[p + AXIS])
    if P[p + MODE] == 0.0:
        fx = model_force(code, P, m, S, s + AXES, x - S[s + ORIGIN_X], vx, a)
        fy = model_force(code, P, m, S, s + AXES + axis, y - S[s + ORIGIN_Y], vy, a)
        S[s + HEIGHT] = y + surface
        return fx, fy
    height = S[s + TIP0] + P[p + OFFSET] + surface
    S[s + HEIGHT] = height
    penetration = height - y
    S[s + PENETRATION] = penetration
    if penetration > 0.0:
        S[s + IN_CONTACT] = 1.0
        f = model_force(code, P, m, S, s + AXES, penetration, surface_rate - vy, a)
        normal = f if not f <= 0.0 else 0.0  # the tissue never pulls; a NaN (no dispatch branch) stays
        return 0.0, -normal
    S[s + IN_CONTACT] = 0.0
    idle = model_force(code, P, m, S, s + AXES, 0.0, 0.0, 0.0)
    normal = 0.0 if idle == idle else idle  # nothing applied out of contact, but a NaN still stops the run
    return 0.0, -normal
