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
``__init__`` registers it by name; see docs/tutorials/own-law.md.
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


def discover(package: str, path, required: tuple[str, ...], infrastructure: tuple[str, ...] = ()) -> dict:
    """A family's registry: every module of ``package`` (its folder ``path``) defining ``NAME``, ``CODE``
    and the ``required`` names, by NAME (sorted by CODE); ``infrastructure`` names the family's own
    modules that are not models. A new model is one file in its family's folder.

    Parameters
    ----------
    package : str
        The family's package, dotted (``"telesurg.tissue"``).
    path : list of str
        Its folder, as its ``__path__``.
    required : tuple of str
        The names a model module must define besides ``NAME`` and ``CODE`` (``"pack"``,
        ``"force"``, ...); a module lacking one is not a model.
    infrastructure : tuple of str, optional
        The family's own modules that are not models (skipped, as are modules starting with ``_``).

    Returns
    -------
    dict of str to module
        Each model's NAME and its module, in the order of their CODEs.
    """
    import importlib
    import pkgutil

    found = {}
    for info in sorted(pkgutil.iter_modules(path), key=lambda i: i.name):
        if info.name in infrastructure or info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{package}.{info.name}")
        if all(hasattr(module, name) for name in ("NAME", "CODE", *required)):
            found[module.NAME] = module
    return dict(sorted(found.items(), key=lambda item: item[1].CODE))


def dispatch(name: str, registry: dict, function: str, arguments: str, fallback: str,
             constants: dict | None = None):
    """A kernel ``name(code, arguments)`` calling ``module.function(arguments)`` of the registry's model whose
    CODE is ``code``, else running ``fallback`` (source, which may use ``constants``; it makes the result
    non-finite so the run stops, never runs another model).

    Written out as an if-chain on each model's CODE and compiled like any kernel: numba inlines the
    branches into the native callback, and the python engine runs the same function.

    Parameters
    ----------
    name : str
        The generated function's name.
    registry : dict of str to module
        The family's models (:func:`discover`), each with an integer ``CODE``.
    function : str
        The kernel each model module defines and the dispatch calls (``"force"``).
    arguments : str
        Its parameter list as source, after ``code`` (``"P, p, S, s, delta, rate, a"``).
    fallback : str
        Source of the body run for an unknown code (indented under the if-chain); it may use
        ``NAN`` and ``constants``.
    constants : dict, optional
        Further names the fallback may use.

    Returns
    -------
    function
        The generated dispatch, decorated with :func:`kernel`.
    """
    lines = [f"def {name}(code, {arguments}):"]
    namespace: dict = {"NAN": float("nan"), **(constants or {})}
    for i, module in enumerate(registry.values()):
        alias = f"_model{i}"
        namespace[alias] = module
        lines += [f"    {'if' if i == 0 else 'elif'} code == {int(module.CODE)}:",
                  f"        return {alias}.{function}({arguments})"]
    lines += ["    " + line for line in fallback.strip().splitlines()]
    exec("\n".join(lines), namespace)  # noqa: S102 - the registry's own names, generated above
    generated = namespace[name]
    generated.__doc__ = f"Dispatch on a {function} model's CODE (generated from its family's registry)."
    return kernel(generated)
