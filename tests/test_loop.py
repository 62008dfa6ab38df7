"""The sampled-data loop in mjcb_control: once per step, under every integrator."""

import math

import mujoco
import numpy as np
import pytest

from telesurg.dynamics import regressor, theta_from_masses, tip_jacobian
from telesurg.engine.python import ClosedLoop
from telesurg.mcaplog import read_state_log
from telesurg.model import build_plant, initial_data
from telesurg.runner import installed, simulate
from telesurg.scenario import load_scenario

INTEGRATORS = ["euler", "rk4", "implicit", "implicitfast"]


def short(*overrides):
    return load_scenario(None, ["simulation.duration=0.3", "simulation.log_rate=1000",
                                "channel.forward_delay=0.05", "channel.backward_delay=0.02",
                                *overrides])


def test_installed_always_uninstalls():
    with pytest.raises(ZeroDivisionError):
        with installed(lambda m, d: None):
            assert mujoco.get_mjcb_control() is not None
            raise ZeroDivisionError
    assert mujoco.get_mjcb_control() is None


def test_installed_refuses_to_replace_another_callback():
    with installed(lambda m, d: None):
        with pytest.raises(RuntimeError, match="already installed"):
            with installed(lambda m, d: None):
                pass
    assert mujoco.get_mjcb_control() is None


def test_step_without_the_callback_installed_is_an_error(paper):
    plant = build_plant(paper)
    loop = ClosedLoop(plant, paper)
    with pytest.raises(RuntimeError, match="installed"):
        loop.step(plant.model, initial_data(plant))


@pytest.mark.parametrize("integrator,calls_per_step", [("euler", 1), ("rk4", 4), ("implicit", 1),
                                                        ("implicitfast", 1)])
def test_state_advances_once_per_step_and_outputs_are_held(integrator, calls_per_step):
    scenario = short(f'simulation.integrator="{integrator}"')
    plant = build_plant(scenario)
    data = initial_data(plant)
    loop = ClosedLoop(plant, scenario)
    seen = []

    def recording(m, d):
        loop(m, d)
        seen.append((loop.step_index, d.ctrl.copy(), d.xfrc_applied.copy()))

    with installed(recording):
        for _ in range(40):
            loop.step(plant.model, data)
    assert loop.step_index == 40
    assert loop.calls == 40 * calls_per_step == len(seen)
    for k in range(40):
        stages = seen[k * calls_per_step:(k + 1) * calls_per_step]
        assert all(s[0] == k + 1 for s in stages)  # sampled at the first call only
        for s in stages[1:]:
            np.testing.assert_array_equal(s[1], stages[0][1])  # ctrl held over the step
            np.testing.assert_array_equal(s[2], stages[0][2])  # and the applied wrench


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_logged_run_obeys_every_discrete_rule(tmp_path, integrator):
    """Re-derive each step's outputs from the logged state, as an independent
    implementation of NOTES.md would, and compare with what the loop applied.

    Values are recomputed from exactly logged floats with the same formulas in
    another order, so they agree to rounding: 1e-11 absolute on O(1..100) values.
    """
    scenario = short(f'simulation.integrator="{integrator}"', "tissue.active_amplitude=0.7")
    result = simulate(scenario, tmp_path, progress=False)
    assert result.status == "ok"
    log = read_state_log(tmp_path)
    n = scenario.steps + 1  # every step, and the final state at t = duration
    assert log.t.shape == (n,)
    dt = scenario.simulation.timestep
    np.testing.assert_array_equal(log.t, np.arange(n) * dt)
    c, o, ts = scenario.controller, scenario.operator, scenario.tissue
    nf, nb = scenario.delay_steps("forward"), scenario.delay_steps("backward")
    assert (nf, nb) == (50, 20)
    qm, dqm, qs, dqs = log["master.q"], log["master.dq"], log["slave.q"], log["slave.dq"]
    rm, rs = dqm + c.lambda_ * qm, dqs + c.lambda_ * qs
    atol = 1e-11

    for side, q, dq, r, remote, arm in (
        ("master", qm, dqm, rm, rs, scenario.master), ("slave", qs, dqs, rs, rm, scenario.slave),
    ):
        delay = nb if side == "master" else nf
        theta = log[f"{side}.theta_hat"]
        np.testing.assert_array_equal(theta[0], c.theta_hat0)
        for k in range(n):
            y = regressor(q[k], dq[k], c.lambda_, arm.l1, scenario.simulation.gravity)
            received = remote[max(k - delay, 0)]  # hold the t = 0 sample until the first arrives
            tau = c.coupling_gain * (received - r[k]) - y @ theta[k]
            np.testing.assert_allclose(log[f"{side}.tau"][k], tau, rtol=0, atol=atol)
            if k + 1 < n:
                nxt = theta[k] + dt * c.adaptation_gain * (y.T @ r[k])
                np.testing.assert_allclose(theta[k + 1], nxt, rtol=0, atol=atol)

    # sync error with the forward delay's hold rule
    expected = qm[np.maximum(np.arange(n) - nf, 0)] - qs
    np.testing.assert_allclose(log["sync_error"], expected, rtol=0, atol=1e-15)

    # tissue: exact discretization of eq. 2, F(0) = 0, applied F(k) from inputs < k
    tip_s = log["slave.tip"]
    vel_s = np.array([tip_jacobian(q, scenario.slave.l1, scenario.slave.l2) @ v for q, v in zip(qs, dqs)])
    decay = math.exp(-dt / ts.relaxation_time)
    force = np.zeros(2)
    for k in range(n):
        np.testing.assert_allclose(log["tissue_force"][k], force, rtol=0, atol=atol)
        u = (ts.stiffness * (tip_s[k] - tip_s[0]) + ts.damping * vel_s[k]
             + ts.active_amplitude * math.sin(ts.active_omega * k * dt))
        force = decay * force + (1 - decay) * u

    # operator: impedance about the start, x'' over the previous step
    tip_m = log["master.tip"]
    vel_m = np.array([tip_jacobian(q, scenario.master.l1, scenario.master.l2) @ v for q, v in zip(qm, dqm)])
    for k in range(n):
        acc = (vel_m[k] - vel_m[k - 1]) / dt if k else np.zeros(2)
        intent = o.intent_amplitude * math.sin(o.intent_omega * k * dt) * np.array(o.intent_direction)
        f_h = intent - (o.stiffness * (tip_m[k] - tip_m[0]) + o.damping * vel_m[k] + o.mass * acc)
        np.testing.assert_allclose(log["operator_force"][k], f_h, rtol=0, atol=1e-9)


def test_tip_forces_act_as_joint_torques_j_transpose_f(paper):
    """xfrc_applied on link2 acts at its centre of mass, the tip: M dqacc = J^T F."""
    plant = build_plant(paper)
    m = plant.model
    d = initial_data(plant)
    d.qpos[:4] = [0.4, -0.7, 1.1, 0.3]
    mujoco.mj_forward(m, d)
    base = d.qacc.copy()
    force = np.array([3.0, -2.0])
    for side in ("master", "slave"):
        ids = plant.arm(side)
        d.xfrc_applied[:] = 0
        d.xfrc_applied[ids.tip_body, [0, 2]] = force
        mujoco.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        generalized = full @ (d.qacc - base)
        arm = getattr(paper, side)
        q = d.qpos[list(ids.qpos)]
        np.testing.assert_allclose(generalized[list(ids.qvel)], tip_jacobian(q, arm.l1, arm.l2).T @ force,
                                   rtol=1e-9, atol=1e-9)


def test_controller_believes_the_paper_theta_while_the_plant_differs(odd_arms):
    plant = build_plant(odd_arms)
    m = plant.model
    arm = odd_arms.slave
    assert m.body_mass[plant.slave.tip_body] == pytest.approx(arm.m2)
    np.testing.assert_allclose(theta_from_masses(arm.m1, arm.m2, arm.l1, arm.l2),
                               [1.3 * 0.35**2, 1.3 * 0.55 * 0.35, (2.9 + 1.3) * 0.55**2])
    loop = ClosedLoop(plant, odd_arms)
    assert loop.slave.theta_hat == tuple(odd_arms.controller.theta_hat0)


@pytest.mark.parametrize("contact", ["attached", "unilateral"])
def test_the_plant_gets_the_logged_torques_and_tip_forces(tmp_path, contact):
    """One semi-implicit Euler step of eq. 3 from each logged state, with the logged tau, +J^T F_h on
    the master and -J^T F_e on the slave, lands on the next logged state.

    The analytic M omits the 1e-10 kg m^2 point inertia MuJoCo needs (1e-10 relative), so q' agrees
    to ~1e-12 rad/s per step; 1e-9 leaves room and still catches any sign or lever-arm error
    (a 1 N force mistake moves q' by ~1e-3 rad/s in a step).
    """
    from telesurg.dynamics import coriolis_matrix, gravity_torque, mass_matrix

    scenario = short(f'tissue.contact="{contact}"', "tissue.surface_offset=0.01")
    simulate(scenario, tmp_path, progress=False)
    log = read_state_log(tmp_path)
    dt, g = scenario.simulation.timestep, scenario.simulation.gravity
    for side, force_sign, force_key in (("master", 1.0, "operator_force"), ("slave", -1.0, "tissue_force")):
        arm = getattr(scenario, side)
        theta = theta_from_masses(arm.m1, arm.m2, arm.l1, arm.l2)
        q, dq, tau, force = (log[f"{side}.q"], log[f"{side}.dq"], log[f"{side}.tau"], log[force_key])
        for k in range(len(log.t) - 1):
            external = force_sign * tip_jacobian(q[k], arm.l1, arm.l2).T @ force[k]
            bias = coriolis_matrix(q[k], dq[k], theta) @ dq[k] + gravity_torque(q[k], theta, arm.l1, g)
            acc = np.linalg.solve(mass_matrix(q[k], theta), tau[k] + external - bias)
            np.testing.assert_allclose(dq[k + 1], dq[k] + dt * acc, rtol=0, atol=1e-9)
            np.testing.assert_allclose(q[k + 1], q[k] + dt * dq[k + 1], rtol=0, atol=1e-12)


def test_unilateral_run_obeys_its_contact_rule(tmp_path):
    """F_e re-derived from the logged slave tip: eq. 2 on the penetration into the beating surface,
    normal only, applied only in contact and never pulling, relaxing out of contact."""
    scenario = short('tissue.contact="unilateral"', "tissue.surface_offset=-0.03",
                     "tissue.surface_amplitude=0.04", "tissue.surface_omega=20", "simulation.duration=1")
    simulate(scenario, tmp_path, progress=False)
    log = read_state_log(tmp_path)
    ts, dt = scenario.tissue, scenario.simulation.timestep
    tip = log["slave.tip"]
    vel = np.array([tip_jacobian(q, scenario.slave.l1, scenario.slave.l2) @ v
                    for q, v in zip(log["slave.q"], log["slave.dq"])])
    decay = math.exp(-dt / ts.relaxation_time)
    state, contacts = 0.0, set()
    for k, t in enumerate(log.t):
        surface = tip[0, 1] + ts.surface_offset + ts.surface_amplitude * math.sin(ts.surface_omega * t)
        speed = ts.surface_amplitude * ts.surface_omega * math.cos(ts.surface_omega * t)
        depth = surface - tip[k, 1]
        contact = depth > 0.0
        contacts.add(contact)
        applied = max(state, 0.0) if contact else 0.0
        np.testing.assert_allclose(log["tissue_force"][k], [0.0, -applied], rtol=0, atol=1e-11)
        drive = (ts.stiffness * depth + ts.damping * (speed - vel[k, 1])
                 + ts.active_amplitude * math.sin(ts.active_omega * t)) if contact else 0.0
        state = decay * state + (1 - decay) * drive
    assert contacts == {True, False}  # the surface beats in and out of the tip
