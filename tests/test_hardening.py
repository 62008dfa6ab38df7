"""Issue 12's table, one test (or more) per row: every command as robust as ``run``.

Each test reproduces the input of its row and checks the new behaviour: the exit status, stderr as
exactly one line without a traceback, and what is (not) left on disk.
"""

from __future__ import annotations

import os
import random
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from _cli import cli, one_line, telesurg

from telesurg.mcapcheck import inspect_log, logged_scenario
from telesurg.outputs import (
    OutputError,
    atomic_path,
    check_output_dir,
    check_output_file,
    remove_stale,
    short,
)
from telesurg.runner import simulate
from telesurg.scenario import ScenarioError, load_scenario


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A finished 1 s run of the paper scenario."""
    out = tmp_path_factory.mktemp("run")
    assert simulate(load_scenario(None, ["simulation.duration=1"]), out, progress=False).status == "ok"
    return out


@pytest.fixture
def a_file(tmp_path):
    path = tmp_path / "a_file"
    path.write_text("keep me\n")
    return path


def _bad_outs(a_file: Path) -> list[tuple[Path, str]]:
    return [(a_file, "exists and is not a directory"), (Path("/proc/x"), "cannot write in /proc"),
            (a_file / "r", "is not a directory")]


def _no_partials(root: Path) -> None:
    assert not list(root.glob("**/*.partial")), list(root.glob("**/*.partial"))


# --- rows 1, 2, 9: every command checks its output path before work starts --------------------------


@pytest.mark.parametrize("which", [0, 1, 2])
def test_report_refuses_an_out_it_cannot_use_in_one_line(run_dir, a_file, which):
    out, words = _bad_outs(a_file)[which]
    status, stdout, stderr = cli("report", run_dir, "--out", out)
    assert status == 2 and stdout == ""
    one_line(stderr, "error: --out", words)
    assert a_file.read_text() == "keep me\n" and not (run_dir / "report").exists()


@pytest.mark.parametrize("which", [0, 1])
def test_reproduce_refuses_an_out_it_cannot_use_in_one_line(a_file, which):
    out, words = _bad_outs(a_file)[which]
    proc = telesurg("reproduce", "--out", out, timeout=60)
    assert proc.returncode == 2 and proc.stdout == ""
    one_line(proc.stderr, "error: --out", words)
    assert a_file.read_text() == "keep me\n"


@pytest.mark.parametrize("which", [2, 1])
def test_run_refuses_an_out_it_cannot_use_with_status_2_before_running(a_file, tmp_path, which):
    out, words = _bad_outs(a_file)[which]
    status, stdout, stderr = cli("run", "--set", "simulation.duration=0.1", "--out", out)
    assert status == 2 and stdout == ""  # nothing ran: a run prints where its files are
    one_line(stderr, "error: --out", words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_output_checks_create_nothing(tmp_path):
    target = tmp_path / "a" / "b" / "c"
    assert check_output_dir(target) == target and not (tmp_path / "a").exists()
    assert check_output_file(tmp_path / "x" / "v.mp4", suffixes=(".mp4",)).name == "v.mp4"
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(OutputError, match="must end in .mp4"):
        check_output_file(tmp_path / "v.avi", suffixes=(".mp4",))


def test_atomic_path_leaves_the_old_file_or_the_new_one_never_a_partial(tmp_path):
    final = tmp_path / "f.txt"
    final.write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(final) as partial:
            partial.write_text("half")
            raise KeyboardInterrupt
    assert final.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]
    with atomic_path(final) as partial:
        partial.write_text("new")
    assert final.read_text() == "new" and sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]


# --- rows 3-5: signals during reproduce ----------------------------------------------------------------

#: A child `telesurg reproduce` that signals itself at a chosen moment, so the test hits the phase it
#: means to every time: the real handlers, the real exit status, the real files.
_DRIVER = textwrap.dedent("""
    import os, signal, sys
    import matplotlib.figure
    from telesurg import mcaplog
    from telesurg.cli import main

    out, where, signame = sys.argv[1], sys.argv[2], sys.argv[3]
    signum = getattr(signal, signame)
    count = {"n": 0}

    def hit(target):
        count["n"] += 1
        return count["n"] == target

    if where.startswith("write:"):  # after N state/pose writes of the run whose directory ends so
        run_name, n = where[6:].rsplit(":", 1)
        original_write = mcaplog.StateLogWriter.write
        def write(self, sample, final=False):
            original_write(self, sample, final)
            if self.path.parent.name == run_name and hit(int(n)):
                os.kill(os.getpid(), signum)
        mcaplog.StateLogWriter.write = write
    elif where.startswith("savefig:"):  # once the Nth figure is on disk under its temporary name
        n = int(where[8:])
        original_savefig = matplotlib.figure.Figure.savefig
        def savefig(self, *args, **kwargs):
            original_savefig(self, *args, **kwargs)
            if hit(n):
                os.kill(os.getpid(), signum)
        matplotlib.figure.Figure.savefig = savefig
    elif where.startswith("open:"):  # as the log of the named run is opened, before the run's try
        run_name = where[5:]
        original_flush = mcaplog.StateLogWriter.flush
        def flush(self):
            original_flush(self)
            if self.path.parent.name == run_name and hit(1):
                os.kill(os.getpid(), signum)
        mcaplog.StateLogWriter.flush = flush
    sys.exit(main(["reproduce", "--out", out]))
""")


def _reproduce_signalled(out: Path, where: str, signame: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", _DRIVER, str(out), where, signame],
                          capture_output=True, text=True, timeout=180)


def _every_log_complete(out: Path) -> list[Path]:
    logs = sorted(out.glob("**/run.mcap"))
    for log in logs:
        assert inspect_log(log).complete, log
    return logs


def test_sigint_while_reproduce_simulates_exits_130_in_one_line_with_no_partial_files(tmp_path):
    out = tmp_path / "repro"
    proc = _reproduce_signalled(out, "write:paper:300", "SIGINT")
    assert proc.returncode == 130
    one_line(proc.stderr, "reproduce interrupted by SIGINT while running paper", "no report was written")
    assert not (out / "report.md").exists()
    _no_partials(out)
    assert _every_log_complete(out) == [out / "paper" / "run.mcap"]  # finished by the run, as `run` does


def _sweep_run_name(delay: float) -> str:
    """The folder reproduce's delay sweep keeps this delay's log in (runs/<scenario hash>)."""
    from telesurg.report import delay_sweep

    return next(r.key[:16] for r in delay_sweep().runs if r.values["delay"] == delay)


def test_sigterm_during_the_sweep_finishes_or_removes_every_log(tmp_path):
    """The runs in flight finish (their logs complete), no new one starts, no report is written."""
    out = tmp_path / "repro"
    proc = _reproduce_signalled(out, f"write:{_sweep_run_name(0.1)}:500", "SIGTERM")
    assert proc.returncode == 143
    one_line(proc.stderr, "reproduce interrupted by SIGTERM while running the delay sweep")
    assert not (out / "report.md").exists()
    assert not list(out.glob("*.png"))  # the paper's figures went with the report they belong to
    _no_partials(out)
    logs = _every_log_complete(out)
    assert out / "sweep" / "runs" / _sweep_run_name(0.1) / "run.mcap" in logs and out / "paper" / "run.mcap" in logs
    assert len(logs) < 1 + 5  # the sweep stopped: not every delay ran


def test_a_signal_as_a_sweep_log_is_opened_leaves_no_unfinished_log(tmp_path):
    """The signal lands as a sweep run opens its log: that run finishes on its thread, its log complete."""
    out = tmp_path / "repro"
    proc = _reproduce_signalled(out, f"open:{_sweep_run_name(0.0)}", "SIGTERM")
    assert proc.returncode == 143
    one_line(proc.stderr, "reproduce interrupted by SIGTERM while running the delay sweep")
    logs = _every_log_complete(out)
    assert out / "paper" / "run.mcap" in logs
    _no_partials(out)


def test_sigint_while_reproduce_draws_figures_leaves_no_figure_and_no_report(tmp_path):
    out = tmp_path / "repro"
    out.mkdir()
    (out / "report.md").write_text("an earlier reproduction\n")  # stale: it must not survive either
    (out / "fig4_positions.svg").write_text("<svg/>")
    (out / "notes.txt").write_text("mine\n")
    proc = _reproduce_signalled(out, "savefig:3", "SIGINT")
    assert proc.returncode == 130
    one_line(proc.stderr, "reproduce interrupted by SIGINT while drawing the paper run's figures")
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "paper"]
    _every_log_complete(out)


def test_sigint_while_report_draws_leaves_no_report(run_dir, tmp_path):
    driver = _DRIVER.replace('main(["reproduce", "--out", out])',
                             'main(["report", sys.argv[4], "--out", out])')
    out = tmp_path / "rep"
    proc = subprocess.run([sys.executable, "-c", driver, str(out), "savefig:2", "SIGINT", str(run_dir)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 130
    one_line(proc.stderr, "report interrupted by SIGINT; no report was written")
    assert list(out.iterdir()) == []


# --- rows 6-8: scenario files that are not regular UTF-8 text -----------------------------------------


def test_a_symlink_loop_as_the_scenario_is_refused_in_one_line(tmp_path):
    (tmp_path / "a.toml").symlink_to(tmp_path / "b.toml")
    (tmp_path / "b.toml").symlink_to(tmp_path / "a.toml")
    with pytest.raises(ScenarioError, match="cannot read it"):
        load_scenario(tmp_path / "a.toml")
    status, _, stderr = cli("run", tmp_path / "a.toml", "--out", tmp_path / "o")
    assert status == 2
    one_line(stderr, "a.toml: cannot read it")
    assert not (tmp_path / "o").exists()


def test_a_fifo_as_the_scenario_is_refused_without_opening_it(tmp_path):
    fifo = tmp_path / "s.toml"
    os.mkfifo(fifo)
    proc = telesurg("scenario", fifo, timeout=30)  # opening a FIFO with no writer would block forever
    assert proc.returncode == 2
    one_line(proc.stderr, "is a FIFO, expected a .toml scenario file")
    with pytest.raises(ScenarioError, match="is a device"):
        load_scenario("/dev/zero")


def test_a_utf8_bom_is_accepted_and_utf16_is_named(tmp_path):
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf[channel]\nforward_delay = 0.2\n")
    assert load_scenario(bom).channel.forward_delay == 0.2
    status, stdout, _ = cli("scenario", bom)
    assert status == 0 and "forward_delay = 0.2" in stdout
    wide = tmp_path / "wide.toml"
    wide.write_text("[channel]\nforward_delay = 0.2\n", encoding="utf-16")
    status, _, stderr = cli("scenario", wide)
    assert status == 2
    one_line(stderr, "UTF-16", "save it as UTF-8")


# --- row 10: long values are shortened ------------------------------------------------------------------


def test_a_200000_character_value_gives_a_short_line(tmp_path):
    f = tmp_path / "long.toml"
    f.write_text('[simulation]\nintegrator = "' + "x" * 200_000 + '"\n')
    proc = telesurg("scenario", f, timeout=60)
    assert proc.returncode == 2
    line = one_line(proc.stderr, "simulation.integrator", "(200,000 characters)", "allowed values are",
                    limit=250)
    assert line.count("x") < 100
    for overrides in (["tissue.contact=" + "y" * 200_000], ["simulation." + "k" * 200_000 + "=1"],
                      ["z" * 200_000], ["master.q0=[" + "1, " * 50_000 + "1]"]):
        with pytest.raises(ScenarioError) as info:
            load_scenario(None, overrides)
        assert len(str(info.value)) < 250 and "\n" not in str(info.value)
    assert short("x" * 10) == "'xxxxxxxxxx'"


# --- row 11: check tells corrupt from unfinished --------------------------------------------------------


def test_check_calls_a_complete_file_with_flipped_bytes_corrupt_not_unfinished(run_dir, tmp_path):
    data = bytearray((run_dir / "run.mcap").read_bytes())
    rng = random.Random(12)
    for _ in range(200):
        i = rng.randrange(len(data))
        data[i] ^= 1 << rng.randrange(8)
    flipped = tmp_path / "flipped.mcap"
    flipped.write_bytes(bytes(data))
    status, stdout, stderr = cli("check", flipped)
    assert status == 1
    assert "CORRUPT" in stdout and "INCOMPLETE" not in stdout and "did not finish" not in stdout
    one_line(stderr, "corrupt")
    assert inspect_log(flipped).condition == "corrupt"


@pytest.mark.parametrize("seed", range(8))
def test_one_flipped_byte_in_a_complete_file_is_corrupt_or_harmless(run_dir, tmp_path, seed):
    data = bytearray((run_dir / "run.mcap").read_bytes())
    rng = random.Random(seed)
    i = rng.randrange(8, len(data) - 8)  # the magic at either end aside
    data[i] ^= 1 << rng.randrange(8)
    path = tmp_path / "one.mcap"
    path.write_bytes(bytes(data))
    try:
        report = inspect_log(path)
    except Exception as exc:  # the header itself: not an MCAP file at all
        assert i < 64, (i, exc)
        return
    assert report.condition in ("corrupt", "complete"), (i, report.condition, report.stopped_by)


def test_check_calls_a_cut_file_unfinished(run_dir, tmp_path):
    data = (run_dir / "run.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) - 100])
    status, stdout, stderr = cli("check", cut)
    assert status == 1 and "INCOMPLETE" in stdout and "CORRUPT" not in stdout
    one_line(stderr, "incomplete: the writer did not finish", "--recover")
    assert inspect_log(cut).condition == "unfinished"


# --- row 12: MUJOCO_GL=glfw without a display -----------------------------------------------------------


def test_glfw_without_a_display_is_refused_in_the_probe_line(run_dir, tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = "glfw"
    proc = subprocess.run([sys.executable, "-m", "telesurg", "render", str(run_dir), "--out",
                           str(tmp_path / "v.mp4")], capture_output=True, text=True, timeout=120, env=env)
    if proc.returncode == 0:
        pytest.skip("GLFW makes a context here without a display")
    assert proc.returncode == 1
    one_line(proc.stderr, "MUJOCO_GL=glfw cannot create an OpenGL context here", "GLFW")
    assert list(tmp_path.iterdir()) == []


# --- row 13: a closed stdout ------------------------------------------------------------------------------


@pytest.mark.parametrize("command", [["scenario", "--reference"], ["check", "RUN"]])
def test_a_closed_stdout_exits_141_quietly(run_dir, command):
    args = [str(run_dir) if a == "RUN" else a for a in command]
    proc = subprocess.Popen([sys.executable, "-m", "telesurg", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()  # like `| head` that has already exited: every write fails with EPIPE
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 141, stderr
    assert stderr == b""


# --- row 14: report on runs that cannot speak to the claims ------------------------------------------------


def _report_md(status, stdout, out: Path) -> str:
    assert status == 0, stdout
    return (out / "report.md").read_text()


def test_report_on_a_run_that_diverged_after_4_ms_says_so_and_gives_no_verdict(tmp_path):
    scenario = load_scenario(None, ["controller.coupling_gain=3000", "simulation.timestep=0.002",
                                    "simulation.log_rate=500"])
    result = simulate(scenario, tmp_path / "div", progress=False)
    assert result.status == "diverged" and "t = 0.004 s" in result.message
    status, stdout, stderr = cli("report", tmp_path / "div")
    assert stderr == "" and "note: the run did not finish (diverged at t = 0.004 s" in stdout
    text = _report_md(status, stdout, tmp_path / "div" / "report")
    assert "did not finish (diverged at t = 0.004 s" in text.split("\n| claim")[0]
    assert "**agrees**" not in text and "**differs**" not in text and text.count("**n/a**") == 5


def test_report_without_summary_json_still_sees_the_run_ended_early(tmp_path):
    scenario = load_scenario(None, ["controller.coupling_gain=3000", "simulation.timestep=0.002",
                                    "simulation.log_rate=500"])
    simulate(scenario, tmp_path / "div", progress=False)
    (tmp_path / "div" / "summary.json").unlink()
    status, stdout, _ = cli("report", tmp_path / "div", "--out", tmp_path / "r")
    text = _report_md(status, stdout, tmp_path / "r")
    assert "its log ends at t = 0.002 s of 20 s: it diverged, failed or was interrupted" in text
    assert "**agrees**" not in text and text.count("**n/a**") == 5


def test_report_on_a_too_short_run_marks_the_claims_na(run_dir, tmp_path):
    status, stdout, _ = cli("report", run_dir, "--out", tmp_path / "r")
    text = _report_md(status, stdout, tmp_path / "r")
    assert "lasts 1 s, and a claim needs at least 8 s" in text
    assert text.count("**n/a**") == 5 and "**agrees**" not in text


def test_report_on_a_run_that_starts_synchronised_does_not_divide_by_zero(tmp_path):
    scenario = load_scenario(None, ["simulation.duration=8", "slave.q0=[0.3, 0.2]"])
    simulate(scenario, tmp_path / "sync", progress=False)
    status, stdout, stderr = cli("report", tmp_path / "sync")
    text = _report_md(status, stdout, tmp_path / "sync" / "report")
    assert stderr == "" and "starts synchronised (e(0) = 0)" in text
    rows = [line for line in text.splitlines() if line.startswith("| ") and "**" in line]
    assert rows[0].endswith("**n/a** |") and rows[1].endswith("**n/a** |")


# --- row 15: stale artefacts ------------------------------------------------------------------------------


def test_a_new_run_removes_the_earlier_runs_video_and_report_but_not_other_files(tmp_path):
    out = tmp_path / "paper"
    assert cli("run", "--set", "simulation.duration=0.5", "--out", out)[0] == 0
    assert cli("report", out)[0] == 0
    (out / "video.mp4").write_bytes(b"an earlier video")
    (out / "report" / "mine.txt").write_text("mine\n")
    (out / "notes.txt").write_text("mine\n")
    before = sorted(p.name for p in out.iterdir())
    # Refused input touches nothing.
    assert cli("run", "--set", "simulation.duration=-1", "--out", out)[0] == 2
    assert sorted(p.name for p in out.iterdir()) == before
    status, stdout, _ = cli("run", "--set", "simulation.duration=0.2", "--out", out)
    assert status == 0 and "now stale: report/, video.mp4" in stdout
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "report", "run.mcap", "summary.json"]
    assert [p.name for p in (out / "report").iterdir()] == ["mine.txt"]


def test_remove_stale_touches_only_the_names_it_is_given(tmp_path):
    (tmp_path / "video.mp4").write_text("")
    (tmp_path / "video.mp4.partial").write_text("")
    (tmp_path / "keep.mp4").write_text("")
    assert sorted(remove_stale(tmp_path, ["video.mp4", "absent"])) == ["video.mp4", "video.mp4.partial"]
    assert [p.name for p in tmp_path.iterdir()] == ["keep.mp4"]


# --- row 16: a bare telesurg ------------------------------------------------------------------------------


def test_bare_telesurg_prints_the_usage_and_every_command():
    proc = telesurg(timeout=30)
    assert proc.returncode == 2 and proc.stdout == "" and "Traceback" not in proc.stderr
    assert proc.stderr.startswith("usage: telesurg")
    for command in ("run", "check", "scenario", "report", "reproduce", "render"):
        assert f"\n    {command} " in proc.stderr or f"\n    {command}\n" in proc.stderr, command


# --- row 17: render --out with another extension ----------------------------------------------------------


@pytest.mark.parametrize("name", ["v.avi", "v", "v.mp4.mkv"])
def test_render_refuses_an_out_that_is_not_mp4(run_dir, tmp_path, monkeypatch, name):
    from telesurg.offscreen import probe

    backend = next((b for b in ("egl", "osmesa") if probe(b) is None), None)
    if backend is None:
        pytest.skip("no offscreen OpenGL backend (the GL check comes first)")
    monkeypatch.setenv("MUJOCO_GL", backend)
    status, stdout, stderr = cli("render", run_dir, "--out", tmp_path / name)
    assert status == 2 and stdout == ""
    one_line(stderr, "--out", name, "must end in .mp4")  # (a long tmp path is shortened in the middle)
    assert list(tmp_path.iterdir()) == []


# --- row 18: a log's scenario ------------------------------------------------------------------------------


def test_scenario_from_prints_a_logs_scenario_and_an_mcap_given_as_a_file_gets_a_hint(run_dir, tmp_path):
    status, stdout, stderr = cli("scenario", "--from", run_dir / "run.mcap")
    assert status == 0 and stderr == ""
    f = tmp_path / "s.toml"
    f.write_text(stdout)
    assert load_scenario(f) == logged_scenario(run_dir)
    assert cli("scenario", "--from", run_dir, "--set", "channel.forward_delay=0.3")[1] != stdout
    status, stdout, stderr = cli("scenario", run_dir / "run.mcap")
    assert status == 2 and stdout == ""
    one_line(stderr, "is an MCAP log, not a scenario file", f"--from {run_dir / 'run.mcap'}")
    status, _, stderr = cli("run", run_dir / "run.mcap", "--out", tmp_path / "o")
    assert status == 2 and "give --from" in stderr
    big = tmp_path / "big.mcap"  # a default 20 s log is ~1.8 MB, past a scenario file's 1 MiB
    big.write_bytes(b"\x89MCAP0\r\n" + bytes(2 << 20))
    status, _, stderr = cli("run", big, "--out", tmp_path / "o")
    assert status == 2
    one_line(stderr, "is an MCAP log, not a scenario file", "give --from")
    (tmp_path / "junk.mcap").write_bytes(b"junk")
    status, _, stderr = cli("scenario", "--from", tmp_path / "junk.mcap")
    assert status == 2
    one_line(stderr, "error: --from")
    status, _, stderr = cli("scenario", "s.toml", "--from", run_dir)
    assert status == 2
    one_line(stderr, "not both")
