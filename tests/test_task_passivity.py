"""The passivity laws on the task-space port (MODELS.md 9.6), re-derived from logged MTM-to-PSM runs.

The master's tip velocity x_m' is MuJoCo's (mj_jacSite at the logged pose, times the logged q_m'); the
held sample's send step comes from tests/spec_model.py's independent packet process; each packet's
allowance is the sender's logged E_in one step before it was sent. Tolerances: forces to 1e-9 N (the
same products in another order, on forces of a few N); energies to 1e-11 J (sums of ~1000 products of
O(1e-3) J each, rounded at 1e-16).
"""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest
from spec_model import direction

from telesurg.library import resolve
from telesurg.mcaplog import read_pose_log, read_state_log
from telesurg.model import build_plant
from telesurg.runner import simulate
from telesurg.scenario import ScenarioError, load_scenario

CHANNEL = ["channel.forward_delay=0.02", "channel.backward_delay=0.03", 'channel.jitter="normal"',
           "channel.jitter_scale=0.004", 'channel.loss="gilbert_elliott"', "channel.ge_good_to_bad=0.05",
           "channel.ge_bad_to_good=0.3", "channel.seed=5"]
PRESS = ["simulation.duration=1.5", "simulation.log_rate=1000", "teleop.force_scale=40"]  # an active network


def run(tmp_path, law, *overrides, base="dvrk-palpation"):
    s = load_scenario(resolve(base), [f'controller.law="{law}"', *PRESS, *overrides])
    out = tmp_path / law
    result = simulate(s, out, progress=False, scene=False)
    assert result.status == "ok", result.message
    return s, read_state_log(out), json.loads((out / "summary.json").read_text()), out


def tip_velocity(s, out, log, side: str = "master") -> np.ndarray:
    """x'(k) = J(q(k)) q'(k) of one side's tip, J from MuJoCo's mj_jacSite at the logged pose."""
    plant = build_plant(s)
    model, data = plant.model, mujoco.MjData(plant.model)
    ids = plant.arm(side)
    dofs = list(ids.structure.dofs)
    poses = read_pose_log(out)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    velocity = np.zeros((log.t.size, 3))
    for k in range(log.t.size):
        data.qpos[:] = poses.qpos[k]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, jacp, jacr, ids.structure.tip_site)
        velocity[k] = jacp[:, dofs] @ log[f"{side}.dq"][k]
    return velocity


def sent_energy(log, side, steps):
    """E_in(k-1) of ``side`` for each send step k (0 for k = 0): what its packet k carries."""
    e = log[f"energy.{side}_in"]
    return np.where(steps > 0, e[np.maximum(steps - 1, 0)], 0.0)


@pytest.mark.parametrize("force_scale,acts", [(40.0, "master"), (0.02, "slave")])
def test_task_tdpa_controllers_re_derived(tmp_path, force_scale, acts):
    """MODELS.md 9.6: the master's F_m = -k_f R^T F_e,held - beta x_m' with beta from its observer; the
    slave's PC on v = (p* - p_d) / dt, whose book (F_e, v) is replayed from the logged target. A large
    k_f makes the master's PC act (it would put out more than the slave took in); one below s the
    slave's (the slave's output over the master's input is s / k_f: the hand's work, reflected that
    weakly, cannot pay for pressing the tissue)."""
    s, log, summary, out = run(tmp_path, "task_tdpa", *CHANNEL, f"teleop.force_scale={force_scale}")
    dt, k_f = s.simulation.timestep, s.teleop.resolved_force_scale
    fsrc, bsrc = direction(s, "forward").source(), direction(s, "backward").source()
    xm = tip_velocity(s, out, log)
    fe, fm = log["tissue_force"], log["task.feedback_force"]
    allowance_m = sent_energy(log, "slave", bsrc)
    allowance_s = sent_energy(log, "master", fsrc)
    e_out = {"master": 0.0, "slave": 0.0}
    e_in = {"master": 0.0, "slave": 0.0}
    p_d = log["slave.tip"][0].copy()
    acted = {"master": 0, "slave": 0}
    for k in range(log.t.size):
        # the master
        force = -k_f * fe[bsrc[k]]
        power = -force @ xm[k]
        w = allowance_m[k] - (e_out["master"] + dt * max(-power, 0.0))
        if power < 0 and w < 0:
            force = force + w / (dt * (xm[k] @ xm[k])) * xm[k]
            acted["master"] += 1
        np.testing.assert_allclose(fm[k], force, rtol=0, atol=1e-9)
        p = -fm[k] @ xm[k]
        e_in["master"] += dt * max(p, 0.0)
        e_out["master"] += dt * max(-p, 0.0)
        assert log["energy.master_out"][k] == pytest.approx(e_out["master"], abs=1e-11)
        assert e_out["master"] <= allowance_m[k] + 1e-15
        # the slave
        v = (log["task.target"][k] - p_d) / dt
        power = -fe[k] @ v
        w = allowance_s[k] - (e_out["slave"] + dt * max(-power, 0.0))
        if power < 0 and w < 0:
            v = v + w / (dt * (fe[k] @ fe[k])) * fe[k]
            acted["slave"] += 1
        p = -fe[k] @ v
        e_in["slave"] += dt * max(p, 0.0)
        e_out["slave"] += dt * max(-p, 0.0)
        assert log["energy.slave_in"][k] == pytest.approx(e_in["slave"], abs=1e-11)
        assert log["energy.slave_out"][k] == pytest.approx(e_out["slave"], abs=1e-11)
        p_d = p_d + dt * v
    assert acted[acts] > 0
    for side in ("master", "slave"):
        assert summary["passivity"]["violation"][side] <= 1e-15


def test_task_pf_s_books_show_its_scaled_network_is_active_and_task_tdpa_makes_it_passive(tmp_path):
    """With k_f = 40 and s = 0.2, task_pf's force-reflecting two-port gives out far more than it takes
    in (k_f / s = 200); task_tdpa at the same gains never does."""
    _, _, pf, _ = run(tmp_path, "task_pf", *CHANNEL)
    _, _, tdpa, _ = run(tmp_path, "task_tdpa", *CHANNEL)
    assert pf["passivity"]["violation"]["master"] > 0.01
    assert max(tdpa["passivity"]["violation"].values()) <= 1e-15


def test_task_tank_keeps_both_tanks_at_or_above_their_floor_and_scales_only_down(tmp_path):
    """H >= H_min at every step on both sides; the master's F_m is task_pf's -k_f R^T F_e,held times a
    factor in [0, 1] (the tank scales, never turns or grows it); the violation is H_min - min H <= 0."""
    s, log, summary, _ = run(tmp_path, "task_tank", *CHANNEL, "controller.task_tank.tank_initial=0.05",
                             "controller.task_tank.tank_max=0.1")
    h_min = s.controller.task_tank.tank_min
    for side in ("master", "slave"):
        assert log[f"tank.{side}"].min() >= h_min - 1e-12
        assert summary["passivity"]["violation"][side] <= 1e-12
    bsrc = direction(s, "backward").source()
    desired = -s.teleop.resolved_force_scale * log["tissue_force"][bsrc]
    fm = log["task.feedback_force"]
    scaled = 0
    for k in range(log.t.size):
        size = desired[k] @ desired[k]
        if size < 1e-18:
            assert np.abs(fm[k]).max() < 1e-12
            continue
        ratio = (fm[k] @ desired[k]) / size
        assert -1e-12 <= ratio <= 1.0 + 1e-12
        np.testing.assert_allclose(fm[k], ratio * desired[k], rtol=0, atol=1e-9)
        scaled += ratio < 1.0 - 1e-9
    assert scaled > 0  # the tank acted


@pytest.mark.parametrize("law", ["task_tdpa", "task_tank"])
def test_both_engines_agree_bit_for_bit(tmp_path, law):
    from test_engines import WALL, messages

    results = {}
    for engine in ("native", "python"):
        s = load_scenario(resolve("dvrk-palpation"), [f'controller.law="{law}"', *PRESS, *CHANNEL,
                                                      "simulation.duration=0.6", f'simulation.engine="{engine}"'])
        out = tmp_path / engine
        simulate(s, out, progress=False, scene=False)
        summary = json.loads((out / "summary.json").read_text())
        results[engine] = (messages(out), {k: v for k, v in summary.items() if k not in WALL})
    assert results["native"] == results["python"]


def test_task_tank_levels_must_be_ordered():
    with pytest.raises(ScenarioError, match="controller.task_tank: .* expected tank_min < tank_initial"):
        load_scenario(resolve("dvrk-palpation"), ['controller.law="task_tank"',
                                                  "controller.task_tank.tank_min=1.0"])


@pytest.mark.parametrize("law", ["task_tdpa", "task_tank"])
def test_passive_at_the_delay_and_force_scale_where_task_pf_tracks_worst(tmp_path, law):
    """dvrk-palpation over 0.1 s each way with k_f = 40: task_pf's tracking degrades to ~4.6 mm RMS and
    it puts out 16 J beyond its allowance; the passive laws stay within 1 mm and at rounding."""
    args = ["channel.forward_delay=0.1", "channel.backward_delay=0.1", "teleop.force_scale=40"]
    s = load_scenario(resolve("dvrk-palpation"), [f'controller.law="{law}"', *args])
    simulate(s, tmp_path, progress=False, scene=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "ok"
    assert summary["task"]["tracking_rms_mm"] < 1.0
    assert max(summary["passivity"]["violation"].values()) <= 1e-12


# a stationary elastic tissue: no heart motion, no active force
ELASTIC = ['tissue.model="elastic"', 'tissue.motion="sinusoid"', "tissue.surface_amplitude=0",
           "tissue.active_amplitude=0"]


def test_task_mmt_renders_the_held_model_at_the_master_s_mapped_pose(tmp_path):
    """MODELS.md 9.6: F_m = k_f R^T (k (z_0 - z) - b z') n while z = (a_s + s R (p_m - a_m)) . n < z_0, the model
    (k, b, z_0, n) the slave sent at the held step: its logged estimate one step before; and on a stationary
    elastic tissue the estimate ends within 5% of the true stiffness."""
    s, log, summary, out = run(tmp_path, "task_mmt", *CHANNEL, *ELASTIC, "teleop.force_scale=5",
                               "simulation.duration=10.0")
    k_f, scale = s.teleop.resolved_force_scale, s.teleop.scale
    bsrc = direction(s, "backward").source()
    xm = tip_velocity(s, out, log)
    pm, ps0, pm0 = log["master.tip"], log["slave.tip"][0], log["master.tip"][0]
    least = s.controller.task_mmt.min_samples
    rendered = 0
    for k in range(log.t.size):
        j = bsrc[k] - 1  # the estimate through step s - 1 rides in packet s
        expected = np.zeros(3)
        if j >= 0 and log["mmt.samples"][j] >= least and log["mmt.stiffness"][j] > 0:
            n_ = log["mmt.normal"][j]
            z = (ps0 + scale * (pm[k] - pm0)) @ n_
            if z < log["mmt.rest"][j]:
                rate = scale * xm[k] @ n_
                magnitude = log["mmt.stiffness"][j] * (log["mmt.rest"][j] - z) - log["mmt.damping"][j] * rate
                expected = k_f * magnitude * n_
                rendered += 1
        np.testing.assert_allclose(log["task.feedback_force"][k], expected, rtol=0, atol=1e-9)
    assert rendered > 100
    m = summary["mmt"]
    assert m["true_stiffness"] == s.tissue.elastic.stiffness and abs(m["stiffness_error"]) < 0.05


def test_task_mmt_engines_agree_bit_for_bit(tmp_path):
    from test_engines import WALL, messages

    results = {}
    for engine in ("native", "python"):
        s = load_scenario(resolve("dvrk-palpation"), ['controller.law="task_mmt"', *PRESS, *CHANNEL, *ELASTIC,
                                                      "controller.task_mmt.min_samples=5", "simulation.duration=2.5",
                                                      f'simulation.engine="{engine}"'])
        out = tmp_path / engine
        simulate(s, out, progress=False, scene=False)
        summary = json.loads((out / "summary.json").read_text())
        results[engine] = (messages(out), {k: v for k, v in summary.items() if k not in WALL})
    assert results["native"] == results["python"]
    assert results["native"][1]["mmt"]["samples"] > 0


def test_task_four_channel_master_renders_lawrence_s_channels(tmp_path):
    """MODELS.md 9.6: F_m = k_f R^T F~, F~ = -C_m(x^_m, v^_m) - C_4(x_s, v_s)_held + C_6 F^_h - C_2 F_e,held with
    the transparent channels, the master's own state mapped into the slave's space; 0 until the slave's
    anchors arrive."""
    c5, c6 = -0.3, 0.4
    s, log, summary, out = run(tmp_path, "task_four_channel", *CHANNEL, *ELASTIC, "teleop.force_scale=5",
                               f"controller.task_four_channel.c5={c5}", f"controller.task_four_channel.c6={c6}",
                               "controller.task_four_channel.nominal_damping=3")
    g = s.controller.task_four_channel
    k_f, scale = s.teleop.resolved_force_scale, s.teleop.scale
    cmv, cmp_, b = g.cm_velocity, g.cm_position, g.nominal_damping
    c4v, c4p, c2 = -(b + cmv), -cmp_, 1 + c6
    bsrc = direction(s, "backward").source()
    xm, vs = tip_velocity(s, out, log), tip_velocity(s, out, log, "slave")
    pm, ps = log["master.tip"], log["slave.tip"]
    for k in range(log.t.size):
        j = bsrc[k]
        expected = np.zeros(3)
        if j > 0:  # the slave's step-0 message has no anchors yet (epoch -1)
            x_hat = ps[0] + scale * (pm[k] - pm[0])
            f = (-(cmv * scale * xm[k] + cmp_ * x_hat) - (c4v * vs[j] + c4p * ps[j])
                 + c6 * log["operator_force"][k] / k_f - c2 * log["tissue_force"][j])
            expected = k_f * f
        np.testing.assert_allclose(log["task.feedback_force"][k], expected, rtol=0, atol=1e-9)
    assert np.abs(log["task.feedback_force"]).max() > 0.1


def transparency(s, log) -> float:
    """RMS |F_h - k_f R^T F_e| / RMS |k_f R^T F_e| in contact (R = I here)."""
    fh, fe = log["operator_force"], s.teleop.resolved_force_scale * log["tissue_force"]
    c = log["in_contact"] > 0
    return float(np.sqrt(np.mean(np.sum((fh[c] - fe[c]) ** 2, 1)) / np.mean(np.sum(fe[c] ** 2, 1))))


def test_task_four_channel_is_transparent_without_delay_and_loses_it_under_delay(tmp_path):
    """dvrk-palpation's press on a stationary elastic tissue: the hand holds k_f R^T F_e within 5% without
    delay (2.1% measured; task_pf: 3.4%), and the same law under 0.2 s each way is several times worse
    (27.7% measured)."""
    errors = {}
    for delay in (0.0, 0.2):
        s = load_scenario(resolve("dvrk-palpation"), ['controller.law="task_four_channel"', *ELASTIC,
                                                      f"channel.forward_delay={delay}",
                                                      f"channel.backward_delay={delay}"])
        simulate(s, tmp_path / str(delay), progress=False, scene=False)
        errors[delay] = transparency(s, read_state_log(tmp_path / str(delay)))
    assert errors[0.0] < 0.05
    assert errors[0.2] > 4 * errors[0.0]


def test_task_four_channel_engines_agree_bit_for_bit(tmp_path):
    from test_engines import WALL, messages

    results = {}
    for engine in ("native", "python"):
        s = load_scenario(resolve("dvrk-palpation"), ['controller.law="task_four_channel"', *PRESS, *CHANNEL,
                                                      "controller.task_four_channel.c5=-0.2",
                                                      "simulation.duration=0.8", f'simulation.engine="{engine}"'])
        out = tmp_path / engine
        simulate(s, out, progress=False, scene=False)
        summary = json.loads((out / "summary.json").read_text())
        results[engine] = (messages(out), {k: v for k, v in summary.items() if k not in WALL})
    assert results["native"] == results["python"]
