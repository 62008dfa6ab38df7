"""Analytic model (NOTES.md, eq. 3) against MuJoCo on random states."""

import mujoco
import numpy as np
import pytest

from telesurg import dynamics as dyn
from telesurg.model import SIDES

# Each point mass carries 1e-10 kg m^2 of rotational inertia (MuJoCo needs a
# positive inertia). M is checked with that known constant added, to rounding
# (1e-12 relative); without it, to the 1e-9 relative the point-mass model owes.
POINT_INERTIA = 1e-10
ROUNDING = 1e-12  # relative: a few hundred ulps over a handful of flops


def random_states(rng, n=25):
    for _ in range(n):
        yield rng.uniform(-np.pi, np.pi, 5), rng.uniform(-3.0, 3.0, 5)


def arm_params(scenario, side):
    arm = getattr(scenario, side)
    return arm, dyn.theta_from_masses(arm.m1, arm.m2, arm.l1, arm.l2)


@pytest.fixture
def data(odd_plant):
    return mujoco.MjData(odd_plant.model)


def set_state(plant, data, qpos, qvel):
    data.qpos[:] = qpos
    data.qvel[:] = qvel
    mujoco.mj_forward(plant.model, data)


@pytest.mark.parametrize("side", SIDES)
def test_mass_matrix_matches_mj_fullM(odd_plant, odd_arms, data, side):
    ids = odd_plant.arm(side)
    arm, theta = arm_params(odd_arms, side)
    full = np.zeros((odd_plant.model.nv, odd_plant.model.nv))
    rotational = POINT_INERTIA * np.array([[2.0, 1.0], [1.0, 1.0]])
    for qpos, qvel in random_states(np.random.default_rng(1)):
        set_state(odd_plant, data, qpos, qvel)
        mujoco.mj_fullM(odd_plant.model, data, full)  # MuJoCo 4 signature
        engine = full[np.ix_(ids.qvel, ids.qvel)]
        analytic = dyn.mass_matrix(qpos[list(ids.qpos)], theta) + rotational
        assert np.linalg.norm(engine - analytic) <= ROUNDING * np.linalg.norm(engine)
        # Without the 1e-10 term, the point-mass model of NOTES.md is still
        # within 1e-9 relative, the bound the issue states.
        plain = dyn.mass_matrix(qpos[list(ids.qpos)], theta)
        assert np.linalg.norm(engine - plain) <= 1e-9 * np.linalg.norm(engine)


@pytest.mark.parametrize("side", SIDES)
def test_coriolis_and_gravity_match_qfrc_bias(odd_plant, odd_arms, data, side):
    ids = odd_plant.arm(side)
    arm, theta = arm_params(odd_arms, side)
    g = odd_arms.simulation.gravity
    for qpos, qvel in random_states(np.random.default_rng(2)):
        set_state(odd_plant, data, qpos, qvel)
        q, dq = qpos[list(ids.qpos)], qvel[list(ids.qvel)]
        analytic = dyn.coriolis_matrix(q, dq, theta) @ dq + dyn.gravity_torque(q, theta, arm.l1, g)
        engine = data.qfrc_bias[list(ids.qvel)]
        # Rotational inertia about the hinge axis is constant in q: it adds
        # no bias force, so only rounding separates the two.
        scale = np.linalg.norm(engine) + 1.0
        assert np.linalg.norm(engine - analytic) <= ROUNDING * scale


@pytest.mark.parametrize("side", SIDES)
def test_kinematics_match_site_xpos_and_mj_jacSite(odd_plant, odd_arms, data, side):
    ids = odd_plant.arm(side)
    arm, _ = arm_params(odd_arms, side)
    jacp = np.zeros((3, odd_plant.model.nv))
    for qpos, qvel in random_states(np.random.default_rng(3)):
        set_state(odd_plant, data, qpos, qvel)
        q = qpos[list(ids.qpos)]
        world = data.site_xpos[ids.tip_site]
        tip = dyn.tip_position(q, arm.l1, arm.l2) + np.array(ids.base)
        np.testing.assert_allclose(tip, world[[0, 2]], rtol=0, atol=1e-14)
        assert abs(world[1]) < 1e-15  # the arm stays in its plane
        mujoco.mj_jacSite(odd_plant.model, data, jacp, None, ids.tip_site)
        engine = jacp[np.ix_([0, 2], list(ids.qvel))]
        np.testing.assert_allclose(dyn.tip_jacobian(q, arm.l1, arm.l2), engine, rtol=0, atol=1e-14)
        # The scalar kernel used per step agrees with the array forms exactly.
        x, y, vx, vy = dyn.tip_terms(*q, *qvel[list(ids.qvel)], arm.l1, arm.l2)
        np.testing.assert_allclose([vx, vy], engine @ qvel[list(ids.qvel)], rtol=0, atol=1e-13)


def test_regressor_identity(odd_arms):
    """Y theta = M lambda q' + C lambda q - G for any theta (NOTES.md)."""
    rng = np.random.default_rng(4)
    arm = odd_arms.master
    for _ in range(50):
        q, dq = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        theta = rng.uniform(0.1, 3.0, 3)
        lam, g = rng.uniform(0.5, 20), rng.uniform(0, 12)
        lhs = dyn.regressor(q, dq, lam, arm.l1, g) @ theta
        rhs = (dyn.mass_matrix(q, theta) @ (lam * dq) + dyn.coriolis_matrix(q, dq, theta) @ (lam * q)
               - dyn.gravity_torque(q, theta, arm.l1, g))
        np.testing.assert_allclose(lhs, rhs, rtol=1e-12, atol=1e-12)


def test_per_joint_regressor_identity(odd_arms):
    """Y theta = M Lambda q' + C Lambda q - G, Lambda = diag(lambda_1, lambda_2), for any theta (MODELS.md 1:
    a gain is one number or one per joint); with lambda_1 = lambda_2 it is the scalar form's bits exactly.
    Tolerance 1e-12: the same sums in another order, on terms of order 100."""
    rng = np.random.default_rng(14)
    arm = odd_arms.master
    for _ in range(50):
        q, dq = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        theta = rng.uniform(0.1, 3.0, 3)
        lam, g = rng.uniform(0.5, 20, 2), rng.uniform(0, 12)
        y11, y12, y13, y21, y22 = dyn.regressor_terms_per_joint(*q, *dq, *lam, g / arm.l1)
        lhs = np.array([[y11, y12, y13], [y21, y22, 0.0]]) @ theta
        rhs = (dyn.mass_matrix(q, theta) @ (lam * dq) + dyn.coriolis_matrix(q, dq, theta) @ (lam * q)
               - dyn.gravity_torque(q, theta, arm.l1, g))
        np.testing.assert_allclose(lhs, rhs, rtol=1e-12, atol=1e-12)
        same = dyn.regressor_terms_per_joint(*q, *dq, lam[0], lam[0], g / arm.l1)
        assert same == dyn.regressor_terms(*q, *dq, lam[0], g / arm.l1)


def test_mass_matrix_derivative_minus_twice_coriolis_is_skew():
    rng = np.random.default_rng(5)
    theta = dyn.theta_from_masses(2.3, 4.6, 0.5, 0.5)
    for _ in range(20):
        q, dq = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        # dM/dt = dM/dq2 * q2' exactly: M depends on q2 through cos q2 only.
        dm = np.array([[-2.0, -1.0], [-1.0, 0.0]]) * theta[1] * np.sin(q[1]) * dq[1]
        n = dm - 2.0 * dyn.coriolis_matrix(q, dq, theta)
        np.testing.assert_allclose(n, -n.T, rtol=0, atol=1e-14)


def test_theta_of_the_paper():
    np.testing.assert_allclose(dyn.theta_from_masses(2.3, 4.6, 0.5, 0.5), [1.15, 1.15, 1.725], rtol=1e-15)
