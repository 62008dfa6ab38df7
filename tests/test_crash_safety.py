"""Logs that survive: kill -9 loses at most the last flush interval, SIGTERM finishes the file,
``telesurg check`` and ``--recover``, and ``--from`` re-runs a log's exact scenario."""

import hashlib
import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from telesurg.mcapcheck import inspect_log, logged_scenario
from telesurg.mcaplog import FLUSH_INTERVAL, STATE_TOPIC, read_state_log
from telesurg.provenance import scenario_hash
from telesurg.runner import simulate
from telesurg.scenario import load_scenario

RATE = 4.0  # sim s per wall s for the paced child runs
LOG_PERIOD = 0.01  # s, /telesurg/state at the default 100 Hz


def _paced_child(out: Path) -> tuple[subprocess.Popen, float]:
    """A paced 60 s run in a child process, and the wall time its pacing started (within pipe latency)."""
    proc = subprocess.Popen([sys.executable, "-m", "telesurg", "run", "--realtime", str(RATE),
                             "--set", "simulation.duration=60", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    import selectors

    selector = selectors.DefaultSelector()
    selector.register(proc.stdout, selectors.EVENT_READ)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and selector.select(deadline - time.monotonic()):
        if proc.stdout.readline().startswith("pacing at"):
            return proc, time.monotonic()
    proc.kill()
    raise AssertionError(f"the child never started pacing: {proc.communicate(timeout=10)}")


def _state_times(path: Path) -> np.ndarray:
    return read_state_log(path).t


def test_kill_9_loses_at_most_the_last_flush_interval(tmp_path):
    out = tmp_path / "killed"
    proc, started = _paced_child(out)
    try:
        time.sleep(2.6)
        killed_at = time.monotonic()
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    report = inspect_log(out)
    assert not report.complete and report.chunks >= 3  # it flushed while running
    t = _state_times(out)
    # Every message from t = 0 on, none missing, up to the last flush.
    np.testing.assert_allclose(t, np.arange(len(t)) * LOG_PERIOD, rtol=0, atol=1e-9)
    # Pacing keeps sim time at most RATE x (wall time since pacing began) ahead, so
    # the run had reached at most `reached` when killed; the margin covers scheduling.
    reached = RATE * (killed_at - started) + LOG_PERIOD
    lost = reached - t[-1]
    print(f"kill -9 at sim t <= {reached:.2f} s: recovered {len(t)} state messages up to "
          f"{t[-1]:.2f} s, lost <= {lost:.2f} s of sim time ({lost / RATE:.2f} s of wall time)")
    assert t[-1] > 4.0
    assert lost <= RATE * (FLUSH_INTERVAL + 0.3)

    check = subprocess.run([sys.executable, "-m", "telesurg", "check", str(out), "--recover"],
                           capture_output=True, text=True, timeout=60)
    assert check.returncode == 0, check.stderr
    assert "INCOMPLETE" in check.stdout and f"{len(t):,}" in check.stdout
    copy = out / "run.recovered.mcap"
    assert inspect_log(copy).complete and inspect_log(copy).messages == report.messages
    with open(copy, "rb") as f:
        assert make_reader(f).get_summary() is not None
    np.testing.assert_array_equal(_state_times(copy), t)
    assert logged_scenario(copy) == logged_scenario(out)
    again = subprocess.run([sys.executable, "-m", "telesurg", "check", str(out)],
                           capture_output=True, text=True, timeout=60)
    assert again.returncode == 1  # still incomplete: check alone never changes the file


def test_sigterm_finishes_the_log_and_exits_non_zero_saying_where_it_is(tmp_path):
    out = tmp_path / "term"
    proc, _ = _paced_child(out)
    try:
        time.sleep(0.8)
        proc.terminate()
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 143
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert re.fullmatch(r"telesurg: run interrupted by SIGTERM at t = [\d.]+ s; its log is complete: \S+",
                        lines[0]) and str(out / "run.mcap") in lines[0]
    with open(out / "run.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.chunk_indexes
    assert inspect_log(out).complete
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    check = subprocess.run([sys.executable, "-m", "telesurg", "check", str(out)],
                           capture_output=True, text=True, timeout=60)
    assert check.returncode == 0 and "complete MCAP log" in check.stdout


def test_from_reruns_the_logged_scenario_bit_for_bit(tmp_path):
    scenario = load_scenario(None, ["simulation.duration=2", 'simulation.integrator="rk4"',
                                    "channel.forward_delay=0.2", 'tissue.contact="unilateral"',
                                    "tissue.surface_offset=0.01", "master.m2=3.7"])
    simulate(scenario, tmp_path / "a", progress=False)
    source = tmp_path / "a" / "run.mcap"
    proc = subprocess.run([sys.executable, "-m", "telesurg", "run", "--from", str(source),
                           "--out", str(tmp_path / "b")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr

    def state(run):
        with open(run / "run.mcap", "rb") as f:
            reader = make_reader(f)
            meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
            return meta, [(m.log_time, m.data) for _, _, m in reader.iter_messages(topics=[STATE_TOPIC])]

    (meta_a, a), (meta_b, b) = state(tmp_path / "a"), state(tmp_path / "b")
    assert len(a) == 201 and a == b  # every /telesurg/state message (2 s at 100 Hz, and t = 2 s)
    assert meta_a["scenario"] == meta_b["scenario"]
    assert meta_a["scenario"]["sha256"] == scenario_hash(scenario)
    assert hashlib.sha256(meta_a["scenario"]["json"].encode()).hexdigest() == scenario_hash(scenario)


def test_metadata_carries_versions_platform_and_the_commit_when_there_is_one(tmp_path):
    import platform

    import telesurg

    simulate(load_scenario(None, ["simulation.duration=0.1"]), tmp_path, progress=False)
    versions = read_state_log(tmp_path).metadata["versions"]
    assert versions["platform"] == platform.platform() and versions["python"] == platform.python_version()
    for package in ("mujoco", "numpy", "foxglove-sdk", "mcap"):
        assert re.match(r"\d+\.\d+", versions[package]), package
    package = Path(telesurg.__file__).resolve().parent
    if (package.parent / ".git").exists() or (package / "_build_git.json").is_file():  # a checkout, or
        assert re.fullmatch(r"[0-9a-f]{40}", versions["git_commit"])               # installed from one
        assert versions["git_dirty"] in ("true", "false")
    else:
        assert "git_commit" not in versions


def test_from_refuses_what_it_cannot_rerun(tmp_path):
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file")
    for args in (["--from", str(tmp_path / "absent.mcap")], ["--from", str(tmp_path / "junk.mcap")],
                 ["--from", str(tmp_path / "junk.mcap"), "scenario.toml"], ["--port", "1"],
                 ["--realtime", "0"]):
        proc = subprocess.run([sys.executable, "-m", "telesurg", "run", *args, "--out", str(tmp_path / "o")],
                              capture_output=True, text=True, timeout=60)
        assert proc.returncode == 2, (args, proc.stderr)
        assert len(proc.stderr.strip().splitlines()) == 1 and proc.stderr.startswith("telesurg: error: ")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("content,status", [(None, 2), (b"not an mcap file", 1)])
def test_check_refuses_missing_and_unreadable_files_in_one_line(tmp_path, content, status):
    path = tmp_path / "x.mcap"
    if content is not None:
        path.write_bytes(content)
    proc = subprocess.run([sys.executable, "-m", "telesurg", "check", str(path)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == status
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr


def test_recover_refuses_what_it_cannot_do(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "run"
    run = [sys.executable, "-m", "telesurg"]
    subprocess.run([*run, "run", "--set", "simulation.duration=0.5", "--out", str(out)], check=True,
                   capture_output=True, timeout=120)
    log = out / "run.mcap"
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(_prefix(log, "Metadata"))  # the header alone
    for args, status, message in (
        ([str(empty), "--recover", str(tmp_path / "r.mcap")], 1, "nothing to recover"),
        ([str(log), "--recover", str(tmp_path)], 2, "--recover"),
        ([str(log), "--recover", str(log)], 2, "would overwrite"),
        ([str(log), "--recover", str(tmp_path / "no" / "such.mcap")], 2, "existing directory"),
    ):
        proc = subprocess.run([*run, "check", *args], capture_output=True, text=True, timeout=60)
        assert proc.returncode == status, proc.stderr
        assert message in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "r.mcap").exists()


def test_a_log_killed_before_its_first_sample_recovers_its_scenario(tmp_path):
    """Header, metadata and model are flushed first: a copy of them is a complete log --from re-runs."""
    import subprocess
    import sys

    from telesurg.mcapcheck import inspect_log

    out = tmp_path / "run"
    subprocess.run([sys.executable, "-m", "telesurg", "run", "--set", "simulation.duration=0.5", "--out",
                    str(out), "--no-scene"], check=True, capture_output=True, timeout=120)
    early = tmp_path / "early.mcap"
    early.write_bytes(_prefix(out / "run.mcap", "Chunk"))
    proc = subprocess.run([sys.executable, "-m", "telesurg", "check", str(early), "--recover",
                           str(tmp_path / "r.mcap")], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "recovered 0 messages" in proc.stdout and inspect_log(tmp_path / "r.mcap").complete
    rerun = subprocess.run([sys.executable, "-m", "telesurg", "run", "--from", str(tmp_path / "r.mcap"), "--out",
                            str(tmp_path / "again"), "--no-scene"], capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr


def _prefix(path, record_type: str) -> bytes:
    """The file's bytes before its first record of this type (e.g. "Chunk": header, metadata, model)."""
    from mcap.stream_reader import StreamReader

    data = path.read_bytes()
    with open(path, "rb") as f:
        end = 0
        for record in StreamReader(f, skip_magic=False, emit_chunks=True).records:
            if type(record).__name__ == record_type:
                return data[:end]
            end = f.tell()
    raise AssertionError(f"{path} has no {record_type} record")
