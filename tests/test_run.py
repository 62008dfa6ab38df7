"""Whole runs: synchronization, boundedness over delays, determinism, divergence."""

import json

import numpy as np
import pytest

from telesurg.mcaplog import STATE_TOPIC, read_state_log
from telesurg.runner import MAX_JOINT_ANGLE, MAX_JOINT_SPEED, simulate
from telesurg.scenario import Scenario, load_scenario


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    return simulate(Scenario(), out, progress=False), out


def test_paper_sync_error_falls_below_one_percent_and_stays(paper_run):
    result, out = paper_run
    assert result.status == "ok"
    log = read_state_log(out)
    e, t = np.abs(log["sync_error"]), log.t
    initial = e[0]
    np.testing.assert_allclose(initial, [0.5, 0.3])  # q_m(0) - q_s(0), held over the delay
    last = t >= t[-1] - 5.0
    assert np.all(e[last] < 0.01 * initial), e[last].max(axis=0)


def test_summary_reports_what_the_log_holds(paper_run):
    result, out = paper_run
    summary = json.loads((out / "summary.json").read_text())
    log = read_state_log(out)
    e = log["sync_error"]
    assert summary["status"] == "ok"
    assert summary["steps"] == 20000
    assert log.t[-1] == 20.0 and len(log.t) == 2001  # 100 Hz, and the final state at t = duration
    np.testing.assert_allclose(summary["sync_error"]["final"], e[-1], rtol=0, atol=0)
    np.testing.assert_allclose(summary["sync_error"]["rms"], np.sqrt(np.mean(e**2, axis=0)), rtol=1e-12)
    settle = summary["sync_error"]["settling_time"]
    assert 0.0 < settle < 20.0
    after = log.t >= settle
    assert np.all(np.abs(e[after]).max(axis=1) <= 0.01 * np.abs(e[0]).max())
    before = np.nonzero(log.t < settle)[0][-1]
    assert np.abs(e[before]).max() > 0.01 * np.abs(e[0]).max()
    np.testing.assert_array_equal(summary["theta_hat"]["slave"], log["slave.theta_hat"][-1])
    assert summary["real_time_factor"] > 0 and summary["wall_seconds"] > 0


@pytest.mark.parametrize("forward,backward", [(0.0, 0.0), (0.1, 0.1), (0.5, 0.5), (1.0, 1.0), (2.0, 2.0),
                                              (0.1, 0.5), (1.0, 0.2), (0.0, 2.0)])
def test_trajectories_stay_bounded_for_constant_delays(tmp_path, forward, backward):
    """Theorem 1's claim, ultimate boundedness, over 30 s for each delay pair.

    The bounds are loose on purpose (the theorem gives no number): the joints
    stay within 1 rad and 20 rad/s, the error never exceeds e(0), and over the
    last 5 s it is below 5% of e(0) -- at 2 s delay it decays slowest, to ~2%.
    """
    scenario = load_scenario(None, [f"channel.forward_delay={forward}",
                                    f"channel.backward_delay={backward}", "simulation.duration=30"])
    result = simulate(scenario, tmp_path, progress=False)
    assert result.status == "ok", result.message
    log = read_state_log(tmp_path)
    q = np.abs(np.concatenate([log["master.q"], log["slave.q"]], axis=1))
    dq = np.abs(np.concatenate([log["master.dq"], log["slave.dq"]], axis=1))
    assert q.max() < 1.0 and dq.max() < 20.0
    e = np.abs(log["sync_error"])
    assert e.max() <= e[0].max()
    assert np.all(e[log.t >= 25.0] < 0.05 * e[0])


def test_same_scenario_twice_gives_bit_identical_logs(tmp_path):
    scenario = load_scenario(None, ["simulation.duration=3", 'simulation.integrator="rk4"',
                                    'tissue.contact="unilateral"', "tissue.surface_offset=0.01"])
    simulate(scenario, tmp_path / "a", progress=False)
    simulate(scenario, tmp_path / "b", progress=False)
    a, b = (tmp_path / "a" / "run.mcap").read_bytes(), (tmp_path / "b" / "run.mcap").read_bytes()
    assert a == b
    la, lb = read_state_log(tmp_path / "a"), read_state_log(tmp_path / "b")
    for key in la.fields:
        np.testing.assert_array_equal(la[key], lb[key])


def test_divergence_stops_the_run_and_keeps_a_readable_log(tmp_path):
    # A coupling gain far past Euler's stability limit at this timestep.
    scenario = load_scenario(None, ["controller.coupling_gain=5000", "simulation.timestep=0.005",
                                    "channel.forward_delay=0.1", "channel.backward_delay=0.1"])
    result = simulate(scenario, tmp_path, progress=False)
    assert result.status == "diverged"
    assert "diverged at t =" in result.message
    assert result.steps < scenario.steps
    log = read_state_log(tmp_path)
    assert len(log.t) >= 1 and np.all(np.isfinite(log["slave.q"]))
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "diverged" and summary["message"] == result.message
    last_q = np.abs(np.concatenate([log["master.q"][-1], log["slave.q"][-1]]))
    last_dq = np.abs(np.concatenate([log["master.dq"][-1], log["slave.dq"][-1]]))
    # Either the last logged sample is already out of bounds, or the next was non-finite.
    assert (last_q.max() > MAX_JOINT_ANGLE or last_dq.max() > MAX_JOINT_SPEED
            or "non-finite" in result.message or "MuJoCo warning" in result.message)


@pytest.mark.parametrize("integrator", ["euler", "rk4", "implicit", "implicitfast"])
def test_paper_scenario_runs_under_every_integrator(integrator):
    scenario = load_scenario(None, [f'simulation.integrator="{integrator}"'])
    summary = simulate(scenario, None, progress=False).summary()
    assert summary["status"] == "ok"
    e = summary["sync_error"]
    # Settled to 1% of e(0) by 15 s (8.35 s under euler), hence for the last 500 samples too.
    assert e["settling_time"] is not None and e["settling_time"] < 15.0


def test_unilateral_contact_presses_only_while_in_contact(tmp_path):
    scenario = load_scenario(None, ['tissue.contact="unilateral"', "tissue.surface_offset=0.01",
                                    "simulation.duration=5"])
    result = simulate(scenario, tmp_path, progress=False)
    assert result.status == "ok"
    log = read_state_log(tmp_path)
    f = log["tissue_force"]
    assert np.all(f[:, 0] == 0.0) and np.all(f[:, 1] <= 0.0)  # normal only, never pulling
    assert f[:, 1].min() < -0.1  # it does press


def test_log_topic_is_the_documented_one():
    assert STATE_TOPIC == "/telesurg/state"


@pytest.mark.parametrize("integrator", ["euler", "rk4", "implicitfast"])
def test_coarse_timesteps_do_not_trip_on_the_drawn_tissue(integrator):
    """At dt = 10 ms the loop still converges; the tissue body's servo must not diverge first."""
    scenario = load_scenario(None, ["simulation.timestep=0.01", f'simulation.integrator="{integrator}"'])
    summary = simulate(scenario, None, progress=False).summary()
    assert summary["status"] == "ok", summary["message"]
    e = summary["sync_error"]
    assert np.all(np.abs(e["final"]) < 0.01 * np.abs(e["initial"]))


def test_issue_level_keys_alone_never_trip_on_derived_rates():
    # 50 Hz logging at a 20 ms step: pose and scene rates follow log_rate.
    scenario = load_scenario(None, ["simulation.timestep=0.02", "simulation.log_rate=50"])
    assert scenario.log_every == scenario.pose_every == scenario.scene_every == 1
    scenario = load_scenario(None, ["simulation.timestep=0.004", "simulation.log_rate=50"])
    assert scenario.log_every == scenario.pose_every == scenario.scene_every == 5
    assert load_scenario().scene_every == 20  # 50 Hz from 100 Hz logging
