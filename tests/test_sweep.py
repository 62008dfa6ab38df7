"""Sweeps: expansion and validation, resumable runs, rows equal to lone runs, figures, signals, Ray."""

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from _cli import cli, one_line

from telesurg.provenance import scenario_hash
from telesurg.runner import simulate
from telesurg.sweep import SweepError, load_sweep, run_sweep
from telesurg.sweep.run import ray_batch_workers
from telesurg.sweep.table import PARTS, ResultStore, summary_row

SHORT = {"set": {"simulation": {"duration": 0.5}}}


def spec(tmp_path, text: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_grid_random_and_repeats_expand_in_order():
    sweep = load_sweep(data={**SHORT, "repeats": 2, "grid": {"channel": {"forward_delay": [0.0, 0.1]},
                                                               "controller": {"coupling_gain": [1.0, 2.0, 3.0]}},
                             "random": {"n": 2, "seed": 4, "controller": {"leakage": {"uniform": [0.0, 0.5]}}}})
    assert len(sweep.runs) == 2 * 3 * 2 * 2
    first = sweep.runs[0]
    assert first.values["channel.forward_delay"] == 0.0 and first.values["controller.coupling_gain"] == 1.0
    assert [r.seed for r in sweep.runs[:2]] == [0, 1]  # repeats innermost
    assert sweep.runs[1].scenario.channel.seed == 1
    # per grid point: 2 random points x 2 repeats, so run 4 is the second grid point (0.0, 2.0)
    assert sweep.runs[4].values["controller.coupling_gain"] == 2.0
    leak = {r.values["controller.leakage"] for r in sweep.runs}
    assert len(leak) == 2 and all(0.0 <= v <= 0.5 for v in leak)
    # a run's key: sha256 of the base scenario's hash and its assignments, one per run
    assert len({r.key for r in sweep.runs}) == len(sweep.runs)
    base = hashlib.sha256(scenario_hash(sweep.base_scenario).encode())
    base.update(('[["channel.forward_delay",0.0]]|[["controller.coupling_gain",1.0]]|[["controller.leakage",'
                 f'{first.values["controller.leakage"]!r}]]|0').encode())
    assert first.key == base.hexdigest()
    again = load_sweep(data={**SHORT, "repeats": 2, "grid": {"channel": {"forward_delay": [0.0, 0.1]},
                                                               "controller": {"coupling_gain": [1.0, 2.0, 3.0]}},
                             "random": {"n": 2, "seed": 4, "controller": {"leakage": {"uniform": [0.0, 0.5]}}}})
    assert [r.key for r in again.runs] == [r.key for r in sweep.runs]  # a seeded draw, the same every time


def test_a_linked_axis_sets_several_keys_together():
    sweep = load_sweep(data={**SHORT, "grid": {"stiffness": {"keys": ["tissue.stiffness",
                                                                       "tissue.elastic.stiffness"],
                                                              "values": [50.0, 80.0]}}})
    assert [(r.scenario.tissue.stiffness, r.scenario.tissue.elastic.stiffness) for r in sweep.runs] == [
        (50.0, 50.0), (80.0, 80.0)]


def test_a_cases_axis_sets_each_case_s_own_keys_and_records_its_name():
    sweep = load_sweep(data={**SHORT, "grid": {"network": {"cases": {
        "lan": {"channel.preset": "lan"},
        "1 s": {"channel": {"preset": "none", "forward_delay": 1.0, "backward_delay": 1.0}}}}}})
    assert [r.values["network"] for r in sweep.runs] == ["lan", "1 s"]
    lan, slow = (r.scenario.channel for r in sweep.runs)
    assert lan.preset == "lan" and lan.forward_delay == 0.002  # the preset's own delay, not the base's
    assert slow.preset == "none" and (slow.forward_delay, slow.backward_delay) == (1.0, 1.0)
    axis = sweep.describe()["axes"][0]
    assert axis["values"] == ["lan", "1 s"] and axis["keys"] == ["channel.preset", "channel.forward_delay",
                                                                 "channel.backward_delay"]


@pytest.mark.parametrize("cases", [[], {}, {"a": {}}, {"a": 1}])
def test_a_malformed_cases_axis_is_refused_in_one_line(cases):
    with pytest.raises(SweepError) as info:
        load_sweep(data={**SHORT, "grid": {"network": {"cases": cases}}})
    assert "grid.network: a cases axis is" in str(info.value) and "\n" not in str(info.value)


def test_the_shipped_passivity_league_expands_to_eight_laws_on_six_networks():
    from telesurg.sweep.spec import spec_path

    sweep = load_sweep(spec_path("passivity-league"))
    assert len(sweep.runs) == 8 * 6 * 5
    assert len({r.values["controller.law"] for r in sweep.runs}) == 8
    networks = list(dict.fromkeys(r.values["network"] for r in sweep.runs))
    assert networks == ["lan", "metro_5g", "transatlantic", "satellite", "1 s constant", "jittery lossy"]
    lossy = next(r.scenario.channel for r in sweep.runs if r.values["network"] == "jittery lossy")
    assert (lossy.jitter, lossy.loss, lossy.forward_delay) == ("pareto", "gilbert_elliott", 0.03)


def test_loguniform_and_choice():
    sweep = load_sweep(data={**SHORT, "random": {"n": 50, "seed": 1, "controller": {
        "adaptation_gain": {"loguniform": [0.01, 1.0]}, "law": {"choice": ["adaptive", "pd"]}}}})
    gains = np.array([r.values["controller.adaptation_gain"] for r in sweep.runs])
    assert gains.min() >= 0.01 and gains.max() <= 1.0 and np.median(gains) < 0.3  # log-uniform: median 0.1
    assert {r.scenario.controller.law for r in sweep.runs} == {"adaptive", "pd"}


@pytest.mark.parametrize("data,message", [
    ({"grid": {"channel": {"forward_delay": [0.1, -1.0]}}},
     "grid channel.forward_delay = -1.0: channel.forward_delay = -1.0: must be"),
    ({"grid": {"channel": {"nope": [1]}}}, "grid channel.nope = 1: channel.nope: unknown key"),
    ({"grid": {"controller": {"law": ["pd", "lqr"]}}}, "grid controller.law = 'lqr'"),
    ({"random": {"n": 3, "controller": {"leakage": {"gauss": [0, 1]}}}}, "random.controller.leakage"),
    ({"random": {"n": 0}}, "random.n = 0"),
    ({"random": {"n": 2, "controller": {"adaptation_gain": {"loguniform": [0.0, 1.0]}}}}, "a > 0"),
    ({"grid": {"channel": {"forward_delay": []}}}, "expected a non-empty list"),
    ({"logs": "some"}, "logs = 'some'"),
    ({"base": "no-such-scenario"}, "base = 'no-such-scenario'"),
    ({"surprise": 1}, "'surprise': unknown sweep key"),
    ({"set": {"channel": {"forward_delay": -3}}}, "with [set]: channel.forward_delay = -3"),
])
def test_bad_specs_are_refused_in_one_line_naming_the_axis_and_value(data, message):
    with pytest.raises(SweepError) as info:
        load_sweep(data={**SHORT, **data} if "set" not in data else data)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_spec_past_max_runs_says_how_many_runs_it_would_make():
    with pytest.raises(SweepError, match="expands to 1,000,000 runs, more than --max-runs 100,000"):
        load_sweep(data={"grid": {"channel": {"forward_delay": [0.0] * 1000},
                                  "controller": {"coupling_gain": [1.0] * 1000}}})


def test_each_row_equals_the_summary_of_the_same_scenario_run_alone(tmp_path):
    sweep = load_sweep(data={**SHORT, "grid": {"controller": {"law": ["adaptive", "pd", "wave"]},
                                               "channel": {"forward_delay": [0.01, 0.05]}}})
    outcome = run_sweep(sweep, tmp_path / "out", jobs=2)
    assert outcome.ran == 6 and outcome.failed == 0
    rows = {row["run"]: row for row in pq.read_table(tmp_path / "out" / "results.parquet").to_pylist()}
    for run in sweep.runs:
        alone = simulate(run.scenario, None, progress=False).summary()
        row = rows[run.key]
        assert row["controller.law"] == run.values["controller.law"]
        assert row["channel.forward_delay"] == run.values["channel.forward_delay"]
        assert row["sync_error.rms.0"] == alone["sync_error"]["rms"][0]
        assert row["tissue.peak_force"] == alone["tissue"]["peak_force"]
        assert row["energy.lowest_net_input"] == alone["energy"]["lowest_net_input"]
        assert row["network.forward.max_age"] == alone["network"]["forward"]["max_age"]
    csv = (tmp_path / "out" / "results.csv").read_text().splitlines()
    assert len(csv) == 7 and csv[0].split(",")[0].strip('"') == "run"


def test_resuming_skips_finished_runs_and_a_changed_spec_is_refused(tmp_path):
    data = {**SHORT, "grid": {"channel": {"forward_delay": [0.0, 0.02, 0.04]}}}
    out = tmp_path / "out"
    first = run_sweep(load_sweep(data=data), out, jobs=1)
    assert (first.ran, first.skipped) == (3, 0)
    again = run_sweep(load_sweep(data=data), out, jobs=1)
    assert (again.ran, again.skipped) == (0, 3)
    with pytest.raises(SweepError, match="another sweep spec"):
        run_sweep(load_sweep(data={**SHORT, "grid": {"channel": {"forward_delay": [0.0, 0.03]}}}), out)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(SweepError, match="not a sweep's folder"):
        run_sweep(load_sweep(data=data), tmp_path / "other")


def test_a_part_left_half_written_is_not_read_and_a_repeated_run_keeps_one_row(tmp_path):
    store = ResultStore(tmp_path, group_rows=2)
    summary = {"status": "ok", "message": "", "sim_time": 1.0, "sync_error": {"rms": [0.1, 0.2]}}
    for index, key in ((0, "a"), (1, "b"), (0, "a"), (2, "c")):
        store.add(summary_row(index, key, summary))
    store.flush()
    assert len(store.part_files()) == 2
    (tmp_path / PARTS / "part-000002.parquet.partial").write_bytes(b"PAR1 killed mid-write")
    assert store.finished() == {"a", "b", "c"}
    table = store.read()
    assert table.column("run").to_pylist() == ["a", "b", "c"]
    assert table.column("sync_error.rms.1").to_pylist() == [0.2, 0.2, 0.2]


def _sweep_cli(*args, **kwargs):
    return subprocess.Popen([sys.executable, "-m", "telesurg", "sweep", *map(str, args), "--no-report"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


LONG_SPEC = """
[set]
simulation.duration = 20.0
[grid]
channel.forward_delay = [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.1, 0.11,
                         0.12, 0.13, 0.14, 0.15, 0.16, 0.17, 0.18, 0.19, 0.2, 0.21, 0.22, 0.23]
controller.coupling_gain = [1.0, 2.0]
"""


def _wait_for_rows(out: Path, n: int, proc, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            if len(ResultStore(out).finished()) >= n:
                return
        except OSError:  # a part renamed away under the glob
            pass
        time.sleep(0.02)


def test_kill_9_then_resume_completes_the_table_without_duplicates_or_gaps(tmp_path):
    path = spec(tmp_path, LONG_SPEC)
    out = tmp_path / "out"
    proc = _sweep_cli(path, "--out", out, "--jobs", "2")
    _wait_for_rows(out, 5, proc)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    killed = len(ResultStore(out).finished())
    assert 0 < killed < 48
    resumed = subprocess.run([sys.executable, "-m", "telesurg", "sweep", path, "--out", out, "--no-report"],
                             capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{killed} already done; 48 in all, " in resumed.stdout  # the whole table, not this invocation
    rows = pq.read_table(out / "results.parquet").to_pylist()
    keys = [r["run"] for r in rows]
    assert len(keys) == len(set(keys)) == 48
    assert {r.key for r in load_sweep(path).runs} == set(keys)


#: Many short runs: they go to forked worker processes (telesurg.sweep.run.SHORT_RUN_STEPS), not threads.
SHORT_SPEC = """
[set]
simulation.duration = 0.05
[random]
n = 40000
controller.coupling_gain = { uniform = [1.0, 10.0] }
"""


@pytest.mark.parametrize("sig,status,text", [(signal.SIGINT, 130, LONG_SPEC), (signal.SIGTERM, 143, LONG_SPEC),
                                             (signal.SIGINT, 130, SHORT_SPEC), (signal.SIGTERM, 143, SHORT_SPEC)],
                         ids=["SIGINT-threads", "SIGTERM-threads", "SIGINT-processes", "SIGTERM-processes"])
def test_a_signal_leaves_a_consistent_table_and_one_line(tmp_path, sig, status, text):
    path = spec(tmp_path, text)
    out = tmp_path / "out"
    proc = _sweep_cli(path, "--out", out, "--jobs", "2")
    _wait_for_rows(out, 3, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == status, err
    assert len(err.strip().splitlines()) == 1 and "interrupted by" in err and "Traceback" not in err
    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert len(rows) == len(ResultStore(out).finished()) and len({r["run"] for r in rows}) == len(rows)


def test_sweep_cli_refuses_bad_input_with_status_2(tmp_path):
    bad = spec(tmp_path, "[grid]\nchannel.forward_delay = [0.1, -2.0]\n")
    proc = subprocess.run([sys.executable, "-m", "telesurg", "sweep", bad], capture_output=True, text=True)
    assert proc.returncode == 2 and len(proc.stderr.splitlines()) == 1
    assert "grid channel.forward_delay = -2.0" in proc.stderr
    proc = subprocess.run([sys.executable, "-m", "telesurg", "sweep", bad, "--max-runs", "1"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "expands to 2 runs, more than --max-runs 1" in proc.stderr


def test_figures_for_a_map_a_line_and_boxes_with_a_league_table(tmp_path):
    from telesurg.sweep.report import draw

    map_dir = tmp_path / "map"
    run_sweep(load_sweep(data={**SHORT, "grid": {"channel": {"forward_delay": [0.0, 0.05]},
                                                 "controller": {"coupling_gain": [1.0, 3000.0]}}}), map_dir)
    report = draw(map_dir)
    assert [p.name for p in report.figures] == ["stability_map.png"]
    rows = pq.read_table(map_dir / "results.parquet").to_pylist()
    assert any(r["status"] == "diverged" for r in rows)  # the huge gain: a cross on the map
    league_dir = tmp_path / "league"
    run_sweep(load_sweep(data={**SHORT, "repeats": 2, "grid": {"channel": {"preset": ["lan", "satellite"]},
                                                               "controller": {"law": ["adaptive", "pd"]}}}),
              league_dir)
    report = draw(league_dir, metric="tissue.peak_force")
    assert [p.name for p in report.figures] == ["boxes.png"]
    assert "| satellite | pd | 2 |" in report.league and "| lan | adaptive | 2 |" in report.league
    line_dir = tmp_path / "line"
    run_sweep(load_sweep(data={**SHORT, "repeats": 2, "set": {"simulation": {"duration": 0.5}, "channel": {
        "jitter": "normal", "jitter_scale": 0.002}}, "grid": {"channel": {"forward_delay": [0.01, 0.03]}}}),
              line_dir)
    assert [p.name for p in draw(line_dir).figures] == ["line.png"]


def test_logs_failed_keeps_exactly_the_failed_runs_logs(tmp_path):
    out = tmp_path / "out"
    sweep = load_sweep(data={**SHORT, "logs": "failed",
                             "grid": {"controller": {"coupling_gain": [1.0, 3000.0]}}})
    run_sweep(sweep, out)
    kept = sorted(p.name for p in (out / "runs").iterdir())
    failed = [r for r in sweep.runs if r.scenario.controller.coupling_gain == 3000.0]
    assert kept == [failed[0].key[:16]]
    summary = json.loads((out / "runs" / kept[0] / "summary.json").read_text())
    assert summary["status"] == "diverged"


@pytest.mark.xdist_group("ray")
@pytest.mark.skipif(os.environ.get("TELESURG_SKIP_RAY") == "1", reason="TELESURG_SKIP_RAY=1")
def test_a_ray_worker_killed_mid_sweep_costs_its_batch_again_and_the_table_is_the_local_one(tmp_path):
    """Ray re-runs the batch a killed worker held (runs are deterministic): no row lost, none twice."""
    import threading

    ray = pytest.importorskip("ray")
    data = {"set": {"simulation": {"duration": 1.0}}, "random": {"n": 1200, "seed": 5, "controller": {
        "coupling_gain": {"uniform": [1.0, 10.0]}}}}
    run_sweep(load_sweep(data=data), tmp_path / "local", jobs=2)
    killed = []
    try:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
        sweep = threading.Thread(target=run_sweep, args=(load_sweep(data=data), tmp_path / "ray"),
                                 kwargs={"ray": None})
        sweep.start()
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not killed and sweep.is_alive():
            workers = ray_batch_workers()
            if workers and ResultStore(tmp_path / "ray").part_files():
                os.kill(workers[0], signal.SIGKILL)
                killed.append(workers[0])
            time.sleep(0.02)
        sweep.join(timeout=300)
    finally:
        ray.shutdown()
    assert killed, "no Ray worker was running a batch once the first rows were in"
    strip = ("wall_seconds", "real_time_factor", "cpu_seconds")
    local, remote = ({r["run"]: {k: v for k, v in r.items() if k not in strip}
                      for r in pq.read_table(tmp_path / name / "results.parquet").to_pylist()}
                     for name in ("local", "ray"))
    assert len(remote) == 1200 and local == remote


@pytest.mark.xdist_group("ray")
@pytest.mark.skipif(os.environ.get("TELESURG_SKIP_RAY") == "1", reason="TELESURG_SKIP_RAY=1")
def test_a_sweep_on_a_local_ray_instance_equals_the_local_sweep(tmp_path):
    ray = pytest.importorskip("ray")
    data = {**SHORT, "grid": {"channel": {"forward_delay": [0.0, 0.03]}, "controller": {"law": ["adaptive", "pd"]}}}
    run_sweep(load_sweep(data=data), tmp_path / "local", jobs=2)
    try:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
        run_sweep(load_sweep(data=data), tmp_path / "ray", ray=None)
    finally:
        ray.shutdown()
    strip = ("wall_seconds", "real_time_factor")
    local = {r["run"]: {k: v for k, v in r.items() if k not in strip}
             for r in pq.read_table(tmp_path / "local" / "results.parquet").to_pylist()}
    remote = {r["run"]: {k: v for k, v in r.items() if k not in strip}
              for r in pq.read_table(tmp_path / "ray" / "results.parquet").to_pylist()}
    assert local == remote


@pytest.mark.xdist_group("ray")
@pytest.mark.parametrize("address,env,message", [
    ("127.0.0.1:1", "", "--ray '127.0.0.1:1': no Ray cluster answers at 127.0.0.1:1"),
    ("ray://127.0.0.1:1", "", "no Ray cluster answers at 127.0.0.1:1"),
    ("nowhere", "", "expected HOST:PORT, ray://HOST:PORT, auto or local"),
    (None, "127.0.0.1:1", "--ray (RAY_ADDRESS='127.0.0.1:1'): no Ray cluster answers at 127.0.0.1:1"),
    ("auto", "", "--ray 'auto': cannot connect (ConnectionError: Could not find any running Ray instance"),
])
def test_a_ray_address_where_nothing_answers_is_refused_before_anything_is_written(tmp_path, monkeypatch,
                                                                                   address, env, message):
    """ray.init retries an address that does not answer for minutes: the sweep probes it first."""
    pytest.importorskip("ray")
    monkeypatch.setenv("RAY_ADDRESS", env) if env else monkeypatch.delenv("RAY_ADDRESS", raising=False)
    ray_args = ["--ray"] + ([address] if address else [])
    status, _, err = cli("sweep", "tissue-stiffness", *ray_args, "--out", tmp_path / "out")
    assert status == 2
    one_line(err, message)
    assert not (tmp_path / "out").exists()


def test_a_preset_axis_over_a_base_that_writes_every_key_sets_that_network():
    """The named `paper` writes every key out; a preset on an axis still fills its network's keys
    (those [set] gives stay)."""
    sweep = load_sweep(data={**SHORT, "base": "paper", "grid": {"channel": {"preset": ["none", "satellite"]}}})
    none, satellite = (r.scenario.channel for r in sweep.runs)
    assert none.forward_delay == 0.1 and (satellite.forward_delay, satellite.jitter) == (0.3, "normal")
    kept = load_sweep(data={"base": "paper", "set": {"simulation": {"duration": 0.5},
                                                     "channel": {"forward_delay": 0.2}},
                            "grid": {"channel": {"preset": ["satellite"]}}}).runs[0].scenario.channel
    assert (kept.forward_delay, kept.backward_delay) == (0.2, 0.3)


def test_a_misspelled_sweep_name_lists_the_shipped_ones(tmp_path):
    status, _, err = cli("sweep", "law-leage", "--out", tmp_path / "out")
    assert status == 2
    one_line(err, "law-leage: no such sweep spec (shipped: delay-gain-map, dvrk-pf-stability, law-league, "
             "passivity-league, pd-stability-map, tissue-stiffness)")


def test_the_closing_line_counts_this_invocation_then_the_whole_table():
    from telesurg.sweep.cli import sweep_line
    from telesurg.sweep.run import SweepOutcome

    resumed = SweepOutcome(Path("d"), total=88, skipped=38, ran=50, failed=14, failed_in_all=22, wall_seconds=1.5,
                           sim_seconds=1000.0)
    assert sweep_line(resumed) == "50 runs in 1.5 s (667x real time), 14 of them not ok; 38 already done; " \
                                  "88 in all, 22 not ok"
    one = SweepOutcome(Path("d"), total=1, skipped=0, ran=1, failed=0, failed_in_all=0, wall_seconds=2.0,
                       sim_seconds=20.0)
    assert sweep_line(one) == "1 run in 2.0 s (10x real time), 0 of them not ok; 1 in all, 0 not ok"


def test_a_sweep_of_psm_runs_keeps_every_joint_and_its_metric_is_over_all_of_them(tmp_path):
    """Axes over the new keys (friction, the arms' network) on a 7-joint base: a column per joint, equal to
    the lone run's summary, and the report's sync_rms the RMS over all seven (not planar2's first two)."""
    from telesurg.sweep.report import derived_definition, load_results

    sweep = load_sweep(data={"base": "psm-palpation", "set": {"simulation": {"duration": 1.0}},
                             "grid": {"tissue": {"friction": [0.0, 0.5]}}})
    outcome = run_sweep(sweep, tmp_path / "out", jobs=1)
    assert outcome.ran == 2 and outcome.failed == 0
    _, columns = load_results(tmp_path / "out")
    rows = {row["run"]: row for row in pq.read_table(tmp_path / "out" / "results.parquet").to_pylist()}
    for i, run in enumerate(columns["run"]):
        alone = simulate(next(r.scenario for r in sweep.runs if r.key == run), None, progress=False).summary()
        rms = alone["sync_error"]["rms"]
        assert [rows[run][f"sync_error.rms.{j}"] for j in range(7)] == rms
        assert columns["sync_rms"][i] == pytest.approx(np.sqrt(np.mean(np.square(rms))), rel=1e-15)
    assert derived_definition("sync_rms", columns) == "RMS sync error over the 7 joints (rad; m for a slide joint)"


def test_the_league_ranks_the_passivity_violation_where_laws_keep_books(tmp_path):
    """A law without a book (adaptive) has n/a and ranks after those with one; the networks keep the
    axis's order, not the alphabet's."""
    from telesurg.sweep.report import draw

    sweep = load_sweep(data={**SHORT, "grid": {"controller": {"law": ["adaptive", "tdpa", "pd"]},
                                               "network": {"cases": {"slow": {"channel.forward_delay": 0.2},
                                                                     "fast": {"channel.forward_delay": 0.0}}}}})
    run_sweep(sweep, tmp_path / "out", jobs=1)
    league = draw(tmp_path / "out").league
    lines = [line for line in league.splitlines() if line.startswith("| slow") or line.startswith("| fast")]
    assert "passivity violation (J)" in league.splitlines()[0]
    assert [line.split(" | ")[0] for line in lines] == ["| slow"] * 3 + ["| fast"] * 3
    cells = {tuple(c.strip() for c in line.split("|")[1:3]): line.split("|") for line in lines}
    assert cells[("slow", "adaptive")][9].strip() == "n/a" and cells[("slow", "adaptive")][10].strip() == "3"
    assert float(cells[("slow", "tdpa")][9]) <= 1e-12 and cells[("slow", "tdpa")][10].strip() == "1"
