"""Heart motion and the tissue's active force (``tissue.motion``, MODELS.md section 4).

A motion kernel ``motion(P, p, t) -> (a, w_s, w_s')`` gives, at time t, the
active force a(t) (N), the unilateral surface's displacement w_s(t) (m) and
its analytic derivative (m/s). One file per motion, registered here.
"""

from __future__ import annotations

from telesurg.kernel import check_codes, kernel
from telesurg.motion import cardiac, sinusoid

MOTIONS = {m.NAME: m for m in (sinusoid, cardiac)}
check_codes("tissue.motion", MOTIONS)
NAN = float("nan")


@kernel
def motion(code, P, p, t):
    if code == sinusoid.CODE:
        return sinusoid.motion(P, p, t)
    if code == cardiac.CODE:
        return cardiac.motion(P, p, t)
    return NAN, NAN, NAN  # a CODE with no branch here: non-finite, so the run stops
