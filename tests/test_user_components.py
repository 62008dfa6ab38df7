"""A user's own control law by import path (``controller.law = "package.module:ClassName"``).

tests/user_components.py holds the classes; tests/ is on sys.path in this
process (pytest's rootdir conftest) and is put on PYTHONPATH for child processes.
"""

import json
from pathlib import Path

import numpy as np
import pytest
from _cli import cli, one_line, telesurg
from spec_model import direction, events, state_messages

from telesurg.mcaplog import read_state_log

TESTS = Path(__file__).resolve().parent
LAW = ["--set", 'controller.law="user_components:MyLaw"', "--set", "controller.custom.stiffness=55",
       "--set", "controller.custom.damping=4.5", "--set", "simulation.duration=0.3",
       "--set", "simulation.log_rate=1000", "--set", "channel.forward_delay=0.02",
       "--set", "channel.backward_delay=0.05"]
PYTHON = ["--set", 'simulation.engine="python"']


def test_a_user_law_runs_through_the_normal_runner(tmp_path):
    """Logged, summarised, with events; torques are the user's law on the sample the channel holds
    (1e-12 N m: one product and difference of logged floats per term)."""
    status, out, err = cli("run", *LAW, *PYTHON, "--out", tmp_path / "a")
    assert status == 0, err
    log = read_state_log(tmp_path / "a")
    s = log.scenario()
    assert s.controller.law == "user_components:MyLaw" and dict(s.controller.custom) == {"stiffness": 55,
                                                                                          "damping": 4.5}
    assert log.t.size == 301 and "master.theta_hat" not in log.fields
    f, b = direction(s, "forward"), direction(s, "backward")
    for side, other, d in (("master", "slave", b), ("slave", "master", f)):
        q, dq = log[f"{side}.q"], log[f"{side}.dq"]
        np.testing.assert_allclose(log[f"{side}.tau"], 55 * (log[f"{other}.q"][d.source()] - q) - 4.5 * dq,
                                   rtol=0, atol=1e-12)
    np.testing.assert_array_equal(log["forward_age"], f.age() * 0.001)
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["engine"] == "python"
    assert summary["controller"] == {"law": "user_components:MyLaw", "margin": None}
    assert summary["network"]["forward"]["sent"] == 301
    texts = [m for _, m in events(tmp_path / "a")]
    assert texts[0].startswith("run started") and texts[-1] == "run finished at t = 0.300 s"
    # --from re-runs it from the log alone
    status, _, err = cli("run", "--from", tmp_path / "a" / "run.mcap", "--out", tmp_path / "b")
    assert status == 0, err
    assert state_messages(tmp_path / "a") == state_messages(tmp_path / "b")


def test_received_has_one_shape_from_the_first_step(paper):
    """received is the held payload (message 4, sender's q 2, tip 2) at every call, step 0 included."""
    from telesurg.engine.python import PythonRun
    from telesurg.runner import installed
    from telesurg.scenario import load_scenario

    s = load_scenario(None, ['controller.law="user_components:MyLaw"', 'simulation.engine="python"',
                             "simulation.duration=0.01"])
    run = PythonRun(s)
    with installed(run.loop):
        run.advance(5)
    assert run.loop.master.shapes == run.loop.slave.shapes == {8}


def test_theta_hat_is_logged_when_the_law_has_one(tmp_path):
    status, _, err = cli("run", *LAW[:-4], "--set", 'controller.law="user_components:EstimatingLaw"', *PYTHON,
                         "--out", tmp_path)
    assert status == 0, err
    np.testing.assert_array_equal(read_state_log(tmp_path)["slave.theta_hat"][-1], [0.1, 0.2, 0.3])


def child(*args):
    return telesurg(*args, env={"PYTHONPATH": str(TESTS)})


def test_the_native_engine_refuses_a_user_law_in_one_line(tmp_path):
    result = child("run", *LAW, "--out", tmp_path / "x")
    assert result.returncode == 2
    one_line(result.stderr, "controller.law", "user_components:MyLaw", 'simulation.engine = "python"')
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("path,words", [
    ("no_such_module_here:MyLaw", ["cannot import", "no_such_module_here"]),
    ("user_components:Missing", ["has no class Missing"]),
    ("user_components:not_a_class", ["has no class not_a_class"]),
    ("user_components:NoTorque", ["lacks", "torque"]),
])
def test_a_law_that_cannot_be_used_exits_2(tmp_path, path, words):
    result = child("run", *LAW, *PYTHON, "--set", f'controller.law="{path}"', "--out", tmp_path / "x")
    assert result.returncode == 2
    one_line(result.stderr, "controller.law", *words)


def test_a_law_may_answer_in_numpy(tmp_path):
    """NumPy arrays for the message, torques and theta_hat give the same run as tuples of floats."""
    for name, law in (("tuples", "MyLaw"), ("numpy", "NumpyLaw")):
        status, _, err = cli("run", *LAW, *PYTHON, "--set", f'controller.law="user_components:{law}"',
                             "--out", tmp_path / name)
        assert status == 0, err
    a, b = read_state_log(tmp_path / "tuples"), read_state_log(tmp_path / "numpy")
    for key in ("master.tau", "slave.tau", "slave.q", "sync_error"):
        np.testing.assert_array_equal(a[key], b[key])
    np.testing.assert_array_equal(b["master.theta_hat"][0], [0.1, 0.2, 0.3])


@pytest.mark.parametrize("overrides,words", [
    (['tissue.model="user_components:ScalarTissue"', "tissue.custom.stiffness=5.0"],
     ["error: tissue.model = 'user_components:ScalarTissue': ScalarTissue.force returned 1.0;",
      "expected two floats"]),
    (['tissue.model="user_components:ScalarTissue"'],
     ["tissue.model = 'user_components:ScalarTissue': ScalarTissue(params, context) raised KeyError"]),
    (['controller.law="user_components:OneArgument"'],
     ["controller.law = 'user_components:OneArgument': OneArgument(params, context) raised TypeError"]),
    (['controller.law="user_components:FailingLaw"'],
     ["controller.law = 'user_components:FailingLaw': FailingLaw.torque raised KeyError: 'stiffness'"]),
])
def test_a_component_that_fails_in_the_run_is_named_in_the_one_line(tmp_path, overrides, words):
    """Not a bare "TypeError: 'float' object is not iterable": which key, which class, which method."""
    sets = [a for o in overrides for a in ("--set", o)]
    status, _, err = cli("run", *PYTHON, "--set", "simulation.duration=0.05", *sets, "--out", tmp_path / "x")
    assert status == 1
    one_line(err, *words)


def test_report_and_render_need_no_import_and_a_trusted_rerun_says_it_cannot_import(tmp_path):
    """A log is data (tests/test_logs_are_data.py): report and render describe the component by its path
    without its module; a rerun imports it, so one whose module is not importable is refused in one line."""
    import os

    status, _, err = cli("run", *LAW, *PYTHON, "--out", tmp_path / "a")
    assert status == 0, err
    nowhere = {"PYTHONPATH": "", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}  # user_components not on the path
    result = telesurg("report", tmp_path / "a", env=nowhere)
    assert result.returncode == 0, result.stderr
    assert "custom law user_components:MyLaw (a user's component, not imported)" in (
        tmp_path / "a" / "report" / "report.md").read_text()
    result = telesurg("render", tmp_path / "a", "--width", "160", "--height", "120", "--fps", "10", env=nowhere)
    assert result.returncode == 0, result.stderr
    result = telesurg("run", "--from", tmp_path / "a", "--trust-components", "--out", tmp_path / "b", env=nowhere)
    assert result.returncode == 2
    one_line(result.stderr, "controller.law = 'user_components:MyLaw': cannot import user_components")


def test_a_component_may_replace_its_own_methods_and_answer_in_any_iterable(tmp_path):
    status, _, err = cli("run", *LAW, *PYTHON, "--set", 'controller.law="user_components:SwitchingLaw"',
                         "--out", tmp_path / "a")
    assert status == 0, err
    tau = read_state_log(tmp_path / "a")["master.tau"]
    assert np.any(tau[:9] != 0.0) and np.all(tau[10:] == 0.0)  # torque(k) for k >= 9 is zero()'s


def test_a_scalar_message_is_named_in_the_one_line(tmp_path):
    status, _, err = cli("run", *LAW, *PYTHON, "--set", 'controller.law="user_components:ScalarMessage"',
                         "--out", tmp_path / "a")
    assert status == 1
    one_line(err, "controller.law = 'user_components:ScalarMessage': ScalarMessage.message returned",
             "at most 4 floats")


def test_a_failing_component_keeps_the_rows_made_before_it_failed(tmp_path):
    """The failing chunk's rows up to the failure, and every earlier chunk's, are in the log."""
    status, _, err = cli("run", *PYTHON, "--set", 'controller.law="user_components:LateFailingLaw"',
                         "--set", "simulation.duration=6", "--set", "simulation.log_rate=100",
                         "--out", tmp_path / "a")
    assert status == 1, err
    t = read_state_log(tmp_path / "a").t
    assert t[-1] == pytest.approx(4.49, abs=0.011)  # the law raises in torque() at t = 4.5 s
