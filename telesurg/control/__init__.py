"""Bilateral controllers (``controller.law``): one file per law, registered here by name.

Built-in laws are written in the kernel form (telesurg.kernel), so both
engines run them; their numbers in the native dispatch are their ``CODE``.
A user's own law is ``controller.law = "package.module:ClassName"`` (python
engine only): see README "A component of your own".
"""

from __future__ import annotations

from telesurg.control import adaptive, passive_pd, pd, wave
from telesurg.control.base import KernelLaw, Packed, SideContext, side_context

LAWS = {m.NAME: m for m in (adaptive, pd, passive_pd, wave)}

__all__ = ["LAWS", "KernelLaw", "Packed", "SideContext", "side_context"]


# -- the native dispatch: a law's CODE to its kernels -------------------------------------------
from telesurg.kernel import kernel  # noqa: E402


@kernel
def law_message(code, P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3):
    if code == adaptive.CODE:
        return adaptive.message(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)
    if code == pd.CODE:
        return pd.message(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)
    if code == passive_pd.CODE:
        return passive_pd.message(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)
    return wave.message(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)


@kernel
def law_torque(code, P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3):
    if code == adaptive.CODE:
        return adaptive.torque(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)
    if code == pd.CODE:
        return pd.torque(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)
    if code == passive_pd.CODE:
        return passive_pd.torque(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)
    return wave.torque(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3)
