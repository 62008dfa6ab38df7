"""Scenario parsing: paper defaults, overrides, and every kind of bad input refused."""

import subprocess
import sys

import pytest

from telesurg.scenario import Scenario, ScenarioError, load_scenario, reference_rows


def test_defaults_are_the_papers_section_5():
    s = load_scenario()
    assert s == Scenario()
    assert (s.simulation.duration, s.simulation.timestep, s.simulation.integrator) == (20.0, 0.001, "euler")
    assert (s.simulation.log_rate, s.simulation.gravity) == (100.0, 9.81)
    assert (s.channel.forward_delay, s.channel.backward_delay) == (0.1, 0.1)
    c = s.controller
    assert (c.lambda_, c.coupling_gain, c.adaptation_gain, c.theta_hat0) == (10.0, 3.0, 0.1, (0.4, 0.8, 1.0))
    assert s.master.q0 == (0.3, 0.2) and s.slave.q0 == (-0.2, 0.5)
    for arm in (s.master, s.slave):
        assert (arm.dq0, arm.m1, arm.m2, arm.l1, arm.l2) == ((0.0, 0.0), 2.3, 4.6, 0.5, 0.5)
    o = s.operator
    assert (o.stiffness, o.damping, o.mass) == (100.0, 2.0, 0.01)
    assert (o.intent_amplitude, o.intent_omega, o.intent_direction) == (5.0, 0.1, (1.0, 1.0))
    t = s.tissue
    assert (t.contact, t.stiffness, t.damping, t.relaxation_time) == ("attached", 100.76, 30.76, 0.06)
    assert (t.active_amplitude, t.active_omega) == (0.1, 2.0)


def test_file_and_overrides(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[channel]\nforward_delay = 0.5\n[simulation]\nintegrator = "rk4"\nduration = 5\n')
    s = load_scenario(f, ["channel.backward_delay=0.2", "simulation.integrator=implicit"])
    assert s.channel.forward_delay == 0.5 and s.channel.backward_delay == 0.2
    assert s.simulation.integrator == "implicit" and s.simulation.duration == 5.0
    assert s.delay_steps("forward") == 500 and s.steps == 5000


def test_round_trip_through_toml(tmp_path):
    s = load_scenario(None, ["slave.m1=3.3", 'tissue.contact="unilateral"'])
    f = tmp_path / "r.toml"
    f.write_text(s.to_toml())
    assert load_scenario(f) == s


BAD = [
    (["nosuch.key=1"], "[nosuch]: unknown section"),
    (["channel.delay=1"], "channel.delay: unknown key; allowed keys are model, preset, forward_delay, backward_delay"),
    (["channel.forward_delay=-0.1"], "channel.forward_delay = -0.1: must be a finite number >= 0 and <= 1"),
    (["channel.forward_delay=1e306"], "channel.forward_delay = 1e+306: must be a finite number >= 0 and"),
    (["simulation.duration=1e-10"], "simulation.duration = 1e-10: must be at least one timestep"),
    (["simulation.duration=1e308"], "simulation.duration = 1e+308: must be a finite number > 0 and <= 1e+06"),
    (["simulation.timestep=1e-300"], "simulation.timestep = 1e-300: must be a finite number >= 1e-06"),
    (["channel.forward_delay=nan"], "channel.forward_delay = nan"),
    (["channel.forward_delay=0.0015"], "channel.forward_delay = 0.0015: must be a whole number of timesteps"),
    (["simulation.timestep=0"], "simulation.timestep = 0: must be a finite number >= 1e-06 and <= 0.1 s"),
    (["simulation.duration=inf"], "simulation.duration = inf"),
    (["simulation.integrator=rk5"], "allowed values are 'euler', 'rk4', 'implicitfast', 'implicit'"),
    (["simulation.log_rate=2000"], "simulation.log_rate = 2000.0: must be <= 1/timestep"),
    (["simulation.log_rate=300"], "simulation.log_rate (as its period 1/log_rate)"),
    (['simulation.duration="long"'], "simulation.duration: expected a finite number > 0 and <= 1e+06 s, got"),
    (["simulation.duration=true"], "simulation.duration: expected"),
    (["tissue.relaxation_time=0"], "tissue.relaxation_time = 0: must be a finite number > 0 s"),
    (["tissue.contact=glued"], "tissue.contact = 'glued': allowed values are 'attached', 'unilateral'"),
    (["master.q0=[1, 2, 3]"], "master.q0 = [1, 2, 3]: expected a list of 2 finite numbers (rad)"),
    (["controller.theta_hat0=[1, 2]"], "controller.theta_hat0 = [1, 2]: expected a list of 3"),
    (["slave.m1=-1"], "slave.m1 = -1: must be a finite number > 0 and <= 10000 kg"),
    (["operator.intent_direction=[1, inf]"], "operator.intent_direction"),
    (["controller.coupling_gain=0"], "controller.coupling_gain = 0: must be a finite number > 0"),
    (["controller.adaptation_gain=0"], "controller.adaptation_gain = 0: must be a finite number > 0"),
    (["controller.pd.gravity=false"], "controller.pd.gravity = False: allowed values are 'estimate', 'true'"),
    (["justtext"], "expected section.key=value"),
    (["channel=3"], "expected section.key=value"),
]


@pytest.mark.parametrize("overrides,message", BAD)
def test_bad_input_is_refused_naming_the_key(overrides, message):
    with pytest.raises(ScenarioError) as info:
        load_scenario(None, overrides)
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_bad_files(tmp_path):
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[channel\nforward_delay = 1\n")
    with pytest.raises(ScenarioError, match="malformed TOML"):
        load_scenario(bad)
    flat = tmp_path / "flat.toml"
    flat.write_text("channel = 3\n")
    with pytest.raises(ScenarioError, match=r"\[channel\]: expected a table"):
        load_scenario(flat)
    with pytest.raises(ScenarioError, match="is a directory"):
        load_scenario(tmp_path)


def test_configs_are_frozen():
    s = Scenario()
    with pytest.raises(AttributeError):
        s.channel.forward_delay = 3.0  # type: ignore[misc]


def test_reference_covers_every_key():
    rows = reference_rows()
    keys = {f"{r[0]}.{r[1]}" for r in rows}
    assert "controller.lambda" in keys and "tissue.surface_offset" in keys
    assert len(rows) == len(keys)  # no key listed twice
    for key in ("controller.pd.stiffness", "channel.preset", "tissue.fractional.order", "operator.waypoints",
                "simulation.engine", "metrics.force_limit"):
        assert key in keys


@pytest.mark.parametrize("args", [
    ["--set", "channel.forward_delay=-1"],
    ["--set", "bogus"],
    ["missing.toml"],
    ["--bogus-flag"],
])
def test_cli_refuses_bad_input_with_exit_2_and_one_line(tmp_path, args):
    proc = subprocess.run([sys.executable, "-m", "telesurg", "run", *args, "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    assert not (tmp_path / "o").exists()  # nothing ran


def test_the_reference_table_lists_every_key_with_its_type_bounds_and_doc():
    """`telesurg scenario --reference` prints the table the site's scenario reference is generated from."""
    from telesurg.scenario import reference_table

    table = reference_table().splitlines()
    assert table[0] == "| key | type | default | unit | allowed | meaning |"
    rows = reference_rows()
    assert len(table) == len(rows) + 2
    row = next(line for line in table if line.startswith("| `channel.forward_delay` |"))
    assert row == "| `channel.forward_delay` | number | `0.1` | s | >= 0, <= 10000 | master to slave base delay, T_f |"
    row = next(line for line in table if line.startswith("| `simulation.integrator` |"))
    assert '| word | `"euler"` |  | "euler", "rk4", "implicitfast", "implicit" |' in row


def test_an_unquoted_true_for_a_word_key_means_the_word():
    """`--set controller.pd.gravity=true` parses as TOML's boolean; the key's allowed word "true" is meant."""
    scenario = load_scenario(None, ['controller.law="pd"', "controller.pd.gravity=true"])
    assert scenario.controller.pd.gravity == "true"
    assert load_scenario(None, ['controller.law="pd"', 'controller.pd.gravity="true"']) == scenario
