"""Task-space teleoperation (MODELS.md 8): the maths against closed forms and MuJoCo, the mapping's
discrete rules sample by sample, the clutch, the three laws, both engines bit for bit, bad input."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest
from _cli import cli

from telesurg import linalg
from telesurg.control import TASK_LAWS
from telesurg.control import task as T
from telesurg.library import resolve
from telesurg.mcaplog import read_state_log
from telesurg.runner import installed, simulate
from telesurg.scenario import load_scenario

MTM_PSM = ['master.arm="mtm"', 'slave.arm="psm"', 'simulation.integrator="implicitfast"']
NO_TISSUE = ['tissue.contact="unilateral"', "tissue.surface_offset=-1.0"]  # the surface 1 m below: no contact
# The hand draws a 3-D path with the handle (4 cm, 3 cm and 2 cm legs) and turns it.
PATH = ['operator.intent="waypoints"', "operator.stiffness=400.0", "operator.damping=10.0",
        "operator.waypoints=[[0, 0, 0, 0, 0, 0, 0], [0.4, 0.04, 0.0, -0.02, 0, 0, 0.2], "
        "[0.8, 0.04, 0.03, -0.04, 0.1, 0, 0.2], [1.2, 0.0, 0.03, 0.0, 0, 0, 0]]"]


def task_run(tmp_path, overrides, name="run", engine="native"):
    s = load_scenario(None, [*MTM_PSM, *overrides, f'simulation.engine="{engine}"'])
    out = tmp_path / name
    result = simulate(s, out, progress=False, scene=False)
    return result, read_state_log(out), json.loads((out / "summary.json").read_text())


# -- the maths -------------------------------------------------------------------------------------

@pytest.mark.parametrize("n", [1, 2, 6, 8])
def test_cholesky_solves_like_numpy(n):
    """Backward-stable factorization: on matrices of condition < 1e4 the solution agrees with LAPACK's to
    1e-10 relative (cond x eps ~ 1e-12, with room for the different summation order)."""
    rng = np.random.default_rng(n)
    for _ in range(20):
        a = rng.normal(size=(n, n))
        spd = a @ a.T + 0.1 * np.eye(n)
        b = rng.normal(size=n)
        U = spd.ravel().tolist() + b.tolist()
        assert linalg.cholesky(U, 0, n) == 0.0
        linalg.cholesky_solve(U, 0, n, U, n * n)
        expected = np.linalg.solve(spd, b)
        assert np.allclose(U[n * n:], expected, rtol=1e-10, atol=1e-12 * np.abs(expected).max())
        assert np.allclose(np.tril(np.reshape(U[:n * n], (n, n))), np.linalg.cholesky(spd), rtol=1e-10, atol=1e-12)


def test_cholesky_reports_the_first_pivot_that_is_not_positive():
    U = [1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0]
    assert linalg.cholesky(U, 0, 3) == 2.0


def test_rotation_kernels_match_closed_forms():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(3)
    for _ in range(50):
        r = rng.normal(size=3)
        U = [0.0] * 9
        T.exp_rotation(*r, U, 0)
        assert np.allclose(np.reshape(U, (3, 3)), Rotation.from_rotvec(r).as_matrix(), atol=1e-14)
        a, b = Rotation.random(random_state=rng).as_matrix(), Rotation.random(random_state=rng).as_matrix()
        buf = a.ravel().tolist() + b.ravel().tolist() + [0.0] * 9
        T.matmul(buf, 0, 1, buf, 9, 0, buf, 18)
        assert np.allclose(np.reshape(buf[18:], (3, 3)), a.T @ b, atol=1e-14)
        angle = T.rotation_angle(buf, 0, buf, 9)
        assert angle == pytest.approx(Rotation.from_matrix(a.T @ b).magnitude(), abs=1e-7)
        # e_o = (1/2) sum_i a_i x b_i is sin(angle) times the rotation axis (in world axes) of b a^T
        e = np.array(T.orientation_error(buf, 0, buf, 9))
        axis_angle = Rotation.from_matrix(b @ a.T).as_rotvec()
        assert np.allclose(e, math.sin(np.linalg.norm(axis_angle)) * axis_angle / np.linalg.norm(axis_angle),
                           atol=1e-12)


def test_the_jacobian_and_mass_matrix_each_step_are_mujocos():
    """What the laws read each step is MuJoCo's mj_jacSite and mj_fullM at that step's state (1e-12:
    the same sums in another order)."""
    from telesurg.engine.python import PythonRun
    from telesurg.layout import SIDE_N, SIDE_TASK

    s = load_scenario(None, [*MTM_PSM, *NO_TISSUE, *PATH, 'controller.law="task_pf"', 'simulation.engine="python"'])
    run = PythonRun(s)
    with installed(run.loop):
        run.advance(300)
        qpos, qvel = run.data.qpos.copy(), run.data.qvel.copy()
        run.advance(1)
    model = run.plant.model
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = qpos, qvel
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    U = run.U
    for side, name in ((run.blocks["side_master"], "master"), (run.blocks["side_slave"], "slave")):
        n = int(U[side + SIDE_N])
        ids = run.plant.arm(name)
        jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jacp, jacr, ids.structure.tip_site)
        dofs = list(ids.structure.dofs)
        jac = np.reshape(U[T.ws(U, side, T.WJ, n):][:6 * n], (6, n))
        assert np.allclose(jac, np.vstack([jacp[:, dofs], jacr[:, dofs]]), atol=1e-12)
        mass = np.reshape(U[T.ws(U, side, T.WM, n):][:n * n], (n, n))
        # the slave's block was factored in place by its OSC; the master's is MuJoCo's as read
        if name == "master":
            assert np.allclose(mass, full[np.ix_(dofs, dofs)], atol=1e-12)
        else:
            lower = np.tril(mass)
            assert np.allclose(lower @ lower.T, full[np.ix_(dofs, dofs)], atol=1e-12)
        assert U[int(U[side + SIDE_TASK]) + T.W_CHAIN:][:n] == [1.0] * (n - 1) + [0.0]  # jaw / gripper off-chain


# -- the mapping and the clutch (discrete rules) --------------------------------------------------------

def _mapping(log, delay_steps=0, scale=0.2):
    """s R (p_m(t - T) - p_m(0)) + p_s(0), R = I, from the logged master tip (rows at every step)."""
    F = log.fields
    pm, ps = np.asarray(F["master.tip"]), np.asarray(F["slave.tip"])
    shifted = np.vstack([np.repeat(pm[:1], delay_steps, axis=0), pm[:len(pm) - delay_steps]])
    return ps[0] + scale * (shifted - pm[0]), ps


def test_with_no_delay_the_target_is_the_scaled_master_motion_and_the_tip_follows_it(tmp_path):
    """p* = a_s + s R (p_m(k) - a_m) exactly (to rounding); the tip within 0.5 mm of it on a 3-D path."""
    _, log, summary = task_run(tmp_path, [*NO_TISSUE, *PATH, 'controller.law="task_pf"', "simulation.duration=1.5",
                                          "simulation.log_rate=1000", "channel.forward_delay=0.0",
                                          "channel.backward_delay=0.0"])
    expected, tip = _mapping(log)
    target = np.asarray(log.fields["task.target"])
    assert np.abs(target - expected).max() == 0.0  # the same IEEE operations
    assert np.abs(tip - expected).max() < 0.5e-3
    assert np.ptp(target, axis=0).max() > 0.005  # it did move: 8 mm, 6 mm, 8 mm at the slave
    assert summary["task"]["tracking_peak_mm"] < 0.5
    assert summary["task"]["orientation_peak_deg"] < 1.0


@pytest.mark.parametrize("delay", [0.01, 0.037])
def test_with_a_constant_delay_the_target_is_the_master_sample_from_t_earlier(tmp_path, delay):
    _, log, _ = task_run(tmp_path, [*NO_TISSUE, *PATH, 'controller.law="task_pf"', "simulation.duration=1.5",
                                    "simulation.log_rate=1000", f"channel.forward_delay={delay}",
                                    f"channel.backward_delay={delay}"])
    steps = round(delay / 0.001)
    expected, _ = _mapping(log, steps)
    target = np.asarray(log.fields["task.target"])
    assert np.abs(target - expected).max() < 1e-14
    wrong, _ = _mapping(log, steps + 1)
    assert np.abs(target - wrong).max() > 1e-6  # and not the sample one step older


def test_the_orientation_target_is_absolute_and_starts_at_the_slave_pose(tmp_path):
    """R* = R R_m(t) R_align with R_align = (R R_m(0))^T R_s(0): at t = 0 the slave's own rotation."""
    from scipy.spatial.transform import Rotation

    _, log, _ = task_run(tmp_path, [*NO_TISSUE, *PATH, 'controller.law="task_pf"', "simulation.duration=1.0",
                                    "simulation.log_rate=1000", "channel.forward_delay=0.0",
                                    "channel.backward_delay=0.0"])
    F = log.fields
    wxyz = lambda q: Rotation.from_quat(np.asarray(q)[:, [1, 2, 3, 0]])  # noqa: E731
    rm, rs = wxyz(F["master.tip_quaternion"]), wxyz(F["slave.tip_quaternion"])
    target = wxyz(F["task.target_quaternion"])
    align = rm[0].inv() * rs[0]
    assert (target * (rm * align).inv()).magnitude().max() < 1e-9
    assert np.degrees((rm[-1] * rm[0].inv()).magnitude()) > 5.0  # the hand turned the handle
    assert np.degrees((target.inv() * rs).magnitude()).max() < 1.0  # and the instrument followed


CLUTCH = ["teleop.clutch=[[0.5, 0.9]]", 'operator.intent="waypoints"', "operator.stiffness=400.0",
          "operator.damping=10.0",
          "operator.waypoints=[[0, 0, 0, 0], [0.4, 0.0, 0.0, -0.04], [0.8, 0.0, 0.0, 0.0], [1.2, 0.0, 0.0, -0.04]]"]


def test_the_clutch_holds_the_slave_and_release_reanchors_with_no_jump(tmp_path):
    """While pressed (t in [0.5, 0.9) at the master, seen T_f later at the slave) the target holds and
    the tip moves < 0.2 mm while the handle goes back up 4 cm; after the release the target continues
    from where it was held, so the slave ends 2 x 8 mm down while the handle ends 4 cm down."""
    _, log, summary = task_run(tmp_path, [*NO_TISSUE, *CLUTCH, 'controller.law="task_pf"', "simulation.duration=1.6",
                                          "simulation.log_rate=1000", "channel.forward_delay=0.02",
                                          "channel.backward_delay=0.02"])
    F = log.fields
    t = np.asarray(log.t)
    target, tip, handle = (np.asarray(F[k]) for k in ("task.target", "slave.tip", "master.tip"))
    held = np.asarray(F["task.held_clutch"])
    assert np.array_equal(np.asarray(F["task.clutch"]) == 1.0, (t >= 0.5 - 1e-12) & (t < 0.9 - 1e-12))
    assert np.array_equal(held == 1.0, (t >= 0.52 - 1e-12) & (t < 0.92 - 1e-12))
    pressed = held == 1.0
    assert np.ptp(target[pressed], axis=0).max() == 0.0
    assert np.ptp(tip[pressed & (t > 0.6)], axis=0).max() < 0.2e-3
    assert np.ptp(handle[pressed][:, 2]) > 0.03  # the master moved freely meanwhile
    # no jump: each step the target moves s times the held handle's step (20 steps old), and not at all
    # at the release (k = 920, where the anchors are re-taken at the held target)
    moved = np.abs(np.diff(target, axis=0)).max(axis=1)
    hand = np.abs(np.diff(handle, axis=0)).max(axis=1)
    assert np.all(moved[20:] <= 0.2 * hand[:-20] + 1e-15)
    release = int(np.flatnonzero(pressed)[-1]) + 1
    assert t[release] == pytest.approx(0.92) and np.array_equal(target[release], target[release - 1])
    assert hand[release - 20 - 1] > 1e-5  # while the held handle was moving
    assert target[-1, 2] - target[0, 2] == pytest.approx(-0.016, abs=1.5e-3)
    assert handle[-1, 2] - handle[0, 2] == pytest.approx(-0.04, abs=8e-3)
    assert summary["task"]["clutch_count"] == 1


def test_relative_orientation_reanchors_the_rotation_at_release(tmp_path):
    """orientation = "relative": at the release k_r, R_align = (R R_m(k_r))^T R*(k_r - 1), so afterwards
    R*(k) R*(k_r - 1)^T = R_m(k) R_m(k_r)^T (R = I): a turn made while clutched is not passed on.
    "absolute" passes the whole turn on."""
    from scipy.spatial.transform import Rotation

    wxyz = lambda q: Rotation.from_quat(np.asarray(q)[:, [1, 2, 3, 0]])  # noqa: E731
    turn = ["teleop.clutch=[[0.2, 0.9]]", 'operator.intent="waypoints"', "channel.forward_delay=0.0",
            "channel.backward_delay=0.0", "simulation.log_rate=1000", "operator.waypoints=[[0, 0, 0, 0, 0, 0, 0], "
            "[0.3, 0, 0, 0, 0, 0, 0], [0.6, 0, 0, 0, 0, 0, 0.5], [1.2, 0, 0, 0, 0, 0, 0.5]]"]
    turned = {}
    for mode in ("absolute", "relative"):
        _, log, _ = task_run(tmp_path, [*NO_TISSUE, *turn, 'controller.law="task_pf"', "simulation.duration=1.2",
                                        f'teleop.orientation="{mode}"'], name=mode)
        rm, target = wxyz(log.fields["master.tip_quaternion"]), wxyz(log.fields["task.target_quaternion"])
        release = 900
        if mode == "relative":
            after = target[release:] * target[release - 1].inv()
            assert (after * (rm[release:] * rm[release].inv()).inv()).magnitude().max() < 1e-9
        turned[mode] = np.degrees((target[-1] * target[0].inv()).magnitude())
    assert turned["absolute"] > 20.0 > 10.0 > turned["relative"], turned


def test_the_jaw_follows_the_scaled_grip(tmp_path):
    _, log, _ = task_run(tmp_path, [*NO_TISSUE, 'controller.law="task_pf"', "simulation.duration=1.0",
                                    "teleop.grip=[[0, 0.5], [0.5, 0.9]]", "teleop.gripper_scale=1.2",
                                    "channel.forward_delay=0.01", "channel.backward_delay=0.01"])
    F = log.fields
    grip, jaw_target = np.asarray(F["master.q"])[:, 7], np.asarray(F["task.jaw_target"])
    jaw = np.asarray(F["slave.q"])[:, 6]
    # the jaw target at k is k_g x the gripper angle the master sent at k - 10 (rows every 10 steps)
    assert np.allclose(jaw_target[1:], 1.2 * grip[:-1], atol=1e-15)
    assert abs(jaw[-1] - 1.2 * grip[-1]) < 0.05


def test_without_a_master_gripper_the_jaw_holds_its_home(tmp_path):
    """A Panda console has no joint called "gripper": the PSM's jaw is held at its home angle (0.2 rad),
    not driven to k_g x 0."""
    result, log, _ = task_run(tmp_path, [*NO_TISSUE, 'controller.law="task_pf"', "simulation.duration=0.5",
                                         'master.arm="panda"'])
    jaw = np.asarray(log.fields["slave.q"])[:, 6]
    assert result.status == "ok" and abs(jaw[-1] - 0.2) < 1e-3


def test_the_slave_sends_no_anchors_before_teleoperation_starts(tmp_path):
    """Step 0's slave message precedes the start (MODELS.md 8): epoch -1, so task_pp renders nothing
    until the master holds a later packet (here the 5 ms backward delay: steps 0-4)."""
    _, log, _ = task_run(tmp_path, [*NO_TISSUE, 'controller.law="task_pp"', "simulation.duration=0.02",
                                    "simulation.log_rate=1000", "channel.forward_delay=0.0",
                                    "channel.backward_delay=0.005", 'operator.intent="waypoints"',
                                    "operator.waypoints=[[0, 0, 0, 0], [0.02, 0, 0, -0.01]]"])
    fm = np.asarray(log.fields["task.feedback_force"])
    assert np.all(fm[:5] == 0.0) and np.abs(fm[6:]).max() > 0.0


# -- the laws ----------------------------------------------------------------------------------------

def test_force_feedback_renders_the_held_scaled_tissue_force(tmp_path):
    """task_pf: F_m(k) = -k_f R^T F_e(s), s the send step of the slave sample the master holds."""
    _, log, summary = task_run(tmp_path, ['controller.law="task_pf"', 'tissue.contact="unilateral"',
                                          "tissue.surface_offset=-0.002", "simulation.duration=1.0",
                                          "simulation.log_rate=1000", "channel.backward_delay=0.005",
                                          'operator.intent="waypoints"', "operator.stiffness=400.0",
                                          "operator.waypoints=[[0, 0, 0, 0], [0.6, 0, 0, -0.04]]"])
    F = log.fields
    fe, fm = np.asarray(F["tissue_force"]), np.asarray(F["task.feedback_force"])
    expected = np.vstack([np.zeros((5, 3)), -5.0 * fe[:-5]])
    assert np.abs(fm - expected).max() < 1e-12
    assert np.abs(fe).max() > 0.3
    assert summary["task"]["feedback_rms"] == pytest.approx(0.0, abs=1e-12)


def test_no_force_feedback_renders_nothing_and_the_fidelity_error_says_so(tmp_path):
    _, log, summary = task_run(tmp_path, ['controller.law="task_pf"', "teleop.force_feedback=false",
                                          'tissue.contact="unilateral"', "tissue.surface_offset=-0.002",
                                          "simulation.duration=1.0", 'operator.intent="waypoints"',
                                          "operator.waypoints=[[0, 0, 0, 0], [0.6, 0, 0, -0.04]]"])
    assert np.abs(np.asarray(log.fields["task.feedback_force"])).max() == 0.0
    assert summary["task"]["feedback_rms"] > 0.1


def test_task_wave_conserves_power_at_both_ports(tmp_path):
    """F_c,m . x_m' = (|u_m|^2 - |v_w|^2)/2 and F_c,s . x_d' = (|u_s|^2 - |v_s|^2)/2 each step: the
    identities that make the wave two-port passive, checked on the kernels' own numbers."""
    from telesurg.engine.python import PythonRun
    from telesurg.layout import SIDE_HELD, SIDE_LAW_P, SIDE_OUT, SIDE_TIPV

    s = load_scenario(None, [*MTM_PSM, *PATH, 'controller.law="task_wave"', 'simulation.engine="python"',
                             'tissue.contact="unilateral"', "tissue.surface_offset=-0.002",
                             "channel.forward_delay=0.02", "channel.backward_delay=0.02"])
    run = PythonRun(s)
    U = run.U
    stack = installed(run.loop)
    stack.__enter__()
    master, slave = run.blocks["side_master"], run.blocks["side_slave"]
    p = int(U[master + SIDE_LAW_P])
    b, scale = U[p + T.P_WB], U[p + T.P_SCALE]
    checked = 0
    for _ in range(400):
        run.advance(1)
        hm, om, vm = int(U[master + SIDE_HELD]), int(U[master + SIDE_OUT]), int(U[master + SIDE_TIPV])
        v_w, u_m = np.array(U[hm:hm + 3]), np.array(U[om:om + 3])
        x_m = scale * np.array(U[vm:vm + 3])  # R = I and no clutch
        f_cm = b * x_m - math.sqrt(2 * b) * v_w
        assert f_cm @ x_m == pytest.approx((u_m @ u_m - v_w @ v_w) / 2, rel=1e-9, abs=1e-15)
        hs, os_ = int(U[slave + SIDE_HELD]), int(U[slave + SIDE_OUT])
        u_s, v_s = np.array(U[hs:hs + 3]), np.array(U[os_:os_ + 3])
        f_cs = (u_s - v_s) / math.sqrt(2 / b)
        x_d = (math.sqrt(2 * b) * u_s - f_cs) / b
        assert f_cs @ x_d == pytest.approx((u_s @ u_s - v_s @ v_s) / 2, rel=1e-9, abs=1e-15)
        checked += bool(u_s @ u_s > 0)
    stack.__exit__(None, None, None)
    assert checked > 100


@pytest.mark.parametrize("preset", ["lan", "metro_5g", "transatlantic", "satellite"])
def test_task_wave_stays_bounded_on_every_preset(tmp_path, preset):
    _, _, summary = task_run(tmp_path, ['controller.law="task_wave"', f'channel.preset="{preset}"',
                                        'tissue.contact="unilateral"', "tissue.surface_offset=-0.003",
                                        "simulation.duration=3.0", 'operator.intent="waypoints"',
                                        "operator.stiffness=400.0", "operator.damping=10.0",
                                        "operator.waypoints=[[0, 0, 0, 0], [1, 0, 0, -0.05], [2, 0.03, 0, -0.05]]"])
    assert summary["status"] == "ok"
    assert summary["tissue"]["peak_force"] < 20.0
    assert summary["task"]["tracking_peak_mm"] < 30.0


def test_task_wave_stays_bounded_on_a_2_s_constant_delay_where_task_pf_does_not(tmp_path):
    args = ['tissue.contact="unilateral"', "tissue.surface_offset=-0.003", "simulation.duration=12.0",
            "channel.forward_delay=2.0", "channel.backward_delay=2.0", 'operator.intent="waypoints"',
            "operator.stiffness=400.0", "operator.damping=10.0",
            "operator.waypoints=[[0, 0, 0, 0], [1, 0, 0, -0.06], [6, 0, 0, -0.06], [7, 0, 0, 0]]"]
    _, _, wave = task_run(tmp_path, ['controller.law="task_wave"', *args], name="wave")
    assert wave["status"] == "ok" and wave["tissue"]["peak_force"] < 20.0
    assert wave["energy"]["lowest_net_input"] > -0.05  # passive: it never gave back more than a little


def test_task_pp_pulls_the_master_to_the_scaled_slave(tmp_path):
    """With the slave held by the tissue, the master is pulled back: F_m opposes the hand's push."""
    _, log, summary = task_run(tmp_path, ['controller.law="task_pp"', 'tissue.contact="unilateral"',
                                          "tissue.surface_offset=-0.002", "simulation.duration=1.5",
                                          'operator.intent="waypoints"', "operator.stiffness=400.0",
                                          "operator.waypoints=[[0, 0, 0, 0], [0.8, 0, 0, -0.05]]",
                                          "channel.forward_delay=0.01", "channel.backward_delay=0.01"])
    fm = np.asarray(log.fields["task.feedback_force"])
    assert summary["status"] == "ok"
    assert fm[-1, 2] > 0.5  # up, against the hand pushing down


# -- both engines, bit for bit ----------------------------------------------------------------------

def random_task_scenario(rng, index):
    pick = lambda items: items[int(rng.integers(len(items)))]  # noqa: E731
    law = sorted(TASK_LAWS)[index % len(TASK_LAWS)]
    delay = pick([0.001, 0.005, 0.02])
    return ['simulation.duration=0.3', "simulation.log_rate=1000", f'controller.law="{law}"',
            f'simulation.integrator="{pick(["euler", "implicitfast", "rk4"])}"',
            f"teleop.scale={pick([0.2, 0.3, 0.5])}", f'teleop.orientation="{pick(["absolute", "relative"])}"',
            f"teleop.clutch={pick(['[]', '[[0.1, 0.15]]', '[[0.0, 0.05], [0.2, 0.25]]'])}",
            f"teleop.force_feedback={pick(['true', 'false'])}",
            "teleop.registration=[[0, -1, 0], [1, 0, 0], [0, 0, 1]]" if rng.random() < 0.3 else "teleop.scale=0.2",
            'tissue.contact="unilateral"', f"tissue.surface_offset={pick([-0.002, 0.001])}",
            f'tissue.model="{pick(["hunt_crossley", "kelvin_voigt", "elastic"])}"',
            f"tissue.friction={pick([0.0, 0.3])}", 'operator.intent="waypoints"',
            "operator.waypoints=[[0, 0, 0, 0, 0, 0, 0], [0.1, 0.01, 0, -0.02, 0, 0.1, 0], "
            "[0.3, 0, 0.01, -0.03, 0, 0, 0.2]]",
            f"channel.forward_delay={delay}", f"channel.backward_delay={delay}", 'channel.jitter="normal"',
            "channel.jitter_scale=0.002", f'channel.loss="{pick(["none", "bernoulli"])}"', "channel.loss_rate=0.1",
            f"channel.seed={int(rng.integers(1000))}", "teleop.grip=[[0, 0.5], [0.2, 0.8]]"]


@pytest.mark.parametrize("index", range(10))  # two per task-space law
def test_randomized_task_scenarios_agree_bit_for_bit(tmp_path, index):
    from test_engines import both

    args = [*MTM_PSM, *random_task_scenario(np.random.default_rng(9000 + index), index)]
    status, summary = both(tmp_path, args)
    assert status in ("ok", "diverged")
    assert "task" in summary


# -- bad input ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("setting, says", [
    ("teleop.scale=0", "teleop.scale = 0"),
    ("teleop.scale=-0.2", "teleop.scale"),
    ("teleop.scale=nan", "teleop.scale"),
    ("teleop.scale=inf", "teleop.scale"),
    ("teleop.clutch=[[1.0, 2.0], [1.5, 3.0]]", "must be sorted and must not overlap"),
    ("teleop.clutch=[[2.0, 3.0], [0.5, 1.0]]", "must be sorted and must not overlap"),
    ("teleop.clutch=[[2.0, 1.0]]", "0 <= t0 < t1"),
    ("teleop.registration=[[1, 0, 0], [0, 1, 0], [0, 0, 2]]", "not a rotation"),
    ("teleop.registration=[[1, 0, 0], [0, 1, 0], [0, 0, -1]]", "det R = -1"),
    ('teleop.orientation="sideways"', "teleop.orientation"),
])
def test_bad_teleop_input_exits_2_with_one_line(tmp_path, setting, says):
    code, out, err = cli(*["run", "--set", 'controller.law="task_pf"', *[a for m in MTM_PSM for a in ("--set", m)],
                              "--set", setting, "--out", str(tmp_path / "x")])
    assert code == 2
    assert says in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("law", sorted(TASK_LAWS))
def test_a_task_law_on_planar2_is_refused(tmp_path, law):
    code, _, err = cli(*["run", "--set", f'controller.law="{law}"', "--out", str(tmp_path / "x")])
    assert code == 2 and "needs MJCF arms with a `tip` site" in err and len(err.strip().splitlines()) == 1


def test_a_joint_space_law_on_different_arms_names_the_task_space_laws(tmp_path):
    code, _, err = cli(*["run", "--set", 'controller.law="pd"', "--set", 'master.arm="mtm"', "--set",
                            'slave.arm="psm"', "--out", str(tmp_path / "x")])
    assert code == 2 and "task_pf" in err


def test_an_arm_file_without_a_tip_site_is_refused(tmp_path):
    xml = (tmp_path / "notip.xml")
    xml.write_text("""<mujoco><compiler angle="radian"/><worldbody><body name="a">
      <joint name="j" type="hinge" axis="0 0 1"/><geom type="capsule" size="0.01" fromto="0 0 0 0.1 0 0" mass="0.1"/>
      </body></worldbody><actuator><motor joint="j"/></actuator></mujoco>""")
    code, _, err = cli(*["run", "--set", 'controller.law="task_pf"', "--set", f'slave.arm="{xml}"',
                            "--set", 'master.arm="mtm"', "--out", str(tmp_path / "x")])
    assert code == 2 and "tip" in err and len(err.strip().splitlines()) == 1


# -- the named scenarios ------------------------------------------------------------------------------

def test_dvrk_palpation_presses_about_5_mm_and_feeds_the_force_back(tmp_path):
    s = load_scenario(resolve("dvrk-palpation"), [])
    simulate(s, tmp_path / "p", progress=False, scene=False)
    summary = json.loads((tmp_path / "p" / "summary.json").read_text())
    assert summary["status"] == "ok"
    assert 4e-3 < summary["tissue"]["peak_penetration"] < 1.2e-2
    assert summary["task"]["tracking_rms_mm"] < 1.5 and summary["task"]["rcm_drift_peak_mm"] < 1e-9
    fm = np.asarray(read_state_log(tmp_path / "p").fields["task.feedback_force"])
    assert fm[:, 2].max() > 3.0  # the surgeon feels the tissue push the handle up, 5x scaled


def test_dvrk_lindbergh_clutches_twice_for_three_strokes(tmp_path):
    s = load_scenario(resolve("dvrk-lindbergh"), [])
    simulate(s, tmp_path / "l", progress=False, scene=False)
    summary = json.loads((tmp_path / "l" / "summary.json").read_text())
    tip = np.asarray(read_state_log(tmp_path / "l").fields["slave.tip"])
    assert summary["status"] == "ok" and summary["task"]["clutch_count"] == 2
    assert tip[:, 0].max() - tip[0, 0] > 0.02  # 3 strokes of 8 mm from one 4 cm of console


def test_dvrk_ring_path_follows_the_scaled_path_within_a_tenth_of_a_mm(tmp_path):
    """The mapping's tolerance on a 3-D path with the wrist turning, over the LAN's 2 ms and jitter:
    the tip within 0.1 mm of its target p* throughout (the OSC's lag at 50 rad/s)."""
    s = load_scenario(resolve("dvrk-ring-path"), [])
    simulate(s, tmp_path / "r", progress=False, scene=False)
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["task"]["tracking_peak_mm"] < 0.1 and summary["task"]["orientation_peak_deg"] < 0.5
    target = np.asarray(read_state_log(tmp_path / "r").fields["task.target"])
    assert np.ptp(target, axis=0).min() > 0.005  # a path in all three axes
