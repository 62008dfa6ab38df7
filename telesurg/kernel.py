"""The one form every built-in model is written in, so that both engines run the same source.

A *kernel* is a plain Python function over scalars and flat float64 buffers,
decorated with :func:`kernel` (numba's ``register_jitable``):

- the **python engine** calls it as ordinary Python, with Python lists as the
  buffers (list indexing is the fastest element access CPython has);
- the **native engine** compiles it, inlined, into one numba ``@cfunc`` that
  MuJoCo calls as ``mjcb_control``, with the buffers being slices of
  ``MjData.userdata``.

Both evaluate the same IEEE operations in the same order and call the same
libm, so the two engines agree bit for bit (tested in tests/test_engines.py).

Rules for a kernel (what numba's nopython mode and list indexing both accept):

- arguments are floats, ints, and buffers addressed as ``(buf, offset)`` pairs:
  read ``P[p + i]``, write ``S[s + i] = ...``; never slice a buffer (a list
  slice is a copy, so writes to it would be lost in the python engine);
- parameters (``P``) are never written; state (``S``) is what the kernel
  advances, once per physics step;
- return a float or a tuple of floats; use ``math`` functions, not NumPy;
- write ``x * x``, not ``x ** 2`` (numba strength-reduces integer powers);
- call other kernels freely; no Python objects, no exceptions, no globals
  other than constants and other kernels.

A model module (one file per model, one folder per family) supplies its
kernels, a frozen config dataclass, and a ``pack`` function that turns the
config into its parameter list and initial state list. The family's
``__init__`` registers it by name; see README "Writing a native model".
"""

from __future__ import annotations

from typing import NamedTuple

from numba.extending import register_jitable


class Packed(NamedTuple):
    """A model's parameters and initial state, as the kernel reads them (``P``, ``S``)."""

    params: list[float]
    state: list[float]


def check_codes(family: str, registry: dict) -> None:
    """Refuse, on import, a registry where two models share a ``CODE``: the native dispatch would
    silently run one in place of the other."""
    owners: dict[int, str] = {}
    for name, module in registry.items():
        code = getattr(module, "CODE", None)
        if not isinstance(code, int) or isinstance(code, bool):
            raise RuntimeError(f"{family} {name!r}: its module needs an integer CODE for the native dispatch")
        if code in owners:
            raise RuntimeError(f"{family} {name!r}: CODE = {code} is already {owners[code]!r}'s; give each "
                               "model its own CODE (and a branch for it in the family's dispatch)")
        owners[code] = name


kernel = register_jitable(error_model="numpy")
"""Mark a function as a kernel: plain Python when called from Python, compiled inline when called
from a native kernel. Natively a division by zero gives inf or nan instead of raising (numba's
"numpy" error model: no check on every division); validated inputs never divide by zero."""
