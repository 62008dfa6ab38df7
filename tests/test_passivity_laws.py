"""The laws of MODELS.md section 9 and the energy books, re-derived step by step from logged runs.

Each law is written again here in numpy, the way MODELS.md 9 states it, from the logged q, q', the forces
F_h and F_e, and the sample each side holds (tests/spec_model.py's independent packet process); the
expected torques, energies, tanks and estimates are compared with the log at every step.

Tolerances: torques are recomputed from exactly logged floats in a different order of operations, so
they agree to rounding: 1e-10 N m on torques of at most a few hundred N m (as tests/test_laws.py). The
energies are running sums of ~300 products dt f . v, each rounded at 1e-16 relative: 1e-11 J on books of
O(1) J leaves room while a step taken at the wrong sample (a change of dt f . v ~ 1e-4 J) is caught.
"""

import math

import numpy as np
import pytest
from spec_model import base_args, direction, gravity, gravity_theta, run_and_read, tip_and_velocity

from telesurg.library import resolve
from telesurg.scenario import ScenarioError, load_scenario

ATOL = 1e-10
EATOL = 1e-11

ARMS = ["master.m1=1.7", "master.m2=3.1", "master.q0=[0.3, 0.2]", "slave.m1=2.9", "slave.m2=1.3",
        "slave.q0=[-0.2, 0.5]", "slave.dq0=[0.4, -0.3]", "operator.intent_omega=20"]
CONSTANT = ["channel.forward_delay=0.03", "channel.backward_delay=0.07"]
RANDOM = ["channel.forward_delay=0.02", "channel.backward_delay=0.04", 'channel.jitter="normal"',
          "channel.jitter_scale=0.006", 'channel.loss="gilbert_elliott"', "channel.ge_good_to_bad=0.05",
          "channel.ge_bad_to_good=0.3", "channel.send_period=0.002", "channel.delay_amplitude=0.005",
          "channel.delay_frequency=3", "channel.seed=11"]
ZERO = ["channel.forward_delay=0.0", "channel.backward_delay=0.0"]
SIDES = ("master", "slave")


def logged(tmp_path, law, *overrides, channel=CONSTANT, duration=0.3):
    s = load_scenario(None, [*base_args(duration), f'controller.law="{law}"', *ARMS, *channel, *overrides])
    log, summary = run_and_read(s, tmp_path, scene=False)
    assert summary["status"] == "ok"
    assert log.t.size == s.steps + 1
    return s, log, summary


def jacobian(q, l1, l2):
    """planar2's tip Jacobian d(x, y)/dq, written from its forward kinematics."""
    s1, c1, s12, c12 = math.sin(q[0]), math.cos(q[0]), math.sin(q[0] + q[1]), math.cos(q[0] + q[1])
    return np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])


class Book:
    """MODELS.md 9.1's observer for one side: P = -f . v into E_in or E_out, d into D."""

    def __init__(self):
        self.inn = self.out = self.dissipated = 0.0

    def add(self, f, v, dt, d=0.0):
        power = -float(np.dot(f, v))
        if power > 0:
            self.inn += dt * power
        else:
            self.out -= dt * power
        self.dissipated += dt * d


def check_books(log, books_at):
    """The logged energy fields against the re-derived books at every step."""
    for k, books in books_at:
        for side in SIDES:
            b = books[side]
            assert log[f"energy.{side}_in"][k] == pytest.approx(b[0], abs=EATOL)
            assert log[f"energy.{side}_out"][k] == pytest.approx(b[1], abs=EATOL)
            assert log[f"energy.{side}_dissipated"][k] == pytest.approx(b[2], abs=EATOL)


def setting(s, log, mode, law_gravity=True):
    dt = s.simulation.timestep
    forward, backward = direction(s, "forward"), direction(s, "backward")
    g = {side: gravity(log[f"{side}.q"], gravity_theta(mode, s, side), getattr(s, side).l1, s.simulation.gravity)
         for side in SIDES}
    jac = {side: [jacobian(q, getattr(s, side).l1, getattr(s, side).l2) for q in log[f"{side}.q"]] for side in SIDES}
    measured = {"master": np.array([j.T @ f for j, f in zip(jac["master"], log["operator_force"])]),
                "slave": np.array([j.T @ f for j, f in zip(jac["slave"], log["tissue_force"])])}
    return dt, forward.source(), backward.source(), g, measured


# -- tdpa ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("base,channel,threshold", [("pp", CONSTANT, 0.0), ("pf", CONSTANT, 0.0),
                                                    ("pp", RANDOM, 0.0), ("pf", RANDOM, 0.3), ("pp", ZERO, 0.0)],
                         ids=["pp", "pf", "pp-random", "pf-random-threshold", "pp-no-delay"])
def test_tdpa_observers_and_controllers(tmp_path, base, channel, threshold):
    """MODELS.md 9.2 step by step: the slave's spring on q_d(k), the admittance PC on v = (q_m,held -
    q_d) / dt, the master's impedance PC with beta = -W / (dt |q_m'|^2), each packet carrying E_in(k-1)."""
    k_, b_ = 80.0, 3.0  # light damping, so that the PCs act
    s, log, summary = logged(tmp_path, "tdpa", f'controller.tdpa.base="{base}"', f"controller.tdpa.stiffness={k_}",
                             f"controller.tdpa.damping={b_}", f"controller.tdpa.velocity_threshold={threshold}",
                             'controller.tdpa.gravity="true"', "operator.intent_amplitude=20", channel=channel)
    dt, fsrc, bsrc, g, measured = setting(s, log, "true")
    qm, dqm, qs, dqs = log["master.q"], log["master.dq"], log["slave.q"], log["slave.dq"]
    n = log.t.size
    books = {side: Book() for side in SIDES}
    sent_in = {side: np.zeros(n) for side in SIDES}  # E_in(k-1) in packet k
    f_s = np.zeros((n, 2))
    q_d = qm[0].copy()
    acted = {"master": 0, "slave": 0}
    worst = {"master": -np.inf, "slave": -np.inf}
    history = []
    for k in range(n):
        for side in SIDES:
            sent_in[side][k] = books[side].inn
        f_s[k] = measured["slave"][k] if base == "pf" else k_ * (q_d - qs[k])
        # the slave
        np.testing.assert_allclose(log["slave.tau"][k], g["slave"][k] + k_ * (q_d - qs[k]) - b_ * dqs[k], atol=ATOL,
                                   rtol=0)
        allowance = sent_in["master"][fsrc[k]]
        v = (qm[fsrc[k]] - q_d) / dt
        f = f_s[k]
        prime = -f @ v
        w = allowance - (books["slave"].out + dt * max(-prime, 0.0))
        d = 0.0
        if prime < 0 and w < 0:
            v = v + w / (dt * (f @ f)) * f
            d = -w / dt
            acted["slave"] += 1
        books["slave"].add(f, v, dt, d)
        worst["slave"] = max(worst["slave"], books["slave"].out - allowance)
        q_d = q_d + dt * v
        # the master
        allowance = sent_in["slave"][bsrc[k]]
        fb = f_s[bsrc[k]]
        prime = fb @ dqm[k]
        w = allowance - (books["master"].out + dt * max(-prime, 0.0))
        speed = float(np.linalg.norm(dqm[k]))
        beta = -w / (dt * speed ** 2) if prime < 0 and w < 0 and speed > threshold else 0.0
        acted["master"] += beta > 0
        force = -fb - beta * dqm[k]
        np.testing.assert_allclose(log["master.tau"][k], g["master"][k] + force - b_ * dqm[k], atol=ATOL, rtol=0)
        books["master"].add(force, dqm[k], dt, beta * speed ** 2)
        worst["master"] = max(worst["master"], books["master"].out - allowance)
        history.append((k, {side: (b.inn, b.out, b.dissipated) for side, b in books.items()}))
    check_books(log, history)
    assert acted["master"] > 0 and acted["slave"] > 0  # both controllers were exercised
    for side in SIDES:
        assert summary["passivity"]["violation"][side] == pytest.approx(worst[side], abs=EATOL)
        if threshold == 0.0:
            assert summary["passivity"]["violation"][side] <= 1e-12  # E_out(k) <= A(k), to rounding


# -- energy_tank ---------------------------------------------------------------------------------

@pytest.mark.parametrize("base,channel,start", [("pd", CONSTANT, "apart"), ("pf", CONSTANT, "together"),
                                                ("pd", RANDOM, "together"), ("pf", ZERO, "apart"),
                                                ("pd", RANDOM, "apart")])
def test_energy_tank_layers(tmp_path, base, channel, start):
    """MODELS.md 9.3 in order: send rho max(H - H_max, 0), credit the held cumulative S, scale tau_d so H
    stays at H_min; the tank's violation is max (H_min - H). Arms that start apart drain the tanks (the
    scaling acts); arms that start together fill them from the hand's work (energy is sent)."""
    k_, b_, h0, hmin, hmax, rho = 90.0, 15.0, 0.002, 0.001, 0.004, 0.2
    together = ["slave.q0=[0.3, 0.2]", "slave.dq0=[0, 0]"] if start == "together" else []
    s, log, summary = logged(tmp_path, "energy_tank", f'controller.energy_tank.base="{base}"',
                             f"controller.energy_tank.stiffness={k_}", f"controller.energy_tank.damping={b_}",
                             f"controller.energy_tank.tank_initial={h0}", f"controller.energy_tank.tank_min={hmin}",
                             f"controller.energy_tank.tank_max={hmax}", f"controller.energy_tank.transfer={rho}",
                             'controller.energy_tank.gravity="true"', "operator.intent_amplitude=20",
                             *together, channel=channel)
    dt, fsrc, bsrc, g, measured = setting(s, log, "true")
    n = log.t.size
    tank = {side: h0 for side in SIDES}
    sent = {side: 0.0 for side in SIDES}
    credited = {side: 0.0 for side in SIDES}
    packet_sent = {side: np.zeros(n) for side in SIDES}  # S(k-1) + e(k) in packet k
    signal = {side: np.zeros((n, 2)) for side in SIDES}
    books = {side: Book() for side in SIDES}
    scaled = 0
    history = []
    for k in range(n):
        for side in SIDES:
            e = rho * max(tank[side] - hmax, 0.0)
            packet_sent[side][k] = sent[side] + e
            signal[side][k] = measured["slave"][k] if (base == "pf" and side == "slave") else log[f"{side}.q"][k]
        for side, other, src in (("master", "slave", bsrc), ("slave", "master", fsrc)):
            q, dq = log[f"{side}.q"][k], log[f"{side}.dq"][k]
            e = rho * max(tank[side] - hmax, 0.0)
            tank[side] -= e
            sent[side] += e
            held = packet_sent[other][src[k]]
            tank[side] += held - credited[side]
            credited[side] = held
            if base == "pf" and side == "master":
                desired = -signal["slave"][src[k]] - b_ * dq
            else:
                desired = k_ * (signal[other][src[k]] - q) - b_ * dq
            payment = dt * (desired @ dq)
            scale = 1.0
            if payment > 0 and tank[side] - payment < hmin:
                scale = max((tank[side] - hmin) / payment, 0.0)
                scaled += 1
            torque = scale * desired
            np.testing.assert_allclose(log[f"{side}.tau"][k], g[side][k] + torque, atol=ATOL, rtol=0)
            tank[side] -= dt * (torque @ dq)
            books[side].add(torque, dq, dt, scale * b_ * (dq @ dq))
            assert log[f"tank.{side}"][k] == pytest.approx(tank[side], abs=EATOL)
            assert tank[side] >= hmin - 1e-12
        history.append((k, {side: (b.inn, b.out, b.dissipated) for side, b in books.items()}))
    check_books(log, history)
    if start == "apart":
        assert scaled > 0  # the passivity layer acted
    else:
        assert sent["master"] > 0 and sent["slave"] > 0  # energy went both ways
    for side in SIDES:
        lowest = min(h0, log[f"tank.{side}"].min())
        assert summary["passivity"]["violation"][side] == pytest.approx(hmin - lowest, abs=EATOL)
        assert summary["passivity"]["violation"][side] <= 1e-12


def test_energy_tank_levels_must_be_ordered():
    with pytest.raises(ScenarioError, match="tank_min < tank_initial <= tank_max"):
        load_scenario(None, ['controller.law="energy_tank"', "controller.energy_tank.tank_initial=2.0"])


# -- four_channel --------------------------------------------------------------------------------

@pytest.mark.parametrize("case", ["transparent-damper", "transparent-rigid", "explicit"])
@pytest.mark.parametrize("channel", [CONSTANT, RANDOM, ZERO], ids=["constant", "random", "zero"])
def test_four_channel_torques(tmp_path, case, channel):
    """MODELS.md 9.4: tau_c,m = -C_m(q_m) - C_4(q_s,held) + C_6 tau_h - C_2 tau_e,held, tau_c,s = -C_s(q_s) +
    C_1(q_m,held) + C_3 tau_h,held - C_5 tau_e, each C a PD; transparent = true derives C_1..C_4."""
    cmv, cmp_, csv, csp, c5, c6, b = 15.0, 90.0, 12.0, 70.0, -0.3, 0.4, 0.7
    keys = [f"controller.four_channel.cm_velocity={cmv}", f"controller.four_channel.cm_position={cmp_}",
            f"controller.four_channel.cs_velocity={csv}", f"controller.four_channel.cs_position={csp}",
            f"controller.four_channel.c5={c5}", f"controller.four_channel.c6={c6}",
            'controller.four_channel.gravity="true"', f"controller.four_channel.nominal_damping={b}"]
    alpha = 0.0
    if case == "explicit":
        c1, c4, c2, c3 = (5.0, 40.0), (-6.0, -30.0), 0.6, 0.8
        keys += ["controller.four_channel.transparent=false", f"controller.four_channel.c1_velocity={c1[0]}",
                 f"controller.four_channel.c1_position={c1[1]}", f"controller.four_channel.c4_velocity={c4[0]}",
                 f"controller.four_channel.c4_position={c4[1]}", f"controller.four_channel.c2={c2}",
                 f"controller.four_channel.c3={c3}"]
    else:
        c1, c4, c2, c3 = (b + csv, csp), (-(b + cmv), -cmp_), 1 + c6, 1 + c5
        alpha = 0.0 if case == "transparent-damper" else 0.4
        keys += [f'controller.four_channel.nominal="{"damper" if alpha == 0 else "rigid_body"}"',
                 f"controller.four_channel.inertia={alpha if alpha else 0.5}"]
    s, log, summary = logged(tmp_path, "four_channel", *keys, channel=channel)
    dt, fsrc, bsrc, g, measured = setting(s, log, "true")
    from telesurg.dynamics import coriolis_matrix, mass_matrix, theta_from_masses

    theta = {side: theta_from_masses(getattr(s, side).m1, getattr(s, side).m2, getattr(s, side).l1,
                                     getattr(s, side).l2) for side in SIDES}
    dq = {side: log[f"{side}.dq"] for side in SIDES}
    accel = {side: np.vstack([np.zeros((1, 2)), np.diff(dq[side], axis=0) / dt]) for side in SIDES}
    books = {side: Book() for side in SIDES}
    history = []
    for k in range(log.t.size):
        for side, other, src in (("master", "slave", bsrc), ("slave", "master", fsrc)):
            q, v, j = log[f"{side}.q"][k], dq[side][k], src[k]
            own = (cmv, cmp_) if side == "master" else (csv, csp)
            if side == "master":
                coupling = (-(own[0] * v + own[1] * q) - (c4[0] * dq[other][j] + c4[1] * log[f"{other}.q"][j])
                            + c6 * measured["master"][k] - c2 * measured["slave"][j])
            else:
                coupling = (-(own[0] * v + own[1] * q) + (c1[0] * dq[other][j] + c1[1] * log[f"{other}.q"][j])
                            + c3 * measured["master"][j] - c5 * measured["slave"][k])
            if alpha:
                coupling = coupling + (mass_matrix(q, theta[side]) @ (alpha * accel[other][j])
                                       + coriolis_matrix(q, v, theta[side]) @ dq[other][j])
            np.testing.assert_allclose(log[f"{side}.tau"][k], g[side][k] + coupling, atol=1e-9, rtol=0)
            books[side].add(coupling, v, dt, own[0] * (v @ v))
        history.append((k, {side: (b_.inn, b_.out, b_.dissipated) for side, b_ in books.items()}))
    check_books(log, history)


def test_four_channel_refuses_a_channel_that_transparent_derives():
    with pytest.raises(ScenarioError, match="transparent = true derives"):
        load_scenario(None, ['controller.law="four_channel"', "controller.four_channel.c2=0.5"])


# -- mmt -----------------------------------------------------------------------------------------

ELASTIC_PRESS = ['tissue.model="elastic"', 'tissue.contact="unilateral"', "tissue.surface_amplitude=0",
                 "tissue.active_amplitude=0", "slave.q0=[0.3, 0.2]", "slave.dq0=[0, 0]",
                 "operator.intent_direction=[0, -1]", "operator.intent_amplitude=3", "operator.intent_omega=1.0",
                 'controller.mmt.gravity="true"']


@pytest.mark.parametrize("channel", [CONSTANT, RANDOM], ids=["constant", "random"])
def test_mmt_estimator_and_rendering(tmp_path, channel):
    """MODELS.md 9.5 step by step: the slave's P+d on the held q_m; in contact, the normal from the summed
    -F_e and one RLS step on f = k (z_0 - z) - b z'; the master renders the held model at its own tip."""
    k_, b_, lam, p0, fc, least = 300.0, 30.0, 0.995, 1e3, 0.05, 5
    s, log, summary = logged(tmp_path, "mmt", *ELASTIC_PRESS, f"controller.mmt.stiffness={k_}",
                             f"controller.mmt.damping={b_}", f"controller.mmt.forgetting={lam}",
                             f"controller.mmt.covariance={p0}", f"controller.mmt.contact_force={fc}",
                             f"controller.mmt.min_samples={least}", "operator.intent_amplitude=8",
                             channel=channel, duration=1.0)
    dt, fsrc, bsrc, g, _ = setting(s, log, "true")
    qm, dqm, qs, dqs = log["master.q"], log["master.dq"], log["slave.q"], log["slave.dq"]
    tip = {side: tip_and_velocity(log[f"{side}.q"], log[f"{side}.dq"], getattr(s, side).l1, getattr(s, side).l2)
           for side in SIDES}
    fe = log["tissue_force"]
    theta, cov, total, samples = np.zeros(3), p0 * np.eye(3), np.zeros(2), 0
    model = []  # the slave's message at each step: (valid, k, b, z_0, n)
    books = {side: Book() for side in SIDES}
    rest, normal = 0.0, np.zeros(2)
    history = []
    for k in range(log.t.size):
        model.append((samples >= least and theta[0] > 0, theta[0], theta[1], rest, normal.copy()))
        # the slave
        coupling = k_ * (qm[fsrc[k]] - qs[k]) - b_ * dqs[k]
        np.testing.assert_allclose(log["slave.tau"][k], g["slave"][k] + coupling, atol=ATOL, rtol=0)
        books["slave"].add(coupling, dqs[k], dt, b_ * (dqs[k] @ dqs[k]))
        if np.linalg.norm(fe[k]) > fc:
            total = total - fe[k]
            normal = total / np.linalg.norm(total)
            z, rate, f = tip["slave"][0][k] @ normal, tip["slave"][1][k] @ normal, -fe[k] @ normal
            phi = np.array([-z, -rate, 1.0])
            gain = cov @ phi / (lam + phi @ cov @ phi)
            theta = theta + gain * (f - phi @ theta)
            cov = (cov - np.outer(gain, phi @ cov)) / lam
            samples += 1
            rest = theta[2] / theta[0]
        for name, value in (("stiffness", theta[0]), ("damping", theta[1]), ("rest", rest), ("samples", samples)):
            assert log[f"mmt.{name}"][k] == pytest.approx(value, rel=1e-9, abs=1e-9)
        # the master, on the model it holds
        valid, kk, bb, z0, n_ = model[bsrc[k]]
        rendered = np.zeros(2)
        if valid:
            z, rate = tip["master"][0][k] @ n_, tip["master"][1][k] @ n_
            if z < z0:
                rendered = (kk * (z0 - z) - bb * rate) * n_
        np.testing.assert_allclose(log["mmt.rendered_force"][k], rendered, rtol=1e-9, atol=1e-9)
        torque = jacobian(qm[k], s.master.l1, s.master.l2).T @ rendered
        np.testing.assert_allclose(log["master.tau"][k], g["master"][k] + torque - b_ * dqm[k], atol=1e-9, rtol=0)
        books["master"].add(torque, dqm[k], dt)
        history.append((k, {side: (b.inn, b.out, b.dissipated) for side, b in books.items()}))
    check_books(log, history)
    assert samples > 100 and any(m[0] for m in model)  # the estimator ran, and the master rendered


def test_mmt_learns_a_stationary_elastic_tissue_and_its_force_leads_the_delayed_one(tmp_path):
    """On a stationary elastic tissue the estimate converges to the true k within 5% (it reaches 1e-4
    here), and the master's rendered force leads the force a force-reflecting master would feel, F_e(t -
    T_b), by the round trip T_f + T_b: the cross-correlation peaks there, within two log samples (the
    slave's stiff P+d adds a few ms of its own lag)."""
    tf, tb = 0.1, 0.15
    s = load_scenario(None, ['controller.law="mmt"', *ELASTIC_PRESS, "controller.mmt.stiffness=3000",
                             "controller.mmt.damping=150", f"channel.forward_delay={tf}",
                             f"channel.backward_delay={tb}", "simulation.duration=20"])
    log, summary = run_and_read(s, tmp_path, scene=False)
    assert summary["status"] == "ok"
    m = summary["mmt"]
    assert m["true_stiffness"] == s.tissue.elastic.stiffness
    assert abs(m["stiffness_error"]) < 1e-4
    t, k = log.t, log["mmt.stiffness"]
    settled = t[np.flatnonzero(np.abs(k / m["true_stiffness"] - 1) >= 0.05)[-1] + 1]
    assert settled < 5.0  # within 5% after the first press, and stays there
    dt = t[1] - t[0]
    rendered, pushed = log["mmt.rendered_force"][:, 1], -log["tissue_force"][:, 1]
    shift = round(tb / dt)
    felt = np.concatenate([np.zeros(shift), pushed[:-shift]])  # what a P-F master would hold
    lags = np.arange(round(0.6 / dt))
    correlation = [rendered[:rendered.size - lag] @ felt[lag:] for lag in lags]
    assert abs(lags[int(np.argmax(correlation))] * dt - (tf + tb)) <= 2 * dt + 1e-12


# -- the books of the earlier laws ---------------------------------------------------------------

@pytest.mark.parametrize("law", ["pd", "passive_pd", "wave"])
def test_the_earlier_laws_keep_their_books(tmp_path, law):
    """pd and passive_pd: port (tau - g, q'), d = B |q'|^2 or (K_dis + P_eps) |q'|^2; wave: the master's port
    (g - tau, ...) gives E_in - E_out = sum dt tau_c,m . q_m' (MODELS.md 9.1), and the violation is
    E_out - A with A the other side's E_in(k-1) in the held packet."""
    s, log, summary = logged(tmp_path, law, f'controller.{law}.gravity="true"', channel=RANDOM)
    dt, fsrc, bsrc, g, _ = setting(s, log, "true")
    c = getattr(s.controller, law)
    books = {side: Book() for side in SIDES}
    history, worst = [], {side: -np.inf for side in SIDES}
    sent_in = {side: np.zeros(log.t.size) for side in SIDES}
    for k in range(log.t.size):
        for side in SIDES:
            sent_in[side][k] = books[side].inn
        for side, other, src in (("master", "slave", bsrc), ("slave", "master", fsrc)):
            dq, coupling = log[f"{side}.dq"][k], log[f"{side}.tau"][k] - g[side][k]
            if law == "pd":
                d = c.damping * (dq @ dq)
            elif law == "passive_pd":
                d = (summary_dissipation(s) + c.extra_damping) * (dq @ dq)
            else:
                d = 0.0
            if law == "wave" and side == "slave":
                continue  # its port sees the commanded velocity (tests/test_laws.py re-derives the waves)
            books[side].add(coupling, dq, dt, d)
            worst[side] = max(worst[side], books[side].out - sent_in[other][src[k]])
        history.append((k, {side: (b.inn, b.out, b.dissipated) for side, b in books.items()}))
    for k, b in history:
        for side in ("master",) if law == "wave" else SIDES:
            assert log[f"energy.{side}_in"][k] == pytest.approx(b[side][0], abs=1e-9)
            assert log[f"energy.{side}_out"][k] == pytest.approx(b[side][1], abs=1e-9)
            assert log[f"energy.{side}_dissipated"][k] == pytest.approx(b[side][2], abs=1e-9)
    if law != "wave":  # (wave's allowance needs the slave's book, not re-derived here)
        for side in SIDES:
            assert summary["passivity"]["violation"][side] == pytest.approx(worst[side], abs=1e-9)


def summary_dissipation(s):
    c = s.controller.passive_pd
    if c.dissipation is not None:
        return c.dissipation
    return (s.channel.forward_delay + s.channel.backward_delay) / 2 * c.stiffness


# -- what the issue asks of them -----------------------------------------------------------------

NETWORKS = {"lan": ['channel.preset="lan"'], "metro_5g": ['channel.preset="metro_5g"'],
            "transatlantic": ['channel.preset="transatlantic"'], "satellite": ['channel.preset="satellite"'],
            "2 s constant": ["channel.preset=\"none\"", "channel.forward_delay=2.0", "channel.backward_delay=2.0"],
            "30% Gilbert-Elliott": ['channel.preset="none"', 'channel.loss="gilbert_elliott"',
                                    "channel.ge_good_to_bad=0.15", "channel.ge_bad_to_good=0.35",
                                    "channel.forward_delay=0.1", "channel.backward_delay=0.1"]}
PASSIVE = {"tdpa pp": ['controller.law="tdpa"'], "tdpa pf": ['controller.law="tdpa"', 'controller.tdpa.base="pf"'],
           "energy_tank pd": ['controller.law="energy_tank"'],
           "energy_tank pf": ['controller.law="energy_tank"', 'controller.energy_tank.base="pf"']}


def test_plain_pd_diverges_on_the_passivity_satellite_scenario(tmp_path):
    import json

    from telesurg.runner import simulate

    result = simulate(load_scenario(resolve("passivity-satellite"), []), tmp_path, progress=False, scene=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert result.status == summary["status"] == "diverged"
    assert 5.0 < summary["diverged_time"] < 8.0


@pytest.mark.parametrize("network", list(NETWORKS))
@pytest.mark.parametrize("law", list(PASSIVE))
def test_tdpa_and_energy_tank_stay_passive_and_bounded_at_the_gains_where_pd_diverges(tmp_path, law, network):
    """On every preset, a 2 s constant delay and 30% Gilbert-Elliott loss: no divergence over 20 s, the
    slave's joints within half a turn, and the passivity violation <= 0 within rounding (1e-12 of the
    energy through the ports: the books are sums of 2e4 products, each rounded at 1e-16)."""
    s = load_scenario(resolve("passivity-satellite"), [*PASSIVE[law], *NETWORKS[network]])
    log, summary = run_and_read(s, tmp_path, scene=False)
    assert summary["status"] == "ok"
    assert np.abs(log["slave.q"]).max() < math.pi
    p = summary["passivity"]
    through = sum(abs(v) for v in p["energy"].values())
    for side in SIDES:
        assert p["violation"][side] <= 1e-12 * max(through, 1.0)


def test_four_channel_is_transparent_without_delay_and_loses_it_under_delay(tmp_path):
    """On the paper's scenario (its tissue, its operator, the arms starting apart), transparent = true
    with the rigid-body nominal model gives RMS |tau_h - tau_e| below 5% of RMS |tau_e| without delay; the
    same law with 0.2 s each way is several times worse (the known loss of transparency under delay)."""
    errors = {}
    for delay in (0.0, 0.2):
        s = load_scenario(None, ['controller.law="four_channel"', 'controller.four_channel.gravity="true"',
                                 f"channel.forward_delay={delay}", f"channel.backward_delay={delay}",
                                 "simulation.duration=20"])
        _, summary = run_and_read(s, tmp_path / str(delay), scene=False)
        errors[delay] = summary["transparency"]["relative_error"]
    assert errors[0.0] < 0.05
    assert errors[0.2] > 4 * errors[0.0]


# -- both engines, bit for bit -------------------------------------------------------------------

PSM_GAINS = {"stiffness": "[20.0, 20.0, 300.0, 0.05, 0.05, 0.05, 0.01]",
             "damping": "[2.0, 2.0, 20.0, 0.005, 0.005, 0.005, 0.001]"}


def law_gains(law: str) -> list[str]:
    """The PSM's joint gains in each law's own keys (four_channel: its local and, transparent, cross channels)."""
    if law == "four_channel":
        return [f"controller.four_channel.cm_position={PSM_GAINS['stiffness']}",
                f"controller.four_channel.cs_position={PSM_GAINS['stiffness']}",
                f"controller.four_channel.cm_velocity={PSM_GAINS['damping']}",
                f"controller.four_channel.cs_velocity={PSM_GAINS['damping']}"]
    return [f"controller.{law}.{key}={value}" for key, value in PSM_GAINS.items()]


@pytest.mark.parametrize("arm", ["planar2", "psm"])
@pytest.mark.parametrize("law", ["tdpa", "energy_tank", "four_channel", "mmt"])
def test_both_engines_agree_bit_for_bit_under_a_random_channel(tmp_path, law, arm):
    """Every /telesurg/state message (energy books and estimates included) and summary.json, byte for byte,
    with jitter, bursty loss, a send period and a sinusoidal delay; on planar2 and on twin PSMs in contact
    with a heart wall (psm-palpation's)."""
    import json

    from test_engines import WALL, messages

    from telesurg.runner import simulate

    if arm == "planar2":
        base, overrides = None, [f'controller.law="{law}"', "simulation.duration=0.5", "simulation.log_rate=1000",
                                 *RANDOM, 'tissue.contact="unilateral"', "tissue.surface_offset=0.002"]
    else:
        base, overrides = resolve("psm-palpation"), [f'controller.law="{law}"', *law_gains(law),
                                                     "simulation.duration=3.0", *RANDOM]
    results = {}
    for engine in ("native", "python"):
        out = tmp_path / engine
        result = simulate(load_scenario(base, [*overrides, f'simulation.engine="{engine}"']), out, progress=False,
                          scene=False)
        summary = json.loads((out / "summary.json").read_text())
        results[engine] = (result.status, messages(out), {k: v for k, v in summary.items() if k not in WALL})
    assert results["native"][0] == results["python"][0] == "ok"
    assert len(results["native"][1]) > 100
    assert results["native"][1] == results["python"][1]
    assert results["native"][2] == results["python"][2]
    last_state = next(data for topic, _, data in reversed(results["native"][1]) if topic.endswith("state"))
    assert "passivity" in results["native"][2] and "energy" in json.loads(last_state)


def test_the_closing_lines_say_the_passivity_violation_and_the_estimate(tmp_path):
    from _cli import cli

    status, out, _ = cli("run", "passivity-satellite", "--set", 'controller.law="energy_tank"', "--set",
                         "simulation.duration=1", "--out", str(tmp_path / "tank"), "--no-scene")
    assert status == 0
    line = next(line for line in out.splitlines() if line.startswith("passivity: "))
    assert "largest E_out - allowance master" in line and "lowest tanks" in line
    status, out, _ = cli("run", "--set", 'controller.law="mmt"', *[a for x in ELASTIC_PRESS for a in ("--set", x)],
                         "--set", "simulation.duration=2", "--out", str(tmp_path / "mmt"), "--no-scene")
    assert status == 0
    line = next(line for line in out.splitlines() if line.startswith("mmt: "))
    assert "estimated stiffness" in line and "off the tissue's 100.76 N/m" in line
