"""The Python API: runs, many runs and sweeps from a notebook, as arrays and tables.

::

    import telesurg

    result = telesurg.run("satellite", controller__law="pd", simulation__duration=5.0)
    result.summary["sync_error"]["rms"], result.t, result["master.q"]      # no file written

    table = telesurg.run_many([scenario_a, scenario_b], jobs=2)          # pyarrow.Table, a row each
    table = telesurg.sweep("delay-gain-map")                             # pyarrow.Table, a row a run
    scenario = telesurg.make_scenario("paper", channel__forward_delay=0.2)  # a validated Scenario

Overrides are scenario keys, written with ``__`` for the dots (``controller__pd__stiffness=50``), or
given whole as ``overrides={"controller.pd.stiffness": 50}``; they are validated as ``--set`` is.
Bad input raises telesurg.config.ConfigError (a ValueError) with the same one line the CLI prints.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from telesurg.outputs import output_lock
from telesurg.scenario import Scenario, ScenarioError


@dataclass(frozen=True)
class Result:
    """One run: its summary.json as a dict, and /telesurg/state's fields as arrays (time along axis 0).

    ``signals`` holds what :func:`telesurg.mcaplog.read_state_log` would read from the run's log,
    under the same names ("master.q", "slave.tip", "sync_error", "tissue_force", "energy.slave_in"...);
    ``result[name]`` is ``result.signals[name]`` (a KeyError naming the logged signals otherwise).

    Parameters
    ----------
    scenario : telesurg.scenario.Scenario
        The validated scenario that ran, overrides applied.
    summary : dict
        Its summary.json (MODELS.md section 6): ``status``, ``sync_error``, ``tissue``, ``energy``,
        ``network``, ``controller``, ...
    t : numpy.ndarray
        (samples,) the logged samples' sim times, s.
    signals : dict of str to numpy.ndarray
        Each logged field of /telesurg/state by its dotted name, one row per sample (axis 0 along
        ``t``), in the field's own units (rad, rad/s, N m, m, N, J, s).
    out : pathlib.Path or None, optional
        The folder holding run.mcap and summary.json, when the run was asked to write one.
    """

    scenario: Scenario
    summary: dict[str, Any]
    t: np.ndarray
    signals: dict[str, np.ndarray] = field(repr=False)
    out: Path | None = None  # the folder of run.mcap and summary.json, when one was asked for

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"{name!r}: not a logged signal; the run has {', '.join(sorted(self.signals))}") from None

    @property
    def status(self) -> str:
        """How the run ended: ``summary["status"]``.

        Returns
        -------
        str
            "ok", "diverged", "failed" or "interrupted".
        """
        return self.summary["status"]


def _keys(overrides: Mapping[str, Any] | None, keywords: Mapping[str, Any]) -> dict[str, Any]:
    keys = dict(overrides or {})
    keys.update({name.replace("__", "."): value for name, value in keywords.items()})
    for key in keys:
        if "." not in key:
            raise ScenarioError(f"{key}: not a scenario key; write section__key=value (controller__law=\"pd\") "
                                "or overrides={\"section.key\": value}")
    return keys


def make_scenario(scenario: Scenario | str | Path | Mapping[str, Any] = "paper",
             overrides: Mapping[str, Any] | None = None, **keywords: Any) -> Scenario:
    """A validated scenario: a Scenario, a shipped name, a scenario file, or TOML-shaped data, with keys set.

    Parameters
    ----------
    scenario : telesurg.scenario.Scenario, str, pathlib.Path or Mapping, default "paper"
        A Scenario (copied, then the keys set), a named scenario (``telesurg scenarios`` lists them),
        the path of a scenario file (``.toml``), or TOML-shaped data (a nested dict, missing keys
        taking their defaults).
    overrides : Mapping of str to object, optional
        Scenario keys to set, by their dotted names (``{"controller.pd.stiffness": 50}``).
    **keywords : object
        More keys, ``__`` written for each dot (``controller__pd__stiffness=50``); they win over
        ``overrides``.

    Returns
    -------
    telesurg.scenario.Scenario
        The scenario, validated with every key set.

    Raises
    ------
    telesurg.config.ConfigError
        A key that is not a scenario key, a value it refuses, an unknown name or an unreadable file
        (a ValueError; the message is the one line the CLI prints).
    """
    from telesurg.library import resolve
    from telesurg.scenario import read_scenario_file, replace_keys, scenario_from_dict
    from telesurg.sweep.spec import _assigned_data

    keys = _keys(overrides, keywords)
    if isinstance(scenario, Scenario):
        data = json.loads(scenario.to_json())
    elif isinstance(scenario, Mapping):
        data = json.loads(json.dumps(scenario))
    else:
        path = Path(scenario)
        data = read_scenario_file(path if path.suffix == ".toml" or path.is_file() else resolve(str(scenario)))
    if not keys:
        return scenario_from_dict(data)
    from telesurg.scenario import STRUCTURAL_KEYS

    if STRUCTURAL_KEYS.isdisjoint(keys):
        return replace_keys(scenario_from_dict(data), keys)
    return scenario_from_dict(_assigned_data(data, keys, frozenset()))


def run(scenario_or_name: Scenario | str | Path | Mapping[str, Any] = "paper", out: str | Path | None = None, *,
        overrides: Mapping[str, Any] | None = None, progress: bool = False, scene: bool = False,
        **keywords: Any) -> Result:
    """Run one scenario to its end; its summary and its logged signals, in memory.

    A run that diverges is not an error: ``result.status`` is "diverged" and the signals stop where
    it did.

    Parameters
    ----------
    scenario_or_name : telesurg.scenario.Scenario, str, pathlib.Path or Mapping, default "paper"
        What to run, as :func:`make_scenario` takes it: a Scenario, a named scenario, a scenario
        file or TOML-shaped data.
    out : str or pathlib.Path, optional
        Also write run.mcap and summary.json into this folder (default: no file at all).
    overrides : Mapping of str to object, optional
        Scenario keys to set, by their dotted names (see the module docstring).
    progress : bool, default False
        Show a progress bar on stderr.
    scene : bool, default False
        With ``out``, also log the Foxglove 3D scene.
    **keywords : object
        More scenario keys, ``__`` written for each dot (``controller__law="pd"``).

    Returns
    -------
    Result
        The scenario that ran, its summary.json as a dict and its logged signals as arrays.

    Raises
    ------
    telesurg.config.ConfigError
        The scenario or a key is refused (a ValueError, in the CLI's one line).
    telesurg.outputs.LockError
        Another telesurg process is writing ``out`` (an OutputError, a ValueError: "OUT is in use by
        another telesurg process (pid N)"); nothing is written.
    """
    from telesurg.run_outputs import Signals
    from telesurg.runner import simulate

    chosen = make_scenario(scenario_or_name, overrides, **keywords)
    signals = Signals()
    with output_lock(out) if out is not None else contextlib.nullcontext():  # one owner per folder
        result = simulate(chosen, out, progress=progress, scene=scene and out is not None, signals=signals)
    return Result(chosen, result.summary(), signals.t, signals.fields, Path(out) if out is not None else None)


def summaries_table(summaries: Sequence[dict]):
    """summary.json dicts as a pyarrow Table, one row each, flattened as a sweep's columns.

    Parameters
    ----------
    summaries : Sequence of dict
        summary.json dicts, as :meth:`telesurg.runner.RunResult.summary` makes them.

    Returns
    -------
    pyarrow.Table
        One row per summary, in order: ``status``, ``diverged_time`` (s or null), ``message``, then
        the summary's numbers flattened to dotted columns (telesurg.sweep.table.flatten_summary).
    """
    from telesurg.sweep.table import flatten_summary, rows_table

    rows = []
    for s in summaries:
        row = {"status": s["status"], "diverged_time": s.get("diverged_time"), "message": s["message"]}
        row.update(flatten_summary(s))
        rows.append(row)
    return rows_table(rows)


def run_many(scenarios: Sequence[Scenario | str | Mapping[str, Any]], jobs: int | None = None, *,
             progress: bool = False):
    """Run every scenario (native ones on ``jobs`` threads, each reusing its MjData); a pyarrow Table of
    their summaries, a row each, in order.

    Scenarios on the python engine, or with a component of the user's own, run one after the
    other on this thread, after the native ones. No file is written.

    Parameters
    ----------
    scenarios : Sequence of telesurg.scenario.Scenario, str or Mapping
        The scenarios; a name or TOML-shaped data is made with :func:`make_scenario`.
    jobs : int, optional
        How many native runs step at once (default: every core this process may use).
    progress : bool, default False
        Show a progress bar over the runs on stderr.

    Returns
    -------
    pyarrow.Table
        Their summaries, one row each in the order given, as :func:`summaries_table` makes them.

    Raises
    ------
    telesurg.config.ConfigError
        A scenario is refused (before anything runs).
    """
    from telesurg.batch import run_many as many
    from telesurg.runner import simulate

    chosen = [s if isinstance(s, Scenario) else make_scenario(s) for s in scenarios]
    native = [i for i, s in enumerate(chosen) if s.simulation.engine == "native" and not s.python_components()]
    summaries: list[dict | None] = [None] * len(chosen)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(chosen), unit="run", desc="running", leave=False)

    def done(k: int, summary: dict) -> None:
        if bar is not None:
            bar.update(1)

    try:
        for i, summary in zip(native, many([chosen[i] for i in native], threads=jobs, on_done=done)):
            summaries[i] = summary
        for i, s in enumerate(chosen):
            if summaries[i] is None:
                summaries[i] = simulate(s, None, progress=False, scene=False).summary()
                done(i, summaries[i])
    finally:
        if bar is not None:
            bar.close()
    return summaries_table(summaries)


def sweep(spec: str | Path | Mapping[str, Any], out: str | Path | None = None, *, jobs: int | None = None,
          progress: bool = False, max_runs: int | None = None):
    """Run a sweep spec (a file, a shipped name, or its TOML data as a dict); its results as a pyarrow Table.

    Parameters
    ----------
    spec : str, pathlib.Path or Mapping
        A sweep spec file, the name of a shipped one (scenarios/sweeps/NAME.toml:
        :func:`telesurg.sweep.spec.shipped_specs`), or its TOML data as a dict (a ``base`` file then
        relative to the working folder).
    out : str or pathlib.Path, optional
        The sweep's folder (resumable: finished runs are kept); default: a temporary one, removed
        once the table is read.
    jobs : int, optional
        How many runs at once (default: every core this process may use).
    progress : bool, default False
        Show a progress bar over the runs on stderr.
    max_runs : int, optional
        Refuse a spec that expands to more runs than this (default 100,000).

    Returns
    -------
    pyarrow.Table
        A row per run, in the sweep's order: its key, seed and value on every axis, then its
        summary's flattened columns (telesurg.sweep.table).

    Raises
    ------
    telesurg.sweep.spec.SweepError
        A bad spec, or a run's scenario refused (a ConfigError; before anything runs).
    telesurg.outputs.LockError
        Another telesurg process is writing ``out``; nothing is written.
    """
    from telesurg.sweep.run import sweep_table

    return sweep_table(spec, out, jobs=jobs, progress=progress, max_runs=max_runs)
