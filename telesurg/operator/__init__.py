"""The surgeon at the master (NOTES.md eq. 5; MODELS.md section 5), in kernel form.

::

    F_h = F*(t) - (K_h (x - x_home) + B_h x' + M_h x'')

an active intent F* minus a passive impedance about the tip's start x_home,
per axis of the master tip's task space: planar2's plane (horizontal,
vertical), or world x, y, z for an MJCF arm (relative to its mount). x'' is
the tip acceleration over the previous step, (x'(k) - x'(k-1)) / dt, zero at
k = 0. The intent (``operator.intent``) is one file per kind here:

- ``sinusoid`` (the paper's): F* = A sin(omega t) d;
- ``waypoints``: F* = K_h (x_d(t) - x_home), x_d a minimum-jerk path through
  ``operator.waypoints`` (Flash and Hogan 1985), so F_h = K_h (x_d - x) -
  B_h x' - M_h x'': a hand that tracks a planned path.

A direction or waypoint of two components on an MJCF arm is (horizontal x,
vertical z), as in planar2's plane; three components are world x, y, z.
"""

from __future__ import annotations

from telesurg.kernel import Packed, check_codes, discover, dispatch, kernel

#: Every intent file of this folder (NAME, CODE, pack, intent), by name.
INTENTS = discover(__name__, __path__, ("intent", "pack"))
check_codes("operator.intent", INTENTS)
NAN = float("nan")

#: intent_of(code, P, q, t, kh, dim, S, out): the registered intent whose CODE is code; NaN for none.
intent_of = dispatch("intent_of", INTENTS, "intent", "P, q, t, kh, dim, S, out", """
for i in range(dim):
    S[out + i] = NAN
""")

# Parameters: then the intent's, from INTENT_PARAMS
STIFFNESS, DAMPING, MASS_OVER_DT, INTENT, DIM = 0, 1, 2, 3, 4
INTENT_PARAMS = 5
# State: STARTED, the home x_home (3), the last velocity (3), scratch for the intent (3)
STARTED, HOME, LAST_V, FORCE = 0, 1, 4, 7
STATE = 10
HOME_X, HOME_Y = HOME, HOME + 1  # planar2's plane coordinates


def spatial(values, dim: int) -> list[float]:
    """A direction or offset of 2 components (horizontal, vertical) in a task space of ``dim``."""
    values = list(values)
    if dim == 3 and len(values) == 2:
        return [values[0], 0.0, values[1]]
    return values


def pack(operator, timestep: float, dim: int = 2) -> Packed:
    """The operator's parameters and initial state, from the ``[operator]`` table.

    Parameters [K_h (N/m), B_h (N s/m), M_h / dt (kg/s), the intent's CODE, dim, the intent's own
    (its ``pack``)]; state: STATE zeros (the home x_home and the last velocity are taken at step 0).
    ``timestep`` is dt (s) and ``dim`` the master tip's task dimension (2 or 3).
    """
    intent = INTENTS[operator.intent]
    params = [operator.stiffness, operator.damping, operator.mass / timestep, float(intent.CODE), float(dim),
              *intent.pack(operator, dim)]
    return Packed(params, [0.0] * STATE)


@kernel
def intent_force(P, p, t, kh, S, out):
    """F*(t) into S[out:out+dim] (N)."""
    intent_of(int(P[p + INTENT]), P, p + INTENT_PARAMS, t, kh, int(P[p + DIM]), S, out)


@kernel
def impedance_force(P, p, S, s, X, x, V, v, A, a, F, f):
    """F_h(k) = F* - (K_h (x - x_home) + B_h x' + M_h x'') (N) into F[f:f+dim], for the tip X[x:], its
    velocity V[v:] and an intent F* = A[a:]; advances to k + 1.

    The one place the operator's impedance is written: the built-in intents (:func:`operator_force`)
    and a person's commands (telesurg.teleop) both end here.
    """
    dim = int(P[p + DIM])
    if S[s + STARTED] == 0.0:
        S[s + STARTED] = 1.0
        for i in range(dim):
            S[s + HOME + i] = X[x + i]
            S[s + LAST_V + i] = V[v + i]
    kh, bh, mh_dt = P[p + STIFFNESS], P[p + DAMPING], P[p + MASS_OVER_DT]
    for i in range(dim):
        vi = V[v + i]
        F[f + i] = A[a + i] - (kh * (X[x + i] - S[s + HOME + i]) + bh * vi + mh_dt * (vi - S[s + LAST_V + i]))
        S[s + LAST_V + i] = vi


@kernel
def operator_force(P, p, S, s, t, X, x, V, v, F, f):
    """F_h(k) (N) into F[f:f+dim] at the master tip X[x:], velocity V[v:], the intent the scenario's."""
    intent_force(P, p, t, P[p + STIFFNESS], S, s + FORCE)
    impedance_force(P, p, S, s, X, x, V, v, S, s + FORCE, F, f)
