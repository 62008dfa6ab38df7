"""Each control law of MODELS.md section 1, re-derived step by step from a logged run.

The torques are recomputed in numpy from the logged q, q' of both arms and the
sample each side holds, where "which sample" comes from an independent
simulation of the packet process (tests/spec_model.py), not from the kernels.
Before the first arrival a side holds the other's t = 0 sample (wave: the
zero wave).

Tolerance: every expected value is computed from exactly logged floats (the
log prints each float as its shortest round-trip decimal) by the same formula
in a different order of operations, so it agrees to rounding: 1e-10 N m on
torques of at most a few hundred N m (1e-12 relative) leaves room while any
wrong sample (one step off: a change of O(dt q'') ~ 1e-3 N m or more), sign
or gain is caught by orders of magnitude. The same reasoning gives 1e-13 on theta_hat(k+1)
(values O(1), increments dt Gamma Y^T r ~ 1e-3) and 1e-12 relative on summary margins
(one division of logged-to-shortest-decimal ages).
"""

import math

import numpy as np
import pytest
from _cli import cli, one_line
from spec_model import base_args, direction, gravity, gravity_theta, regressor, run_and_read

from telesurg.scenario import ScenarioError, load_scenario

ATOL = 1e-10

ARMS = ["master.m1=1.7", "master.m2=3.1", "master.l1=0.45", "master.l2=0.6", "master.q0=[0.3, 0.2]",
        "slave.m1=2.9", "slave.m2=1.3", "slave.l1=0.55", "slave.l2=0.35", "slave.q0=[-0.2, 0.5]",
        "slave.dq0=[0.4, -0.3]", "operator.intent_omega=20"]
CONSTANT = ["channel.forward_delay=0.03", "channel.backward_delay=0.07"]
RANDOM = ["channel.forward_delay=0.02", "channel.backward_delay=0.04", 'channel.jitter="normal"',
          "channel.jitter_scale=0.006", 'channel.loss="gilbert_elliott"', "channel.ge_good_to_bad=0.05",
          "channel.ge_bad_to_good=0.3", "channel.send_period=0.002", "channel.delay_amplitude=0.005",
          "channel.delay_frequency=3", "channel.seed=11"]


def logged(tmp_path, law, *overrides, channel=CONSTANT, duration=0.3):
    s = load_scenario(None, [*base_args(duration), f'controller.law="{law}"', *ARMS, *channel, *overrides])
    log, summary = run_and_read(s, tmp_path, scene=False)
    assert log.t.size == s.steps + 1
    return s, log, summary


def held(s, law):
    minimum = 1 if law == "wave" else 0
    return direction(s, "forward", minimum), direction(s, "backward", minimum)


def check_channel_fields(s, log, forward, backward):
    """forward_age, backward_age and sync_error follow from the held samples (exact)."""
    dt = s.simulation.timestep
    np.testing.assert_array_equal(log["forward_age"], forward.age() * dt)
    np.testing.assert_array_equal(log["backward_age"], backward.age() * dt)
    np.testing.assert_array_equal(log["sync_error"], log["master.q"][forward.source()] - log["slave.q"])


def compensation(s, log, mode, side):
    return gravity(log[f"{side}.q"], gravity_theta(mode, s, side), getattr(s, side).l1, s.simulation.gravity)


# -- adaptive ------------------------------------------------------------------------------------

@pytest.mark.parametrize("leakage,channel,gains", [(0.0, CONSTANT, ()), (2.5, CONSTANT, ()), (1.0, RANDOM, ()),
                                                   (0.0, CONSTANT, ("controller.lambda=[10.0, 4.0]",
                                                                    "controller.coupling_gain=[3.0, 6.0]"))],
                         ids=["paper", "leakage", "leakage-random-channel", "per-joint-lambda-and-K"])
def test_adaptive_torques_and_estimates_with_leakage(tmp_path, leakage, channel, gains):
    """tau = K (r_j,held - r) - Y theta_hat(k);
    theta_hat(k+1) = theta_hat(k) + dt (Gamma Y^T r - sigma (theta_hat(k) - theta_hat(0))); with per-joint
    lambda and K, joint j takes its own (Y = M Lambda q' + C Lambda q - G)."""
    s, log, _ = logged(tmp_path, "adaptive", f"controller.leakage={leakage}", "slave.q0=[1.0, 0.8]", *gains,
                       channel=channel)
    c, dt, g = s.controller, s.simulation.timestep, s.simulation.gravity
    lam, gain = np.asarray(c.lambda_), np.asarray(c.coupling_gain)
    if gains:
        assert lam.tolist() == [10.0, 4.0] and gain.tolist() == [3.0, 6.0]
    forward, backward = held(s, "adaptive")
    check_channel_fields(s, log, forward, backward)
    r = {side: log[f"{side}.dq"] + lam * log[f"{side}.q"] for side in ("master", "slave")}
    theta0 = np.asarray(c.theta_hat0)
    for side, other, d in (("master", "slave", backward), ("slave", "master", forward)):
        q, dq, th, tau = log[f"{side}.q"], log[f"{side}.dq"], log[f"{side}.theta_hat"], log[f"{side}.tau"]
        np.testing.assert_array_equal(th[0], theta0)
        l1 = getattr(s, side).l1
        for k in range(log.t.size):
            y = regressor(q[k], dq[k], lam if gains else c.lambda_, l1, g)
            expect = gain * (r[other][d.source()[k]] - r[side][k]) - y @ th[k]
            np.testing.assert_allclose(tau[k], expect, rtol=0, atol=ATOL)
            if k + 1 < log.t.size:
                nxt = th[k] + dt * (c.adaptation_gain * (y.T @ r[side][k]) - leakage * (th[k] - theta0))
                np.testing.assert_allclose(th[k + 1], nxt, rtol=0, atol=1e-13)


def test_leakage_bounds_the_estimates_at_rest_away_from_zero(tmp_path):
    """At rest away from q = 0, Y^T r != 0: without leakage theta_hat drifts; with sigma it stays within
    |Gamma Y^T r| / sigma of theta_hat(0) (the fixed point of the leaky update)."""
    drift = {}
    for sigma in (0.0, 20.0):
        out = tmp_path / str(sigma)
        out.mkdir()
        s, log, _ = logged(out, "adaptive", f"controller.leakage={sigma}", "operator.intent_amplitude=0",
                           "controller.adaptation_gain=5", duration=1.0)
        drift[sigma] = np.abs(log["slave.theta_hat"][-1] - s.controller.theta_hat0).max()
    assert drift[20.0] < 0.5 * drift[0.0]


# -- pd ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("mode,channel", [("estimate", CONSTANT), ("true", CONSTANT), ("none", CONSTANT),
                                          ("estimate", RANDOM)])
def test_pd_torques(tmp_path, mode, channel):
    """tau_i = g_i + K (q_j,held - q_i) - B q_i'; the message is q_i."""
    s, log, summary = logged(tmp_path, "pd", f'controller.pd.gravity="{mode}"', "controller.pd.stiffness=60",
                             "controller.pd.damping=7", channel=channel)
    k_, b_ = 60.0, 7.0
    forward, backward = held(s, "pd")
    check_channel_fields(s, log, forward, backward)
    assert "master.theta_hat" not in log.fields  # non-adaptive laws log no theta_hat
    for side, other, d in (("master", "slave", backward), ("slave", "master", forward)):
        q, dq = log[f"{side}.q"], log[f"{side}.dq"]
        expect = compensation(s, log, mode, side) + k_ * (log[f"{other}.q"][d.source()] - q) - b_ * dq
        np.testing.assert_allclose(log[f"{side}.tau"], expect, rtol=0, atol=ATOL)
    # rho = 4 B^2 / (K^2 (a_f + a_b)^2), a_f and a_b the largest ages that occurred
    ages = summary["network"]["forward"]["max_age"] + summary["network"]["backward"]["max_age"]
    assert summary["controller"] == {"law": "pd", "margin": pytest.approx(4 * b_ ** 2 / (k_ ** 2 * ages ** 2),
                                                                          rel=1e-12)}
    assert summary["theta_hat"] is None


def test_pd_before_the_first_arrival_holds_the_t0_sample_not_zero_nor_a_later_one(tmp_path):
    """The rule is sharp: holding zeros before the first arrival, or the sample one step later or
    earlier, would change the torques by far more than the tolerance."""
    s, log, _ = logged(tmp_path, "pd")
    forward, backward = held(s, "pd")
    q, qs = log["master.q"], log["slave.q"]
    base = compensation(s, log, "estimate", "master") - 20.0 * log["master.dq"]
    n = log.t.size
    src = backward.source()
    right = base + 100.0 * (qs[src] - q)
    np.testing.assert_allclose(log["master.tau"], right, rtol=0, atol=ATOL)
    early = np.where(backward.held < 0)[0]
    assert early.size == 70  # steps 0..69 hold the t = 0 sample (backward delay 70 ms)
    zeros = right.copy()
    zeros[early] = base[early] + 100.0 * (0.0 - q[early])
    for wrong in (zeros, base + 100.0 * (qs[np.clip(src + 1, 0, n - 1)] - q),
                  base + 100.0 * (qs[np.clip(src - 1, 0, n - 1)] - q)):
        assert np.abs(log["master.tau"] - wrong).max() > 1e-4


# -- passive_pd ----------------------------------------------------------------------------------

@pytest.mark.parametrize("mode,channel,dissipation", [("estimate", CONSTANT, None), ("true", CONSTANT, 3.0),
                                                      ("none", CONSTANT, None), ("true", RANDOM, None)])
def test_passive_pd_torques(tmp_path, mode, channel, dissipation):
    """tau_i = g_i - K_v (q_i' - q_j',held) - (K_dis + P_eps) q_i' - K_P (q_i - q_j,held); message (q, q');
    K_dis defaults to (T_f + T_b)/2 K_P from the base delays; margin K_dis / ((T_f + T_b)/2 K_P)."""
    extra = [] if dissipation is None else [f"controller.passive_pd.dissipation={dissipation}"]
    s, log, summary = logged(tmp_path, "passive_pd", f'controller.passive_pd.gravity="{mode}"',
                             "controller.passive_pd.stiffness=80", "controller.passive_pd.velocity_gain=4",
                             "controller.passive_pd.extra_damping=1.5", *extra, channel=channel)
    kp, kv, eps = 80.0, 4.0, 1.5
    c = s.channel
    limit = (c.forward_delay + c.backward_delay) / 2 * kp
    kdis = limit if dissipation is None else dissipation
    forward, backward = held(s, "passive_pd")
    check_channel_fields(s, log, forward, backward)
    for side, other, d in (("master", "slave", backward), ("slave", "master", forward)):
        q, dq = log[f"{side}.q"], log[f"{side}.dq"]
        qj, dqj = log[f"{other}.q"][d.source()], log[f"{other}.dq"][d.source()]
        expect = compensation(s, log, mode, side) - kv * (dq - dqj) - (kdis + eps) * dq - kp * (q - qj)
        np.testing.assert_allclose(log[f"{side}.tau"], expect, rtol=0, atol=ATOL)
    assert summary["controller"]["margin"] == pytest.approx(kdis / limit, rel=1e-12)


def test_passive_pd_margin_is_null_without_delay(tmp_path):
    _, _, summary = logged(tmp_path, "passive_pd", channel=["channel.forward_delay=0", "channel.backward_delay=0"])
    assert summary["controller"] == {"law": "passive_pd", "margin": None}


def test_pd_margin_is_null_when_no_sample_is_ever_late(tmp_path):
    _, _, summary = logged(tmp_path, "pd", channel=["channel.forward_delay=0", "channel.backward_delay=0"])
    assert summary["network"]["forward"]["max_age"] == 0.0
    assert summary["controller"] == {"law": "pd", "margin": None}


# -- wave ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("mode,channel", [("estimate", CONSTANT), ("true", CONSTANT), ("none", CONSTANT),
                                          ("estimate", RANDOM),
                                          ("true", ["channel.forward_delay=0.001", "channel.backward_delay=0.001"])])
def test_wave_torques_power_balance_and_q_sd(tmp_path, mode, channel):
    """MODELS.md's wave steps in order, re-derived: each side's received wave (zero before the first
    arrives), the torques, the power balance at both ports (commanded velocity at the slave), and
    q_sd(k+1) = q_sd(k) + dt qd_s' from q_sd(0) = q_m(0).

    The power identities are checked to 1e-9 W on products of O(10) numbers (rounding ~1e-13)."""
    b, kp, kd = 6.0, 70.0, 8.0
    s, log, _ = logged(tmp_path, "wave", f'controller.wave.gravity="{mode}"', f"controller.wave.impedance={b}",
                       f"controller.wave.stiffness={kp}", f"controller.wave.damping={kd}", channel=channel)
    dt = s.simulation.timestep
    forward, backward = held(s, "wave")
    check_channel_fields(s, log, forward, backward)
    qm, dqm, qs, dqs = log["master.q"], log["master.dq"], log["slave.q"], log["slave.dq"]
    gm, gs = compensation(s, log, mode, "master"), compensation(s, log, mode, "slave")
    n = log.t.size
    u_sent = np.zeros((n, 2))  # u_m(k), the master's wave
    v_sent = np.zeros((n, 2))  # v_s(k), the slave's wave
    q_sd = np.array(s.master.q0, dtype=float)
    np.testing.assert_array_equal(q_sd, qm[0])  # q_sd(0) = q_m(0)
    root = math.sqrt(2 * b)
    for k in range(n):
        # master
        v_m = v_sent[backward.held[k]] if backward.held[k] >= 0 else np.zeros(2)
        tc_m = b * dqm[k] - root * v_m
        np.testing.assert_allclose(log["master.tau"][k], gm[k] - tc_m, rtol=0, atol=ATOL)
        u_m = root * dqm[k] - v_m
        u_sent[k] = u_m
        logged_tc_m = gm[k] - log["master.tau"][k]
        np.testing.assert_allclose(logged_tc_m * dqm[k], (u_m ** 2 - v_m ** 2) / 2, rtol=0, atol=1e-9)
        # slave
        u_s = u_sent[forward.held[k]] if forward.held[k] >= 0 else np.zeros(2)
        tc_s = (kd * (root * u_s / b - dqs[k]) + kp * (q_sd - qs[k])) / (1 + kd / b)
        np.testing.assert_allclose(log["slave.tau"][k], gs[k] + tc_s, rtol=0, atol=ATOL)
        logged_tc_s = log["slave.tau"][k] - gs[k]
        commanded = (root * u_s - logged_tc_s) / b
        v_s = u_s - math.sqrt(2 / b) * logged_tc_s
        v_sent[k] = u_s - math.sqrt(2 / b) * tc_s
        np.testing.assert_allclose(logged_tc_s * commanded, (u_s ** 2 - v_s ** 2) / 2, rtol=0, atol=1e-9)
        q_sd = q_sd + dt * (root * u_s - tc_s) / b
    # the slave starts from the zero wave: u_s = 0 for every step before the first arrival
    assert (forward.held[: round(s.channel.forward_delay / dt)] == -1).all()


@pytest.mark.parametrize("which", ["forward", "backward"])
def test_wave_with_a_zero_delay_is_refused(which):
    with pytest.raises(ScenarioError, match="at least one timestep"):
        load_scenario(None, ['controller.law="wave"', f"channel.{which}_delay=0"])
    status, _, err = cli("run", "--set", 'controller.law="wave"', "--set", f"channel.{which}_delay=0",
                         "--out", "/nonexistent/never-written")
    assert status == 2
    one_line(err, f"channel.{which}_delay", "wave")


def test_wave_takes_a_packet_delay_below_one_step_as_one_step(tmp_path):
    """Jitter that would make a packet arrive in its own step: the held wave is at least one step old."""
    s, log, _ = logged(tmp_path, "wave", channel=["channel.forward_delay=0.001", "channel.backward_delay=0.001",
                                                 'channel.jitter="uniform"', "channel.jitter_scale=0.003"])
    forward, backward = held(s, "wave")
    assert (forward.delays[forward.delays >= 0] == 1).any()
    # after step 0 (the t = 0 sample, age 0) every held wave is at least one step old
    assert log["forward_age"][1:].min() >= 0.001 and log["backward_age"][1:].min() >= 0.001
    # without the one-step floor, some packets would have had zero delay
    plain = direction(s, "forward", 0)
    assert (plain.delays == 0).any()


def test_law_defaults_are_the_spec_figures():
    c = load_scenario(None).controller
    assert (c.law, c.leakage) == ("adaptive", 0.0)
    assert (c.pd.stiffness, c.pd.damping, c.pd.gravity) == (100.0, 20.0, "estimate")
    p = c.passive_pd
    assert (p.stiffness, p.velocity_gain, p.dissipation, p.extra_damping, p.gravity) == (100.0, 5.0, None, 1.0,
                                                                                         "estimate")
    w = c.wave
    assert (w.impedance, w.stiffness, w.damping, w.gravity) == (10.0, 100.0, 10.0, "estimate")


@pytest.mark.parametrize("key", ["controller.pd.stiffness=0", "controller.pd.damping=-1",
                                 "controller.wave.impedance=0", "controller.passive_pd.velocity_gain=0",
                                 'controller.pd.gravity="maybe"', 'controller.law="lqr"'])
def test_bad_law_values_exit_2_naming_the_key(key):
    status, _, err = cli("run", "--set", key, "--out", "/nonexistent/x")
    assert status == 2
    one_line(err, key.partition("=")[0])
