"""Logs are data (issue 24, item 5): reading a log never imports the module its scenario names.

A real log names a user tissue whose module writes a marker file when imported, and another names
``this:Zen`` (importing the standard library's ``this`` prints the Zen of Python). report, render,
check, scenario --from and layout, in fresh processes with the module importable, describe the
component by its path and never import it; run --from refuses in one line unless given
--trust-components, which imports it and runs.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest
from _cli import one_line, telesurg

MODULE = '''
import os

with open({marker!r}, "a") as f:  # the code a log must never run by being read
    f.write(f"imported by {{os.getpid()}}\\n")


class Tissue:
    def __init__(self, params, context):
        self.k = float(params.get("stiffness", 50.0))

    def force(self, t, tip, tip_velocity):
        return (0.0, 0.0)
'''

MAKE_LOGS = '''
import sys, types
from telesurg.runner import simulate
from telesurg.scenario import load_scenario

sets = ["simulation.engine=python", "simulation.duration=0.05", "simulation.log_rate=100",
        "tissue.custom.stiffness=50"]
out, zen = sys.argv[1], sys.argv[2]
assert simulate(load_scenario(None, [*sets, "tissue.model=lab_marker:Tissue"]), out, progress=False).status == "ok"
import lab_marker
fake = types.ModuleType("this")  # the run imports this:Zen: give it one, so the log is a real one naming it
fake.Zen = lab_marker.Tissue
sys.modules["this"] = fake
assert simulate(load_scenario(None, [*sets, "tissue.model=this:Zen"]), zen, progress=False).status == "ok"
'''

ZEN = "Beautiful is better than ugly"


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """(folder on PYTHONPATH, marker file, run dir naming lab_marker:Tissue, run dir naming this:Zen)."""
    root = tmp_path_factory.mktemp("logs_are_data")
    mods, marker = root / "mods", root / "imported.marker"
    mods.mkdir()
    (mods / "lab_marker.py").write_text(textwrap.dedent(MODULE.format(marker=str(marker))))
    env = {**os.environ, "PYTHONPATH": str(mods)}
    made = subprocess.run([sys.executable, "-c", MAKE_LOGS, str(root / "run"), str(root / "zen")], env=env,
                          capture_output=True, text=True, timeout=120)
    assert made.returncode == 0, made.stderr[-3000:]
    assert marker.read_text().count("imported by") == 1  # the module does write its marker when imported
    marker.unlink()
    return mods, marker, root / "run", root / "zen"


def child(logs, *args, **kw):
    mods = logs[0]
    return telesurg(*args, env={"PYTHONPATH": str(mods), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}, **kw)


def test_reading_a_log_imports_nothing_it_names(logs):
    mods, marker, run, zen = logs
    path = "lab_marker:Tissue (a user's component, not imported) with {stiffness = 50}"

    proc = child(logs, "scenario", "--from", run)
    assert proc.returncode == 0, proc.stderr
    assert 'model = "lab_marker:Tissue"' in proc.stdout and "[tissue.custom]\nstiffness = 50\n" in proc.stdout

    proc = child(logs, "check", run)
    assert proc.returncode == 0, proc.stderr

    proc = child(logs, "layout", run, "--out", run / "layout.json")
    assert proc.returncode == 0, proc.stderr
    assert (run / "layout.json").is_file()

    proc = child(logs, "report", run, "--out", run / "report")
    assert proc.returncode == 0, proc.stderr
    assert f"custom tissue {path}" in (run / "report" / "report.md").read_text()

    proc = child(logs, "render", run, "--out", run / "v.mp4", "--width", "160", "--height", "120", "--fps", "20",
                 "--no-progress")
    assert proc.returncode == 0, proc.stderr
    assert (run / "v.mp4").stat().st_size > 0

    for args in (("scenario", "--from", zen), ("report", zen, "--out", zen / "report")):
        proc = child(logs, *args)
        assert proc.returncode == 0, proc.stderr
        assert ZEN not in proc.stdout and ZEN not in proc.stderr
    assert "custom tissue this:Zen (a user's component, not imported)" in (zen / "report" / "report.md").read_text()
    assert not marker.exists(), marker.read_text()


def test_run_from_a_log_naming_user_code_needs_trust(logs, tmp_path):
    mods, marker, run, zen = logs
    for log, named in ((run, "lab_marker:Tissue"), (zen, "this:Zen")):
        proc = child(logs, "run", "--from", log, "--out", tmp_path / "refused")
        assert proc.returncode == 2, proc.stderr
        assert one_line(proc.stderr) == (f"telesurg: error: {log / 'run.mcap'} names user code (tissue.model = "
                                         f"\"{named}\"); rerun with --trust-components to import it")
        assert ZEN not in proc.stdout and not (tmp_path / "refused").exists()
    assert not marker.exists(), marker.read_text()

    proc = child(logs, "run", "--from", run, "--trust-components", "--out", tmp_path / "trusted", "--no-progress")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "trusted" / "run.mcap").is_file()
    assert marker.read_text().count("imported by") == 1


def test_the_python_readers_import_nothing_and_code_already_imported_is_trusted(logs, monkeypatch):
    from telesurg.mcapcheck import logged_scenario
    from telesurg.mcaplog import read_state_log
    from telesurg.scenario import ScenarioError

    mods, marker, run, zen = logs
    marker.unlink(missing_ok=True)  # what --trust-components wrote
    monkeypatch.syspath_prepend(str(mods))
    monkeypatch.delitem(sys.modules, "lab_marker", raising=False)
    assert read_state_log(run).scenario().tissue.model == "lab_marker:Tissue"
    assert logged_scenario(run).tissue.custom == {"stiffness": 50}
    with pytest.raises(ScenarioError, match="names user code"):
        logged_scenario(run, to_run=True)
    assert "lab_marker" not in sys.modules and not marker.exists()
    # --set of a component is the user's own choice: imported as a scenario file's
    assert logged_scenario(zen, ["tissue.model=lab_marker:Tissue"], to_run=True).tissue.model == "lab_marker:Tissue"
    assert marker.exists() and "lab_marker" in sys.modules
    marker.unlink()
    assert logged_scenario(run, to_run=True).tissue.model == "lab_marker:Tissue"  # imported by this process
    sys.modules.pop("lab_marker", None)
