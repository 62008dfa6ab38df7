"""Every public name of telesurg has a numpydoc docstring, and the user-facing API documents its signature.

The Sphinx site documents every public module with autosummary and numpydoc; these tests keep the
docstrings it renders present and parseable.

What "public" means here (the same rule the site follows):

- a **public module** is a module under ``telesurg/`` (found as :func:`pkgutil.walk_packages` finds them,
  and also inside namespace packages, folders without an ``__init__.py`` such as telesurg/engine, which
  walk_packages skips) none of whose dotted components starts with an underscore; ``telesurg`` itself
  (its ``__init__.py``) is one;
- its **public names** are the module itself, every class and function *defined* in it (its
  ``__module__`` is the module: names imported into it are not its own; and its ``__qualname__`` is
  the name it is bound to: not an alias, nor a class a function builds at run time) whose name has
  no leading underscore, and every method, property, static or class method defined in such a class's own body
  (``vars(cls)``, not inherited) whose name has no leading underscore. A numba dispatcher counts as
  the Python function it wraps (``py_func`` / ``__wrapped__``); a dataclass or NamedTuple whose only
  docstring is the one Python generates (``Name(field, ...)``) has none.

The tests:

1. every public name has a docstring (one assertion listing every one that lacks it);
2. the user-facing API (:data:`USER_FACING`) passes ``numpydoc.validate`` on GL08 (no docstring),
   PR01 (a parameter not documented), PR02 (a documented parameter that does not exist) and RT01
   (no Returns section);
3. every public docstring parses with ``numpydoc.docscrape`` without an error or a warning.

The names in :data:`NOT_YET_CHECKED` (none today) are skipped by all three.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import warnings
from collections.abc import Iterator
from functools import cache, cached_property
from pathlib import Path

import pytest

numpydoc = pytest.importorskip("numpydoc")
from numpydoc import docscrape, validate  # noqa: E402

import telesurg  # noqa: E402

#: Public names not checked yet: none. (The set stays, so a name can be exempted with its reason beside it.)
NOT_YET_CHECKED: frozenset[str] = frozenset()

#: The user-facing API: numpydoc.validate must find each one's parameters and returns documented.
USER_FACING: tuple[str, ...] = (
    # telesurg.api: what a notebook calls
    "telesurg.api.run",
    "telesurg.api.run_many",
    "telesurg.api.sweep",
    "telesurg.api.make_scenario",
    "telesurg.api.summaries_table",
    "telesurg.api.Result",
    "telesurg.api.Result.status",
    # telesurg.arms: the arm files and one arm as arrays
    "telesurg.arms.models_dir",
    "telesurg.arms.shipped",
    "telesurg.arms.arm_path",
    "telesurg.arms.is_shipped",
    "telesurg.arms.load",
    "telesurg.arms.arm.Arm",
    "telesurg.arms.arm.Arm.n",
    "telesurg.arms.arm.Arm.joint_names",
    "telesurg.arms.arm.Arm.joint_ranges",
    "telesurg.arms.arm.Arm.torque_limits",
    "telesurg.arms.arm.Arm.home",
    "telesurg.arms.arm.Arm.bodies",
    "telesurg.arms.arm.Arm.theta",
    "telesurg.arms.arm.Arm.mass_matrix",
    "telesurg.arms.arm.Arm.bias",
    "telesurg.arms.arm.Arm.inverse_dynamics",
    "telesurg.arms.arm.Arm.regressor",
    "telesurg.arms.arm.Arm.gravity_torque",
    "telesurg.arms.arm.Arm.tip_pose",
    "telesurg.arms.arm.Arm.tip_jacobian",
    "telesurg.arms.arm.Arm.rcm",
    # telesurg.runner: a run as the CLI makes it
    "telesurg.runner.simulate",
    "telesurg.runner.RunResult",
    "telesurg.runner.RunResult.sim_time",
    "telesurg.runner.RunResult.summary",
    # telesurg.sweep.spec: a sweep spec loaded and expanded
    "telesurg.sweep.spec.load_sweep",
    "telesurg.sweep.spec.resolve_base",
    "telesurg.sweep.spec.shipped_specs",
    "telesurg.sweep.spec.spec_path",
    "telesurg.sweep.spec.Axis",
    "telesurg.sweep.spec.Axis.assignments",
    "telesurg.sweep.spec.Run",
    "telesurg.sweep.spec.Sweep",
    "telesurg.sweep.spec.Sweep.grid",
    "telesurg.sweep.spec.Sweep.random_axes",
    "telesurg.sweep.spec.Sweep.grid_shape",
    "telesurg.sweep.spec.Sweep.total",
    "telesurg.sweep.spec.Sweep.runs",
    "telesurg.sweep.spec.Sweep.place",
    "telesurg.sweep.spec.Sweep.seed",
    "telesurg.sweep.spec.Sweep.values",
    "telesurg.sweep.spec.Sweep.assigned",
    "telesurg.sweep.spec.Sweep.scenario",
    "telesurg.sweep.spec.Sweep.columns",
    "telesurg.sweep.spec.Sweep.fingerprint",
    "telesurg.sweep.spec.Sweep.describe",
    # telesurg.kernel: a model family's registry and its native dispatch
    "telesurg.kernel.discover",
    "telesurg.kernel.dispatch",
    # what a user's own component is given
    "telesurg.engine.python.ComponentContext",
    "telesurg.control.base.SideContext",
    "telesurg.control.base.SideContext.joint_index",
    "telesurg.control.base.SideContext.g_over_l1",
    "telesurg.control.base.SideContext.planar",
    # telesurg.library: a scenario by name
    "telesurg.library.resolve",
)

#: The numpydoc.validate codes the user-facing API must pass.
CODES = ("GL08", "PR01", "PR02", "RT01")


def _private(dotted: str) -> bool:
    return any(part.startswith("_") for part in dotted.split("."))


def _skipped(dotted: str) -> bool:
    return dotted in NOT_YET_CHECKED


def _unwrap(obj):
    """The Python function behind a numba dispatcher (or any wrapper), else ``obj``."""
    for attribute in ("py_func", "__wrapped__"):
        inner = getattr(obj, attribute, None)
        if inner is not None and callable(inner):
            return _unwrap(inner)
    return obj


def _own_doc(obj) -> str | None:
    """``obj``'s own docstring (not inherited, not the one a dataclass or NamedTuple makes up)."""
    if isinstance(obj, property):  # its own doc= or its getter's
        doc = obj.__doc__
        return doc if isinstance(doc, str) and doc.strip() else None
    if isinstance(obj, cached_property):
        obj = obj.func
    elif isinstance(obj, staticmethod | classmethod):
        obj = obj.__func__
    obj = _unwrap(obj)
    doc = obj.__dict__.get("__doc__") if inspect.isclass(obj) else getattr(obj, "__doc__", None)
    if not isinstance(doc, str) or not doc.strip():
        return None
    if inspect.isclass(obj) and (dataclasses.is_dataclass(obj) or hasattr(obj, "_fields")):
        made_up = doc.startswith(obj.__name__ + "(") and doc.rstrip().endswith(")") and "\n" not in doc.strip()
        if made_up:
            return None
    return doc


def _method_like(value) -> bool:
    value = value.__func__ if isinstance(value, staticmethod | classmethod) else value
    return (isinstance(value, property | cached_property) or inspect.isfunction(_unwrap(value)))


def _module_names(path, prefix: str) -> Iterator[str]:
    """pkgutil.walk_packages's names under ``path``, and those of namespace packages (a folder of modules
    without an ``__init__.py``, such as telesurg/engine), which walk_packages does not enter."""
    for info in pkgutil.iter_modules(path, prefix):
        if _private(info.name):
            continue
        yield info.name
        if info.ispkg:
            yield from _module_names(importlib.import_module(info.name).__path__, info.name + ".")
    for folder in path:
        for entry in sorted(Path(folder).iterdir()):
            namespace = entry.is_dir() and entry.name.isidentifier() and not (entry / "__init__.py").exists()
            if namespace and not entry.name.startswith("_") and any(entry.glob("*.py")):
                yield from _module_names([str(entry)], f"{prefix}{entry.name}.")


def _modules() -> list:
    names = ["telesurg", *sorted(set(_module_names(telesurg.__path__, "telesurg.")))]
    return [importlib.import_module(name) for name in names]


@cache
def public_names() -> dict[str, object]:
    """Every public name (dotted) and its object: the module, its classes and functions, their methods."""
    found: dict[str, object] = {}
    for module in _modules():
        found[module.__name__] = module
        for name, value in vars(module).items():
            if name.startswith("_"):
                continue
            obj = _unwrap(value)
            if not (inspect.isclass(obj) or inspect.isfunction(obj)):
                continue
            if getattr(obj, "__module__", None) != module.__name__:
                continue
            if getattr(obj, "__qualname__", name) != name:  # an alias, or a class a function made at run time
                continue  # (telesurg.engine.native.TelesurgLocator, once the native engine has loaded)
            dotted = f"{module.__name__}.{name}"
            found[dotted] = value
            if inspect.isclass(obj):
                for member, attribute in vars(obj).items():
                    if not member.startswith("_") and _method_like(attribute):
                        found[f"{dotted}.{member}"] = attribute
    return found


def _checked() -> dict[str, object]:
    return {name: obj for name, obj in public_names().items() if not _skipped(name)}


def test_every_public_name_has_a_docstring():
    missing = sorted(name for name, obj in _checked().items() if _own_doc(obj) is None)
    assert not missing, f"{len(missing)} public names have no docstring:\n  " + "\n  ".join(missing)


def test_the_walk_finds_the_api():
    names = public_names()
    assert len(names) > 500, len(names)
    assert set(USER_FACING) <= set(names), sorted(set(USER_FACING) - set(names))


@pytest.mark.parametrize("name", USER_FACING)
def test_user_facing_api_validates(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numpydoc's own about what it cannot inspect
        report = validate.validate(name)
    errors = [f"{code}: {message}" for code, message in report["errors"] if code in CODES]
    assert not errors, f"{name}:\n  " + "\n  ".join(errors)


def _parse(obj) -> None:
    if inspect.ismodule(obj) or isinstance(obj, property | cached_property | staticmethod | classmethod):
        docscrape.NumpyDocString(inspect.cleandoc(_own_doc(obj)))
        return
    obj = _unwrap(obj)
    if inspect.isclass(obj):
        docscrape.ClassDoc(obj, doc=inspect.cleandoc(_own_doc(obj)), config={"show_class_members": False})
    else:
        docscrape.FunctionDoc(obj, doc=inspect.cleandoc(_own_doc(obj)))


def test_every_docstring_parses_without_a_warning():
    failures = []
    for name, obj in _checked().items():
        if _own_doc(obj) is None:
            continue  # the first test lists these
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            try:
                _parse(obj)
            except Exception as error:  # noqa: BLE001 - a parse error or a warning turned into one
                failures.append(f"{name}: {type(error).__name__}: {error}")
    assert not failures, f"{len(failures)} docstrings do not parse cleanly:\n  " + "\n  ".join(failures)
