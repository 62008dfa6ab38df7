"""The surgeon at the master (NOTES.md eq. 5; MODELS.md section 5), in kernel form.

    F_h = F*(t) - (K_h (x - x_home) + B_h x' + M_h x'')

an active intent F* minus a passive impedance about the tip's start x_home.
x'' is the tip acceleration over the previous step, (x'(k) - x'(k-1)) / dt,
zero at k = 0. The intent (``operator.intent``) is one file per kind here:

- ``sinusoid`` (the paper's): F* = A sin(omega t) d;
- ``waypoints``: F* = K_h (x_d(t) - x_home), x_d a minimum-jerk path through
  ``operator.waypoints`` (Flash and Hogan 1985), so F_h = K_h (x_d - x) -
  B_h x' - M_h x'': a hand that tracks a planned path.
"""

from __future__ import annotations

from telesurg.kernel import Packed, check_codes, kernel
from telesurg.operator import sinusoid, waypoints

INTENTS = {m.NAME: m for m in (sinusoid, waypoints)}
check_codes("operator.intent", INTENTS)
NAN = float("nan")

# Parameters: then the intent's, from INTENT_PARAMS
STIFFNESS, DAMPING, MASS_OVER_DT, INTENT = 0, 1, 2, 3
INTENT_PARAMS = 4
# State
STARTED, HOME_X, HOME_Y, LAST_VX, LAST_VY = range(5)
STATE = 5


def pack(operator, timestep: float) -> Packed:
    intent = INTENTS[operator.intent]
    params = [operator.stiffness, operator.damping, operator.mass / timestep, float(intent.CODE),
              *intent.pack(operator)]
    return Packed(params, [0.0] * STATE)


@kernel
def intent_force(P, p, t, kh):
    if P[p + INTENT] == sinusoid.CODE:
        return sinusoid.intent(P, p + INTENT_PARAMS, t, kh)
    if P[p + INTENT] == waypoints.CODE:
        return waypoints.intent(P, p + INTENT_PARAMS, t, kh)
    return NAN, NAN  # a CODE with no branch here: non-finite, so the run stops


@kernel
def impedance_force(P, p, S, s, x, y, vx, vy, ix, iy):
    """F_h(k) = F* - (K_h (x - x_home) + B_h x' + M_h x'') (N) for an intent F* = (ix, iy); advances to k + 1.

    The one place the operator's impedance is written: the built-in intents
    (:func:`operator_force`) and a person's commands (telesurg.teleop) both end here.
    """
    if S[s + STARTED] == 0.0:
        S[s + STARTED] = 1.0
        S[s + HOME_X] = x
        S[s + HOME_Y] = y
        S[s + LAST_VX] = vx
        S[s + LAST_VY] = vy
    kh, bh, mh_dt = P[p + STIFFNESS], P[p + DAMPING], P[p + MASS_OVER_DT]
    fx = ix - (kh * (x - S[s + HOME_X]) + bh * vx + mh_dt * (vx - S[s + LAST_VX]))
    fy = iy - (kh * (y - S[s + HOME_Y]) + bh * vy + mh_dt * (vy - S[s + LAST_VY]))
    S[s + LAST_VX] = vx
    S[s + LAST_VY] = vy
    return fx, fy


@kernel
def operator_force(P, p, S, s, t, x, y, vx, vy):
    """F_h(k) (N) at the master tip (x, y), (vx, vy), the intent the scenario's; advances to k + 1."""
    ix, iy = intent_force(P, p, t, P[p + STIFFNESS])
    return impedance_force(P, p, S, s, x, y, vx, vy, ix, iy)
