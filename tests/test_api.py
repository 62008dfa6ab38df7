"""The Python API (telesurg.run, run_many, sweep, make_scenario): what the CLI gives, as arrays and tables."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import telesurg
from telesurg.config import ConfigError
from telesurg.mcaplog import read_state_log
from telesurg.runner import simulate
from telesurg.sweep import load_sweep, run_sweep

TIMING = ("wall_seconds", "real_time_factor", "cpu_seconds")


def _same(a: dict, b: dict) -> bool:
    strip = lambda d: {k: v for k, v in d.items() if k not in TIMING and k != "files"}  # noqa: E731
    return strip(a) == strip(b)


def test_run_gives_the_log_s_signals_in_memory_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = telesurg.run("satellite", controller__law="tdpa", simulation__duration=1.0)
    assert list(tmp_path.iterdir()) == []  # no file, no folder
    assert result.status == "ok" and result.scenario.controller.law == "tdpa"
    logged = simulate(result.scenario, tmp_path / "log", progress=False)
    log = read_state_log(tmp_path / "log")
    assert _same(result.summary, logged.summary())
    assert np.array_equal(result.t, log.t)
    assert sorted(result.signals) == sorted(log.fields)
    for name, values in log.fields.items():  # bit for bit: the same rows, encoded the same way
        assert np.array_equal(result[name], values, equal_nan=True), name
    with pytest.raises(KeyError, match="not a logged signal"):
        result["master.nothing"]


def test_run_with_out_also_writes_the_run_s_files(tmp_path):
    result = telesurg.run("paper", tmp_path / "out", overrides={"simulation.duration": 0.5})
    assert result.out == tmp_path / "out" and (tmp_path / "out" / "run.mcap").is_file()
    assert np.array_equal(read_state_log(tmp_path / "out")["sync_error"], result["sync_error"])


def test_bad_keys_are_refused_in_one_line_before_anything_runs():
    with pytest.raises(ConfigError, match=r"channel.forward_delay = -1.0: must be a finite number >= 0"):
        telesurg.run("paper", channel__forward_delay=-1.0)
    with pytest.raises(ConfigError, match="law: not a scenario key; write section__key=value"):
        telesurg.run("paper", law="pd")
    with pytest.raises(ConfigError, match="controller.nonsense: unknown key"):
        telesurg.make_scenario("paper", controller__nonsense=1.0)
    with pytest.raises(ConfigError, match="no such scenario"):
        telesurg.run("no-such-scenario")


def test_make_scenario_takes_names_files_data_and_scenarios_and_changes_the_arm_too():
    by_name = telesurg.make_scenario("satellite", channel__forward_delay=0.3)
    assert by_name.channel.forward_delay == 0.3
    from telesurg.library import resolve

    assert telesurg.make_scenario(resolve("satellite"), channel__forward_delay=0.3) == by_name
    assert telesurg.make_scenario(by_name) == by_name
    assert telesurg.make_scenario({"channel": {"forward_delay": 0.3}}).channel.forward_delay == 0.3
    psm = telesurg.make_scenario({}, master__arm="psm", slave__arm="psm")  # a structural key: the whole data
    assert len(psm.master.q0) == len(psm.slave.q0) == 7  # the arm's home, as the CLI's --set gives


def test_run_many_is_a_table_of_the_runs_alone_in_order():
    scenarios = [telesurg.make_scenario("paper", simulation__duration=0.4, controller__coupling_gain=g)
                 for g in (1.0, 2.0, 3.0)] + [{"simulation": {"duration": 0.3, "engine": "python"}}]
    table = telesurg.run_many(scenarios, jobs=2)
    assert table.num_rows == 4
    for row, s in zip(table.to_pylist(), scenarios):
        alone = simulate(telesurg.make_scenario(s), None, progress=False).summary()
        assert row["sync_error.rms.0"] == alone["sync_error"]["rms"][0]
        assert row["engine"] == alone["engine"]


def test_sweep_returns_the_table_run_sweep_writes(tmp_path):
    data = {"set": {"simulation": {"duration": 0.3}}, "grid": {"controller": {"coupling_gain": [1.0, 2.0, 4.0]}}}
    table = telesurg.sweep(data)
    run_sweep(load_sweep(data=data), tmp_path / "s")
    expected = pq.read_table(tmp_path / "s" / "results.parquet")
    strip = [c for c in expected.column_names if c not in TIMING]
    assert table.select(strip).to_pylist() == expected.select(strip).to_pylist()
    assert telesurg.sweep(data, tmp_path / "kept").num_rows == 3 and (tmp_path / "kept" / "results.parquet").is_file()


def test_the_python_guide_s_stability_map_example_runs_as_written(tmp_path, monkeypatch):
    """docs/guide/python.md's ten lines of matplotlib, on a smaller grid: it draws the map it says it draws."""
    guide = (Path(__file__).resolve().parent.parent / "docs" / "guide" / "python.md").read_text()
    code = re.search(r"<!-- api-example -->\n```python\n(.*?)```", guide, re.S).group(1)
    code = code.replace("np.linspace(0.0, 0.4, 21)", "np.linspace(0.0, 0.4, 3)").replace(
        "np.geomspace(10.0, 1000.0, 21)", "np.geomspace(10.0, 1000.0, 3)")
    assert len(code.strip().splitlines()) <= 14
    monkeypatch.chdir(tmp_path)
    os.environ.setdefault("MPLBACKEND", "Agg")
    exec(compile(code, "docs/guide/python.md", "exec"), {})
    assert (tmp_path / "stability_map.png").stat().st_size > 10_000
