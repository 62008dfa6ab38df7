"""Bilateral controllers (``controller.law``): one file per law, registered here by name.

Built-in laws are written in the kernel form (telesurg.kernel), so both
engines run them; their numbers in the native dispatch are their ``CODE``.
Each runs on any arm, over its side's port (telesurg.control.base). A user's
own law is ``controller.law = "package.module:ClassName"`` (python engine
only): see docs/tutorials/own-law.md.
"""

from __future__ import annotations

from telesurg.control.base import Packed, SideContext
from telesurg.kernel import check_codes, discover, dispatch
from telesurg.layout import H_MESSAGE, SIDE_N, SIDE_OUT, SIDE_TAU

#: Every law file of this folder (one per law: NAME, CODE, Config, pack, message, torque, margin), by name.
LAWS = discover(__name__, __path__, ("message", "torque", "pack", "margin"), infrastructure=("base", "task"))
check_codes("controller.law", LAWS)

#: The laws that couple the arms' tips (MODELS.md 8) rather than their joints.
TASK_LAWS = frozenset(name for name, law in LAWS.items() if getattr(law, "TASK_SPACE", False))

__all__ = ["LAWS", "TASK_LAWS", "Packed", "SideContext", "law_message", "law_torque"]

# -- the native dispatch: a law's CODE to its kernels (a CODE with no law: NaN, so the run stops) ------
law_message = dispatch("law_message", LAWS, "message", "U, port", """
out = int(U[port + SIDE_OUT])
for j in range(int(U[H_MESSAGE])):
    U[out + j] = NAN
""", {"SIDE_OUT": SIDE_OUT, "H_MESSAGE": H_MESSAGE})
law_torque = dispatch("law_torque", LAWS, "torque", "U, port, xpos, xmat", """
tau = int(U[port + SIDE_TAU])
for j in range(int(U[port + SIDE_N])):
    U[tau + j] = NAN
""", {"SIDE_TAU": SIDE_TAU, "SIDE_N": SIDE_N})
