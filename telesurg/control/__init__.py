"""Bilateral controllers (``controller.law``): one file per law, registered here by name.

Built-in laws are written in the kernel form (telesurg.kernel), so both
engines run them; their numbers in the native dispatch are their ``CODE``.
A user's own law is ``controller.law = "package.module:ClassName"`` (python
engine only): see README "A component of your own".
"""

from __future__ import annotations

from telesurg.control import adaptive, passive_pd, pd, wave
from telesurg.control.base import KernelLaw, Packed, SideContext, side_context
from telesurg.kernel import check_codes

LAWS = {m.NAME: m for m in (adaptive, pd, passive_pd, wave)}
check_codes("controller.law", LAWS)

__all__ = ["LAWS", "KernelLaw", "Packed", "SideContext", "side_context"]


# -- the native dispatch: a law's CODE to its kernels -------------------------------------------
from telesurg.kernel import kernel  # noqa: E402

NAN = float("nan")


@kernel
def law_message(code, P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3):
    if code == adaptive.CODE:
        return adaptive.message(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)
    if code == pd.CODE:
        return pd.message(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)
    if code == passive_pd.CODE:
        return passive_pd.message(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)
    if code == wave.CODE:
        return wave.message(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)
    return NAN, NAN, NAN, NAN  # a CODE with no branch here: non-finite, so the run stops, never runs another law


@kernel
def law_torque(code, P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3):
    if code == adaptive.CODE:
        return adaptive.torque(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)
    if code == pd.CODE:
        return pd.torque(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)
    if code == passive_pd.CODE:
        return passive_pd.torque(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)
    if code == wave.CODE:
        return wave.torque(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)
    return NAN, NAN
