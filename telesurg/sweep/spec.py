"""A sweep spec (TOML), expanded into validated scenarios before anything runs.

    base = "paper"          # a named scenario, or a scenario file (relative to this spec)
    repeats = 5             # channel.seed = 0..repeats-1 for every point (random channels)
    logs = "failed"         # "none" (summaries only), "failed" or "all"

    [set]                   # overrides on base, as --set
    simulation.duration = 20.0

    [grid]                  # cartesian product, the last axis varying fastest
    channel.forward_delay = [0.0, 0.5, 1.0]
    controller.coupling_gain = [1.0, 3.0, 10.0]
    stiffness = { keys = ["tissue.stiffness", "tissue.elastic.stiffness"], values = [50.0, 100.0] }

    [random]                # n points drawn with numpy's default_rng(seed), crossed with the grid
    n = 100
    seed = 0
    controller.leakage = { uniform = [0.0, 0.5] }
    controller.adaptation_gain = { loguniform = [0.01, 1.0] }
    controller.law = { choice = ["adaptive", "pd"] }

An axis is a scenario key (``section.key`` or ``section.table.key``), a
named table ``{keys = [...], values = [...]}`` that sets several keys to each
value together, or a named table of cases, each setting its own keys (its
value in the results is the case's name)::

    network = { cases = { lan = { "channel.preset" = "lan" },
                          "1 s" = { "channel.preset" = "none", "channel.forward_delay" = 1.0 } } }

Runs = grid points x random points x repeats, in that order.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from telesurg.config import ConfigError, shown
from telesurg.network.config import refill_preset
from telesurg.provenance import scenario_hash
from telesurg.scenario import Scenario, read_scenario_file, scenario_from_dict, with_overrides

Logs = Literal["none", "failed", "all"]
DISTRIBUTIONS = ("uniform", "loguniform", "choice")
TOP_KEYS = ("base", "repeats", "logs", "set", "grid", "random")
DEFAULT_MAX_RUNS = 100_000


class SweepError(ConfigError):
    """A bad sweep spec: one line naming the axis or key and what is allowed."""


@dataclass(frozen=True)
class Axis:
    name: str  # the column in the results table
    keys: tuple[str, ...]  # the scenario keys it sets
    values: tuple[Any, ...]  # grid: the values; random: drawn values per random point
    kind: Literal["grid", "random"]
    cases: Mapping[str, Mapping[str, Any]] | None = None  # a cases axis: each value's own keys

    def assignments(self, value: Any) -> list[tuple[str, Any]]:
        """The (key, value) pairs this axis sets for one of its values."""
        if self.cases is not None:
            return list(self.cases[value].items())
        return [(key, value) for key in self.keys]


@dataclass(frozen=True)
class Run:
    """One expanded run: its axis values, seed, scenario and the scenario's hash (its key)."""

    values: dict[str, Any]
    seed: int | None
    scenario: Scenario
    key: str  # sha256 of the resolved scenario (telesurg.provenance.scenario_hash)


@dataclass(frozen=True)
class Sweep:
    path: Path | None
    base: str
    logs: Logs
    repeats: int
    axes: tuple[Axis, ...]
    runs: tuple[Run, ...] = field(repr=False)

    @property
    def fingerprint(self) -> str:
        """What makes a results folder this sweep's: its runs' keys and its log policy."""
        h = hashlib.sha256(self.logs.encode())
        for run in self.runs:
            h.update(run.key.encode())
        return h.hexdigest()

    def describe(self) -> dict:
        return {"base": self.base, "logs": self.logs, "repeats": self.repeats, "fingerprint": self.fingerprint,
                "runs": len(self.runs),
                "axes": [{"name": a.name, "keys": list(a.keys), "kind": a.kind,
                          "values": list(a.values) if a.kind == "grid" else None} for a in self.axes]}


def _flatten(table: Mapping[str, Any], stop, prefix: str = "") -> list[tuple[str, Any]]:
    """(dotted key, leaf) pairs of a nested TOML table; ``stop(value)`` says a value is a leaf."""
    out = []
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and not stop(value):
            out += _flatten(value, stop, name + ".")
        else:
            out.append((name, value))
    return out


def _is_axis_table(value: Any) -> bool:
    return isinstance(value, Mapping) and ("keys" in value or "values" in value or "cases" in value)


def _is_distribution(value: Any) -> bool:
    return isinstance(value, Mapping) and any(k in value for k in DISTRIBUTIONS)


def resolve_base(base: str, spec_dir: Path) -> dict[str, Any]:
    """The base scenario's TOML data: a file (relative to the spec) or a named scenario."""
    from telesurg.library import resolve

    candidate = Path(base) if Path(base).is_absolute() else spec_dir / base
    if candidate.is_file():
        return read_scenario_file(candidate)
    try:
        return read_scenario_file(resolve(base))
    except ConfigError as exc:
        raise SweepError(f"base = {shown(base)}: {exc}") from None


def shipped_specs() -> list[str]:
    """The names of the sweep specs shipped in scenarios/sweeps/."""
    from telesurg.library import scenarios_dir

    return sorted(p.stem for p in (scenarios_dir() / "sweeps").glob("*.toml"))


def spec_path(name_or_path: str) -> Path:
    """A sweep spec file as given, else a shipped one by name (scenarios/sweeps/NAME.toml)."""
    from telesurg.library import scenarios_dir

    p = Path(name_or_path)
    if p.exists() or p.suffix == ".toml" or "/" in name_or_path:
        return p
    shipped = scenarios_dir() / "sweeps" / f"{name_or_path}.toml"
    return shipped if shipped.is_file() else p


def _grid_axes(grid: Any) -> list[Axis]:
    if not isinstance(grid, Mapping):
        raise SweepError(f"[grid]: expected a table of keys, got {shown(grid)}")
    axes = []
    for name, value in _flatten(grid, _is_axis_table):
        if isinstance(value, Mapping) and "cases" in value:
            axes.append(_cases_axis(name, value))
            continue
        if _is_axis_table(value):
            keys, values = value.get("keys"), value.get("values")
            if (not isinstance(keys, list) or not keys or not all(isinstance(k, str) for k in keys)
                    or set(value) - {"keys", "values"}):
                raise SweepError(f"grid.{name}: a linked axis is {{keys = [\"section.key\", ...], values = "
                                 "[...]}}")
        else:
            keys, values = [name], value
        if not isinstance(values, list) or not values:
            raise SweepError(f"grid.{name} = {shown(values)}: expected a non-empty list of values")
        axes.append(Axis(name, tuple(keys), tuple(values), "grid"))
    return axes


def _cases_axis(name: str, value: Mapping[str, Any]) -> Axis:
    """A grid axis of named cases, each a table of the keys it sets."""
    cases = value.get("cases")
    if (set(value) - {"cases"} or not isinstance(cases, Mapping) or not cases
            or not all(isinstance(case, Mapping) and case for case in cases.values())):
        raise SweepError(f"grid.{name}: a cases axis is {{cases = {{name = {{\"section.key\" = value, ...}}, ...}}}}")
    flat = {case: dict(_flatten(table, lambda v: False)) for case, table in cases.items()}
    keys = tuple(dict.fromkeys(key for table in flat.values() for key in table))
    return Axis(name, keys, tuple(flat), "grid", flat)


def _random_axes(random: Any) -> tuple[list[Axis], int]:
    if not isinstance(random, Mapping):
        raise SweepError(f"[random]: expected a table, got {shown(random)}")
    n, seed = random.get("n"), random.get("seed", 0)
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise SweepError(f"random.n = {shown(n)}: expected an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SweepError(f"random.seed = {shown(seed)}: expected an integer >= 0")
    rng = np.random.default_rng(seed)
    axes = []
    for name, spec in _flatten({k: v for k, v in random.items() if k not in ("n", "seed")}, _is_distribution):
        if not _is_distribution(spec) or len(spec) != 1:
            raise SweepError(f"random.{name} = {shown(spec)}: expected one of {{uniform = [a, b]}}, "
                             "{loguniform = [a, b]}, {choice = [...]}")
        (kind, args), = spec.items()
        if kind == "choice":
            if not isinstance(args, list) or not args:
                raise SweepError(f"random.{name}: choice needs a non-empty list")
            values = tuple(args[i] for i in rng.integers(0, len(args), n))
        else:
            ok = (isinstance(args, list) and len(args) == 2
                  and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                          for v in args) and args[0] <= args[1])
            if ok and kind == "loguniform":
                ok = args[0] > 0
            if not ok:
                raise SweepError(f"random.{name}: {kind} = {shown(args)}: expected [a, b], finite, a <= b"
                                 + (", a > 0" if kind == "loguniform" else ""))
            a, b = float(args[0]), float(args[1])
            draw = rng.uniform(a, b, n) if kind == "uniform" else np.exp(rng.uniform(math.log(a), math.log(b), n))
            values = tuple(float(v) for v in draw)
        axes.append(Axis(name, (name,), values, "random"))
    return axes, n


def load_sweep(path: str | Path | None = None, data: Mapping[str, Any] | None = None,
               max_runs: int = DEFAULT_MAX_RUNS) -> Sweep:
    """Parse and expand a sweep spec, validating every run's scenario; SweepError in one line."""
    spec_dir = Path.cwd()
    if data is None:
        p = Path(path)
        try:
            data = tomllib.loads(p.read_text(encoding="utf-8-sig"))
        except FileNotFoundError:
            raise SweepError(f"{p}: no such sweep spec (shipped: {', '.join(shipped_specs())})") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise SweepError(f"{p}: cannot read it ({type(exc).__name__})") from None
        except tomllib.TOMLDecodeError as exc:
            raise SweepError(f"{p}: malformed TOML: {exc}") from None
        spec_dir = p.resolve().parent
    unknown = set(data) - set(TOP_KEYS)
    if unknown:
        raise SweepError(f"{shown(sorted(unknown)[0])}: unknown sweep key; allowed keys are {', '.join(TOP_KEYS)}")
    base = data.get("base", "paper")
    if not isinstance(base, str):
        raise SweepError(f"base = {shown(base)}: expected a scenario name or file")
    logs = data.get("logs", "none")
    if logs not in ("none", "failed", "all"):
        raise SweepError(f"logs = {shown(logs)}: allowed values are 'none', 'failed', 'all'")
    repeats = data.get("repeats", 1)
    if isinstance(repeats, bool) or not isinstance(repeats, int) or not 1 <= repeats <= 1_000_000:
        raise SweepError(f"repeats = {shown(repeats)}: expected an integer >= 1")
    if not isinstance(data.get("set", {}), Mapping):
        raise SweepError(f"[set]: expected a table of keys, got {shown(data['set'])}")
    grid = _grid_axes(data.get("grid", {}))
    random_axes, n_random = _random_axes(data["random"]) if "random" in data else ([], 1)
    total = math.prod(len(a.values) for a in grid) * n_random * repeats
    if total > max_runs:
        raise SweepError(f"the spec expands to {total:,} runs, more than --max-runs {max_runs:,}")
    base_data = resolve_base(base, spec_dir)
    try:
        base_data = with_overrides(json.loads(json.dumps(base_data)), _toml_overrides(data.get("set", {})))
        scenario_from_dict(base_data)
    except ConfigError as exc:
        raise SweepError(f"base {shown(base)} with [set]: {exc}") from None
    set_channel = data.get("set", {}).get("channel", {})
    kept = set(set_channel) if isinstance(set_channel, Mapping) else set()  # channel keys [set] gave
    runs = []
    grid_points = itertools.product(*(a.values for a in grid)) if grid else [()]
    for point in grid_points:
        for r in range(n_random):
            for seed in range(repeats):
                values, assigned = {}, {}
                for axis, value in zip(grid, point):
                    values[axis.name] = value
                    for key, setting in axis.assignments(value):
                        assigned[key] = (f"grid {axis.name}", setting)
                for axis in random_axes:
                    values[axis.name] = axis.values[r]
                    assigned[axis.name] = (f"random {axis.name}", axis.values[r])
                if repeats > 1:
                    assigned["channel.seed"] = ("repeats", seed)
                runs.append(_expand(base_data, values, assigned, seed if repeats > 1 else None, kept))
    return Sweep(Path(path) if path else None, base, logs, repeats, tuple(grid + random_axes), tuple(runs))


def _toml_overrides(table: Any) -> list[str]:
    return [f"{key}={_toml(value)}" for key, value in _flatten(table, lambda v: False)] if isinstance(
        table, Mapping) else []


def _toml(value: Any) -> str:
    from telesurg.scenario import toml_value

    return toml_value(value)


def _expand(base: dict[str, Any], values: dict[str, Any], assigned: dict[str, tuple[str, Any]],
            seed: int | None, kept: set[str] = frozenset()) -> Run:
    data = json.loads(json.dumps(base))
    if "channel.preset" in assigned and isinstance(data.get("channel"), dict):
        # An axis naming a network means that network, whatever delays the base writes out.
        given = {k.partition(".")[2] for k in assigned if k.startswith("channel.")}
        data["channel"] = refill_preset(data["channel"], given | kept)
    for key, (axis, value) in assigned.items():
        parts = key.split(".")
        if len(parts) < 2 or not all(parts):
            raise SweepError(f"{axis}: {shown(key)} is not a scenario key (section.key)")
        table = data
        for part in parts[:-1]:
            table = table.setdefault(part, {})
            if not isinstance(table, dict):
                raise SweepError(f"{axis}: {shown(key)} is not a scenario key")
        table[parts[-1]] = value
    try:
        scenario = scenario_from_dict(data)
    except ConfigError as exc:
        named = [(k, a) for k, a in assigned.items() if k in str(exc)] or list(assigned.items())
        where = "; ".join(f"{axis} = {shown(value)}" for _, (axis, value) in named)
        raise SweepError(f"{where}: {exc}") from None
    return Run(values, seed, scenario, scenario_hash(scenario))
