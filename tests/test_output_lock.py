"""One owner per output folder: a second run, sweep or render on a folder in use exits 2 with one line.

Real processes (``python -m telesurg``). The first is frozen with SIGSTOP once it holds the lock, so the
second always meets a folder in use, whatever the machine's speed; SIGCONT lets it finish.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from _cli import cli, telesurg

from telesurg.outputs import LOCK_NAME, LockError, output_lock

SHORT = "simulation.duration=0.3"
HOLDER = ("import sys, time\nfrom telesurg.outputs import output_lock\n"
          "with output_lock(sys.argv[1]):\n    print('held', flush=True)\n    time.sleep(600)\n")


def _start(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "telesurg", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _wait_for_lock(folder: Path, proc: subprocess.Popen, timeout: float = 90) -> None:
    """Until proc holds folder's lock (its pid in the lock file)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if (folder / LOCK_NAME).read_text().strip() == str(proc.pid):
                return
        except FileNotFoundError:
            pass
        if proc.poll() is not None:
            raise AssertionError(f"exited {proc.returncode} before locking {folder}: {proc.communicate()}")
        time.sleep(0.02)
    proc.kill()
    raise AssertionError(f"{folder} not locked within {timeout} s")


def _second_while_first_holds(folder: Path, first: subprocess.Popen, *second: str) -> subprocess.CompletedProcess:
    """Run ``telesurg SECOND`` while ``first`` holds folder's lock (frozen); then let first go on."""
    _wait_for_lock(folder, first)
    os.kill(first.pid, signal.SIGSTOP)
    try:
        proc = telesurg(*second)
    finally:
        os.kill(first.pid, signal.SIGCONT)
    return proc


def _in_use(proc: subprocess.CompletedProcess, shown: str, pid: int) -> None:
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == ""
    assert proc.stderr == f"telesurg: error: {shown} is in use by another telesurg process (pid {pid})\n"


def _finish(proc: subprocess.Popen) -> str:
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    return out


@pytest.fixture(scope="module")
def video_run(tmp_path_factory, gl_backend) -> tuple[Path, subprocess.CompletedProcess]:
    """``run --video``: it renders into the folder its own run holds, in one process."""
    out = tmp_path_factory.mktemp("lock") / "vid"
    return out, telesurg("run", "--set", SHORT, "--out", out, "--video", env={"MUJOCO_GL": gl_backend})


def test_a_second_run_on_a_folder_in_use_exits_2_and_the_first_run_is_intact(tmp_path):
    out = tmp_path / "conc"
    first = _start("run", "--set", "simulation.duration=0.6", "--out", out, "--no-progress")
    second = _second_while_first_holds(out, first, "run", "--set", "simulation.duration=0.2", "--out", out)
    _in_use(second, str(out), first.pid)
    assert f"wrote {out / 'run.mcap'}" in _finish(first)
    assert sorted(p.name for p in out.iterdir()) == ["run.mcap", "summary.json"]  # the lock file went too
    assert json.loads((out / "summary.json").read_text())["sim_time"] == pytest.approx(0.6)
    status, stdout, stderr = cli("check", out)
    assert status == 0 and "complete" in stdout.lower(), stdout + stderr


def test_a_second_sweep_on_a_folder_in_use_exits_2_and_the_first_sweep_is_intact(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text("[set.simulation]\nduration = 0.3\n[grid.channel]\nforward_delay = [0.0, 0.1]\n")
    out = tmp_path / "sw"
    first = _start("sweep", spec, "--out", out, "--jobs", "1", "--no-report", "--no-progress")
    second = _second_while_first_holds(out, first, "sweep", spec, "--out", out, "--jobs", "1", "--no-report")
    _in_use(second, str(out), first.pid)
    assert "2 runs in" in _finish(first)
    assert not (out / LOCK_NAME).exists()
    assert pq.read_table(out / "results.parquet").column("status").to_pylist() == ["ok", "ok"]


def test_a_second_render_into_a_folder_in_use_exits_2(video_run, tmp_path):
    log_dir = video_run[0]
    videos = tmp_path / "videos"
    first = _start("render", log_dir, "--out", videos / "a.mp4", "--no-progress")
    second = _second_while_first_holds(videos, first, "render", log_dir, "--out", videos / "b.mp4")
    _in_use(second, str(videos), first.pid)
    _finish(first)
    assert sorted(p.name for p in videos.iterdir()) == ["a.mp4"]


def test_a_lock_file_left_by_a_killed_process_is_taken_over(tmp_path):
    out = tmp_path / "stale"
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(out)], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    holder.kill()  # SIGKILL: no clean-up ran, the lock file stays; the kernel released the flock
    holder.wait()
    assert (out / LOCK_NAME).read_text().strip() == str(holder.pid)
    proc = telesurg("run", "--set", SHORT, "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == ["run.mcap", "summary.json"]


def test_run_video_renders_into_the_folder_its_run_holds(video_run):
    out, proc = video_run
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == ["run.mcap", "summary.json", "video.mp4"]


def test_the_api_raises_on_a_folder_in_use_and_writes_nothing(tmp_path):
    import telesurg.api

    out = tmp_path / "api"
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        message = f"{out} is in use by another telesurg process (pid {holder.pid})"
        with pytest.raises(LockError) as caught:
            telesurg.api.run("paper", out, overrides={"simulation.duration": 0.2})
        assert str(caught.value) == message and isinstance(caught.value, ValueError)
        with pytest.raises(LockError, match="is in use by another telesurg process"):
            telesurg.api.sweep({"set": {"simulation": {"duration": 0.2}},
                                "grid": {"channel": {"forward_delay": [0.0]}}}, out)
        assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]
    finally:
        holder.kill()
        holder.wait()


def test_the_lock_is_reentrant_in_one_process_and_released_at_the_end(tmp_path):
    out = tmp_path / "nested"
    with output_lock(out), output_lock(out / "."), output_lock(str(out)):
        assert (out / LOCK_NAME).read_text().strip() == str(os.getpid())
    assert list(out.iterdir()) == []
