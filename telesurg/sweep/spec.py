"""A sweep spec (TOML), expanded into validated scenarios before anything runs.

::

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
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from telesurg.config import ConfigError, shown
from telesurg.network.config import refill_preset
from telesurg.provenance import scenario_hash
from telesurg.scenario import (
    STRUCTURAL_KEYS,
    Scenario,
    read_scenario_file,
    replace_keys,
    scenario_from_dict,
    with_overrides,
)

Logs = Literal["none", "failed", "all"]
DISTRIBUTIONS = ("uniform", "loguniform", "choice")
TOP_KEYS = ("base", "repeats", "logs", "set", "grid", "random")
DEFAULT_MAX_RUNS = 100_000


class SweepError(ConfigError):
    """A bad sweep spec: one line naming the axis or key and what is allowed."""


@dataclass(frozen=True)
class Axis:
    """One axis of a sweep: a column of the results, the scenario keys it sets, and its values.

    Parameters
    ----------
    name : str
        The column in the results table (the key itself for a single-key axis).
    keys : tuple of str
        The scenario keys it sets (a linked axis sets several to each value; a cases axis, every key
        any case sets).
    values : tuple
        A grid axis's values (a cases axis: the cases' names), or a random axis's drawn value for
        each random point.
    kind : {"grid", "random"}
        Whether it is crossed as a grid axis or drawn per random point.
    cases : Mapping of str to Mapping, optional
        A cases axis's cases: each name's own (key, value) table.
    """

    name: str  # the column in the results table
    keys: tuple[str, ...]  # the scenario keys it sets
    values: tuple[Any, ...]  # grid: the values; random: drawn values per random point
    kind: Literal["grid", "random"]
    cases: Mapping[str, Mapping[str, Any]] | None = None  # a cases axis: each value's own keys

    def assignments(self, value: Any) -> list[tuple[str, Any]]:
        """The (key, value) pairs this axis sets for one of its values.

        Parameters
        ----------
        value : object
            One of :attr:`values` (a cases axis: a case's name).

        Returns
        -------
        list of tuple
            (scenario key, value) pairs: the case's own table, else each of :attr:`keys` set to
            ``value``.
        """
        if self.cases is not None:
            return list(self.cases[value].items())
        return [(key, value) for key in self.keys]


@dataclass(frozen=True)
class Run:
    """One run of a sweep: its place, axis values, seed, scenario and key.

    Parameters
    ----------
    values : dict of str to object
        Its value on every axis, by axis name (a cases axis: the case's name).
    seed : int or None
        Its ``channel.seed`` when the sweep repeats (``repeats > 1``), else None.
    scenario : telesurg.scenario.Scenario
        Its validated scenario.
    key : str
        What identifies it in a results folder (:data:`KEY_DEFINITION`).
    index : int, default 0
        Its place in the sweep's order.
    """

    values: dict[str, Any]
    seed: int | None
    scenario: Scenario
    key: str  # what identifies it: see Sweep.key
    index: int = 0  # its place in the sweep's order


class Runs(Sequence[Run]):
    """A sweep's runs, each made when asked for: a 100,000-run sweep never holds 100,000 scenarios."""

    def __init__(self, sweep: Sweep) -> None:
        self.sweep = sweep

    def __len__(self) -> int:
        return self.sweep.total

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        if not -len(self) <= i < len(self):
            raise IndexError(i)
        i %= len(self)
        sweep = self.sweep
        return Run(sweep.values(i), sweep.seed(i), sweep.scenario(i), sweep.keys[i], i)


@dataclass(frozen=True, eq=False)
class Sweep:
    """An expanded sweep spec: the base scenario, its axes, and each run's place in them as columns.

    Run i is grid point ``i // (n_random * repeats)`` (the grid's last axis varying fastest),
    random point ``(i // repeats) % n_random`` and repeat ``i % repeats``. Its scenario is made
    when asked for (:meth:`scenario`), from the base scenario with only the run's keys set
    (telesurg.scenario.replace_keys). Made by :func:`load_sweep`.

    Parameters
    ----------
    path : pathlib.Path or None
        The spec file, or None for a spec given as data.
    base : str
        The spec's ``base``: a named scenario or a scenario file.
    logs : {"none", "failed", "all"}
        Which runs keep their run.mcap: none (summaries only), the failed ones, or all.
    repeats : int
        Runs per grid and random point, ``channel.seed`` = 0 .. repeats - 1.
    axes : tuple of Axis
        The grid axes, then the random ones.
    base_data : dict
        The base scenario's TOML data with ``[set]`` applied.
    base_scenario : telesurg.scenario.Scenario
        That data, validated.
    n_random : int, default 1
        The random points (``random.n``; 1 without a ``[random]`` table).
    kept : frozenset of str, optional
        The ``channel`` keys ``[set]`` gave, which an axis setting ``channel.preset`` keeps.
    keys : tuple of str, optional
        Every run's key, in order (:data:`KEY_DEFINITION`; :func:`load_sweep` sets them).
    """

    path: Path | None
    base: str
    logs: Logs
    repeats: int
    axes: tuple[Axis, ...]
    base_data: dict[str, Any] = field(repr=False)  # the base's TOML data with [set] applied
    base_scenario: Scenario = field(repr=False)
    n_random: int = 1
    kept: frozenset[str] = frozenset()  # the channel keys [set] gave (a preset axis keeps them)
    keys: tuple[str, ...] = field(default=(), repr=False)

    @property
    def grid(self) -> tuple[Axis, ...]:
        """The grid axes, in the spec's order (the last varying fastest).

        Returns
        -------
        tuple of Axis
            The axes whose kind is "grid".
        """
        return tuple(a for a in self.axes if a.kind == "grid")

    @property
    def random_axes(self) -> tuple[Axis, ...]:
        """The random axes, each holding one drawn value per random point.

        Returns
        -------
        tuple of Axis
            The axes whose kind is "random".
        """
        return tuple(a for a in self.axes if a.kind == "random")

    @property
    def grid_shape(self) -> tuple[int, ...]:
        """How many values each grid axis has.

        Returns
        -------
        tuple of int
            One length per grid axis (empty without a grid).
        """
        return tuple(len(a.values) for a in self.grid)

    @property
    def total(self) -> int:
        """How many runs the sweep has: grid points x random points x repeats.

        Returns
        -------
        int
            The number of runs.
        """
        return math.prod(self.grid_shape) * self.n_random * self.repeats

    @property
    def runs(self) -> Runs:
        """Every run, in order, each made when indexed (its scenario built then).

        Returns
        -------
        Runs
            A sequence of :class:`Run` of length :attr:`total`.
        """
        return Runs(self)

    def place(self, i: int) -> tuple[tuple[int, ...], int, int]:
        """(index of each grid axis's value, random point, repeat) of run i.

        Parameters
        ----------
        i : int
            The run's place, 0 <= i < :attr:`total`.

        Returns
        -------
        grid : tuple of int
            The index of its value on each grid axis (empty without a grid).
        random : int
            Its random point.
        repeat : int
            Its repeat.
        """
        point, repeat = divmod(i, self.repeats)
        g, r = divmod(point, self.n_random)
        return tuple(int(k) for k in np.unravel_index(g, self.grid_shape)) if self.grid else (), r, repeat

    def seed(self, i: int) -> int | None:
        """Run i's ``channel.seed``: its repeat, when the sweep repeats.

        Parameters
        ----------
        i : int
            The run's place.

        Returns
        -------
        int or None
            ``i % repeats`` when ``repeats > 1``, else None (the base's seed stands).
        """
        return i % self.repeats if self.repeats > 1 else None

    def values(self, i: int) -> dict[str, Any]:
        """Run i's value on every axis (a cases axis: the case's name).

        Parameters
        ----------
        i : int
            The run's place.

        Returns
        -------
        dict of str to object
            Axis name to value, grid axes first.
        """
        grid, r, _ = self.place(i)
        out = {a.name: a.values[k] for a, k in zip(self.grid, grid)}
        out.update({a.name: a.values[r] for a in self.random_axes})
        return out

    def assigned(self, i: int) -> dict[str, tuple[str, Any]]:
        """The scenario keys run i sets: key -> (the axis that sets it, the value).

        Parameters
        ----------
        i : int
            The run's place.

        Returns
        -------
        dict of str to tuple
            Scenario key to (where it comes from: "grid NAME", "random NAME" or "repeats", value).
        """
        grid, r, repeat = self.place(i)
        assigned: dict[str, tuple[str, Any]] = {}
        for axis, k in zip(self.grid, grid):
            for key, setting in axis.assignments(axis.values[k]):
                assigned[key] = (f"grid {axis.name}", setting)
        for axis in self.random_axes:
            assigned[axis.name] = (f"random {axis.name}", axis.values[r])
        if self.repeats > 1:
            assigned["channel.seed"] = ("repeats", repeat)
        return assigned

    def scenario(self, i: int, check: bool = True) -> Scenario:
        """Run i's scenario, validated (``check=False``: built again, once validated).

        Parameters
        ----------
        i : int
            The run's place.
        check : bool, default True
            Run the checks that span keys (False: the run was validated before, by
            :func:`load_sweep`).

        Returns
        -------
        telesurg.scenario.Scenario
            The base scenario with the run's keys set.

        Raises
        ------
        SweepError
            The scenario is refused; the message names the axes and values that set it.
        """
        assigned = self.assigned(i)
        values = {key: value for key, (_, value) in assigned.items()}
        try:
            if STRUCTURAL_KEYS.isdisjoint(values):
                return replace_keys(self.base_scenario, values, check=check)
            return scenario_from_dict(_assigned_data(self.base_data, values, self.kept))
        except ConfigError as exc:
            named = [(k, a) for k, a in assigned.items() if k in str(exc)] or list(assigned.items())
            where = "; ".join(f"{axis} = {shown(value)}" for _, (axis, value) in named)
            raise SweepError(f"{where}: {exc}") from None

    def columns(self) -> dict[str, list]:
        """The table of run parameters: each run's key, seed and value on every axis, as columns.

        Returns
        -------
        dict of str to list
            ``run`` (the keys), ``seed`` (None per run without repeats), then each axis by name; a
            list of :attr:`total` entries each.
        """
        n = self.total
        index = np.arange(n)
        point, repeat = np.divmod(index, self.repeats)
        g, r = np.divmod(point, self.n_random)
        out: dict[str, list] = {"run": list(self.keys), "seed": (repeat.tolist() if self.repeats > 1 else [None] * n)}
        if self.grid:
            for axis, k in zip(self.grid, np.unravel_index(g, self.grid_shape)):
                out[axis.name] = _take(axis.values, k)
        for axis in self.random_axes:
            out[axis.name] = _take(axis.values, r)
        return out

    @property
    def fingerprint(self) -> str:
        """What makes a results folder this sweep's: its runs' keys and its log policy.

        Returns
        -------
        str
            The hex sha256 of ``logs`` and every run's key, in order.
        """
        h = hashlib.sha256(self.logs.encode())
        for key in self.keys:
            h.update(key.encode())
        return h.hexdigest()

    def describe(self) -> dict:
        """The sweep as JSON-ready data (the results folder's sweep.json).

        Returns
        -------
        dict
            ``base``, ``logs``, ``repeats``, ``fingerprint``, ``runs`` (the total), ``key`` (how a
            run's key is made), ``axes`` (name, keys, kind, and a grid axis's values) and
            ``base_scenario`` (its resolved JSON).
        """
        return {"base": self.base, "logs": self.logs, "repeats": self.repeats, "fingerprint": self.fingerprint,
                "runs": self.total, "key": KEY_DEFINITION,
                "axes": [{"name": a.name, "keys": list(a.keys), "kind": a.kind,
                          "values": list(a.values) if a.kind == "grid" else None} for a in self.axes],
                "base_scenario": json.loads(self.base_scenario.to_json())}


KEY_DEFINITION = ("sha256 of the base scenario's hash (sha256 of its resolved canonical JSON) and the run's "
                  "(key, value) assignments")


def _take(values: tuple, index: np.ndarray) -> list:
    """values[index] for an index array, keeping Python values (a number stays an int or a float)."""
    return [values[k] for k in index.tolist()]


def _assigned_data(base: dict[str, Any], values: dict[str, Any], kept: frozenset[str]) -> dict[str, Any]:
    """The base's TOML data with the run's keys set (for a key that changes how others are read)."""
    data = json.loads(json.dumps(base))
    if "channel.preset" in values and isinstance(data.get("channel"), dict):
        # An axis naming a network means that network, whatever delays the base writes out.
        given = {k.partition(".")[2] for k in values if k.startswith("channel.")}
        data["channel"] = refill_preset(data["channel"], given | set(kept))
    for key, value in values.items():
        parts = key.split(".")
        if len(parts) < 2 or not all(parts):
            raise ConfigError(f"{shown(key)} is not a scenario key (section.key)")
        table = data
        for part in parts[:-1]:
            table = table.setdefault(part, {})
            if not isinstance(table, dict):
                raise ConfigError(f"{shown(key)} is not a scenario key")
        table[parts[-1]] = value
    return data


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
    """The base scenario's TOML data: a file (relative to the spec) or a named scenario.

    Parameters
    ----------
    base : str
        The spec's ``base``: a scenario file (absolute, or relative to ``spec_dir``) or a named
        scenario.
    spec_dir : pathlib.Path
        The spec file's folder.

    Returns
    -------
    dict
        The scenario file's TOML data, trace files embedded.

    Raises
    ------
    SweepError
        No such file or named scenario, or an unreadable one.
    """
    from telesurg.library import resolve

    candidate = Path(base) if Path(base).is_absolute() else spec_dir / base
    if candidate.is_file():
        return read_scenario_file(candidate)
    try:
        return read_scenario_file(resolve(base))
    except ConfigError as exc:
        raise SweepError(f"base = {shown(base)}: {exc}") from None


def shipped_specs() -> list[str]:
    """The names of the sweep specs shipped in scenarios/sweeps/.

    Returns
    -------
    list of str
        Their file stems, sorted.
    """
    from telesurg.library import scenarios_dir

    return sorted(p.stem for p in (scenarios_dir() / "sweeps").glob("*.toml"))


def spec_path(name_or_path: str) -> Path:
    """A sweep spec file as given, else a shipped one by name (scenarios/sweeps/NAME.toml).

    Parameters
    ----------
    name_or_path : str
        A spec file (an existing path, anything ending in ``.toml`` or holding a ``/``) or the name
        of a shipped spec.

    Returns
    -------
    pathlib.Path
        The file; the path as given when no shipped spec has that name (the loader refuses it).
    """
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


def _random_axes(random: Any, runs_per_point: int = 1, max_runs: int = DEFAULT_MAX_RUNS) -> tuple[list[Axis], int]:
    if not isinstance(random, Mapping):
        raise SweepError(f"[random]: expected a table, got {shown(random)}")
    n, seed = random.get("n"), random.get("seed", 0)
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise SweepError(f"random.n = {shown(n)}: expected an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SweepError(f"random.seed = {shown(seed)}: expected an integer >= 0")
    if n * runs_per_point > max_runs:  # before drawing n values
        raise SweepError(f"the spec expands to {n * runs_per_point:,} runs, more than --max-runs {max_runs:,}")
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
               max_runs: int = DEFAULT_MAX_RUNS, progress: bool = False) -> Sweep:
    """Parse and expand a sweep spec, validating every run's scenario; SweepError in one line.

    The spec's format is the module docstring's. Every run's scenario is built once here, so a
    sweep that loads runs without a refused key.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The spec file (read as UTF-8 TOML); its folder is where a ``base`` file is looked for.
    data : Mapping, optional
        The spec's TOML data, in place of a file (a ``base`` file then relative to the working
        folder).
    max_runs : int, default 100,000
        Refuse a spec that expands to more runs than this (checked before any value is drawn).
    progress : bool, default False
        A bar over the validation on stderr (about 0.1 ms a run: 10 s for 100,000; shown from
        10,000 points on).

    Returns
    -------
    Sweep
        The expanded sweep, every run's key computed.

    Raises
    ------
    SweepError
        An unreadable or malformed file, an unknown key, a bad axis or distribution, too many runs,
        two axes setting one key, or a run's scenario refused (the message names the axis and value).
    """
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
    per_point = math.prod(len(a.values) for a in grid) * repeats
    random_axes, n_random = _random_axes(data["random"], per_point, max_runs) if "random" in data else ([], 1)
    total = math.prod(len(a.values) for a in grid) * n_random * repeats
    if total > max_runs:
        raise SweepError(f"the spec expands to {total:,} runs, more than --max-runs {max_runs:,}")
    base_data = resolve_base(base, spec_dir)
    try:
        base_data = with_overrides(json.loads(json.dumps(base_data)), _toml_overrides(data.get("set", {})))
        base_scenario = scenario_from_dict(base_data)
    except ConfigError as exc:
        raise SweepError(f"base {shown(base)} with [set]: {exc}") from None
    set_channel = data.get("set", {}).get("channel", {})
    kept = frozenset(set_channel) if isinstance(set_channel, Mapping) else frozenset()  # channel keys [set] gave
    axes = tuple(grid + random_axes)
    _refuse_shared_keys(axes, repeats)
    sweep = Sweep(Path(path) if path else None, base, logs, repeats, axes, base_data, base_scenario, n_random, kept)
    object.__setattr__(sweep, "keys", _keys(sweep))
    _validate(sweep, progress)
    return sweep


def _refuse_shared_keys(axes: tuple[Axis, ...], repeats: int) -> None:
    """A key set by two axes (or by an axis and repeats) would leave one of them unused: refused."""
    owner: dict[str, str] = {}
    if repeats > 1:
        owner["channel.seed"] = "repeats"
    for axis in axes:
        for key in axis.keys:
            if key in owner:
                raise SweepError(f"{axis.kind} {axis.name}: sets {key}, which {owner[key]} sets too; each key may "
                                 "be set by one axis only (link keys with {keys = [...], values = [...]})")
            owner[key] = f"{axis.kind} {axis.name}"


def _fragments(axis: Axis) -> list[str]:
    """Each value's (key, value) assignments as canonical JSON, once per value (not per run)."""
    return [json.dumps(axis.assignments(v), sort_keys=True, separators=(",", ":")) for v in axis.values]


def _keys(sweep: Sweep) -> tuple[str, ...]:
    """Every run's key (KEY_DEFINITION): sha256 of the base's hash and the run's assignments, in order."""
    base = hashlib.sha256(scenario_hash(sweep.base_scenario).encode())
    grid = [_fragments(a) for a in sweep.grid]
    random = [_fragments(a) for a in sweep.random_axes]
    keys = []
    for point in itertools.product(*(range(len(f)) for f in grid)):
        head = "|".join(f[k] for f, k in zip(grid, point))
        for r in range(sweep.n_random):
            text = head + "|" + "|".join(f[r] for f in random)
            for repeat in range(sweep.repeats):
                h = base.copy()
                h.update(f"{text}|{repeat if sweep.repeats > 1 else ''}".encode())
                keys.append(h.hexdigest())
    return tuple(keys)


def _validate(sweep: Sweep, progress: bool = False) -> None:
    """Build every run's scenario once before anything runs; SweepError names the first bad one.

    channel.seed, which repeats sets, enters no check across keys: each point is checked with its
    first seed, and the last seed once.
    """
    points = range(0, sweep.total, sweep.repeats)
    bar = None
    if progress and len(points) >= 10_000:
        from tqdm import tqdm

        bar = tqdm(total=len(points), unit="run", desc="validating", leave=False, mininterval=0.5)
    try:
        for k, i in enumerate(points):
            sweep.scenario(i)
            if bar is not None and k % 1000 == 999:
                bar.update(1000)
    finally:
        if bar is not None:
            bar.close()
    if sweep.repeats > 1:
        sweep.scenario(sweep.repeats - 1)


def _toml_overrides(table: Any) -> list[str]:
    return [f"{key}={_toml(value)}" for key, value in _flatten(table, lambda v: False)] if isinstance(
        table, Mapping) else []


def _toml(value: Any) -> str:
    from telesurg.scenario import toml_value

    return toml_value(value)
