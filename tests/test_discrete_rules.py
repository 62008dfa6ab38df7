"""Which sample each discrete-time rule uses: channel, adaptation, tissue, operator."""

import math

import numpy as np
import pytest

from telesurg.channel import DelayLine, delay_steps
from telesurg.control import AdaptiveSide
from telesurg.dynamics import regressor
from telesurg.operator import ImpedanceOperator, ImpedanceParams
from telesurg.tissue import AttachedTissue, HeartSurface, KelvinBoltzmannParams, UnilateralTissue

# --- channel -----------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 2, 3, 7, 100])
def test_delay_line_outputs_sample_k_minus_n_and_holds_the_first(n):
    line = DelayLine(n)
    out = [line.transmit(k + 10) for k in range(3 * n + 5)]
    expected = [max(k - n, 0) + 10 for k in range(3 * n + 5)]
    assert out == expected


def test_zero_delay_is_a_pass_through():
    line = DelayLine(0)
    assert [line.transmit(k) for k in range(5)] == [0, 1, 2, 3, 4]


def test_delay_steps_counts_whole_timesteps_within_1e9_seconds():
    assert delay_steps(0.1, 0.001) == 100
    assert delay_steps(0.0, 0.001) == 0
    assert delay_steps(0.1 + 5e-10, 0.001) == 100  # inside the 1e-9 s tolerance
    with pytest.raises(ValueError, match="whole number"):
        delay_steps(0.1 + 2e-9, 0.001)
    with pytest.raises(ValueError, match="whole number"):
        delay_steps(0.0005, 0.001)
    with pytest.raises(ValueError, match=">= 0"):
        delay_steps(-0.001, 0.001)
    with pytest.raises(ValueError, match=">= 0"):
        delay_steps(math.nan, 0.001)


# --- adaptation (eqs. 9 and 13) -----------------------------------------------


def test_adaptive_side_uses_theta_hat_k_then_takes_one_euler_step():
    lam, k_gain, gamma, dt, l1, g = 10.0, 3.0, 0.1, 0.001, 0.5, 9.81
    side = AdaptiveSide(lam, k_gain, gamma, (0.4, 0.8, 1.0), l1, g, dt)
    rng = np.random.default_rng(7)
    theta = np.array([0.4, 0.8, 1.0])
    for _ in range(20):
        q, dq, remote = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-5, 5, 2)
        y = regressor(q, dq, lam, l1, g)
        r = dq + lam * q
        expected_tau = k_gain * (remote - r) - y @ theta
        assert side.message(tuple(q), tuple(dq)) == pytest.approx(tuple(r), rel=1e-15)
        tau = side.torque(tuple(q), tuple(dq), tuple(remote))
        np.testing.assert_allclose(tau, expected_tau, rtol=1e-12, atol=1e-12)
        theta = theta + dt * gamma * (y.T @ r)  # theta_hat(k+1), used next step
        np.testing.assert_allclose(side.theta_hat, theta, rtol=1e-12, atol=1e-14)


# --- tissue (eq. 2, exact discretization) --------------------------------------


def test_kelvin_boltzmann_step_response_is_exact():
    """Held input u: F(k) = u (1 - e^(-k dt / gamma)) exactly, applied F(0) = 0."""
    dt, gamma, beta = 0.001, 0.06, 100.76
    tissue = AttachedTissue(KelvinBoltzmannParams(beta, 0.0, gamma, 0.0, 0.0), dt)
    tissue.force(0.0, (0.0, 0.0), (0.0, 0.0))  # sets the origin; F(0) = 0 regardless
    displaced = (0.02, -0.01)
    forces = [tissue.force(k * dt, displaced, (0.0, 0.0)) for k in range(1, 400)]
    for k, f in enumerate(forces, start=1):
        # F(1) = 0 still: the step-0 input was zero displacement.
        decay = 1.0 - math.exp(-(k - 1) * dt / gamma)
        np.testing.assert_allclose(f, np.multiply(displaced, beta * decay), rtol=1e-12, atol=1e-15)


def test_tissue_force_at_step_k_uses_inputs_up_to_k_minus_1():
    dt = 0.001
    params = KelvinBoltzmannParams(100.0, 30.0, 0.06, 0.1, 2.0)
    tissue = AttachedTissue(params, dt)
    e = math.exp(-dt / 0.06)
    tips = [(0.0, 0.0), (0.01, 0.02), (0.03, -0.01), (0.02, 0.0)]
    vels = [(0.0, 0.0), (0.5, -0.2), (0.1, 0.3), (0.0, 0.0)]
    state = np.zeros(2)
    for k, (tip, vel) in enumerate(zip(tips, vels)):
        applied = tissue.force(k * dt, tip, vel)
        np.testing.assert_allclose(applied, state, rtol=0, atol=1e-15)
        u = params.stiffness * np.array(tip) + params.damping * np.array(vel) + params.active(k * dt)
        state = e * state + (1 - e) * u


def test_unilateral_tissue_never_pulls_and_relaxes_out_of_contact():
    dt = 0.001
    params = KelvinBoltzmannParams(100.0, 30.0, 0.06, 0.0, 0.0)
    surface = HeartSurface(offset=0.0, amplitude=0.0, omega=0.0)
    tissue = UnilateralTissue(params, surface, dt)
    tissue.force(0.0, (0.0, 0.0), (0.0, 0.0))  # surface at the tip's start height
    pressed = [tissue.force(k * dt, (0.0, -0.01), (0.0, 0.0)) for k in range(1, 200)]
    assert all(f[0] == 0.0 and f[1] <= 0.0 for f in pressed)
    assert pressed[-1][1] < -0.9  # ~ -beta * 0.01 = -1 N after 3 gamma
    assert tissue.in_contact
    lifted = tissue.force(0.2, (0.0, 0.005), (0.0, 0.0))
    assert lifted == (0.0, 0.0) and not tissue.in_contact
    state_before = tissue._state
    tissue.force(0.201, (0.0, 0.005), (0.0, 0.0))
    assert 0.0 < tissue._state < state_before  # the state relaxes towards zero
    # Pressing again at once: the relaxed state is what is applied first.
    relaxed = tissue._state
    again = tissue.force(0.202, (0.0, -0.01), (0.0, 0.0))
    assert again == (0.0, -relaxed)


def test_unilateral_tissue_withdrawal_never_produces_pull():
    dt = 0.001
    params = KelvinBoltzmannParams(100.0, 300.0, 0.06, 0.0, 0.0)
    tissue = UnilateralTissue(params, HeartSurface(0.0, 0.0, 0.0), dt)
    tissue.force(0.0, (0.0, 0.0), (0.0, 0.0))
    # In contact but pulling out fast: u < 0, the state goes negative, the force stays 0.
    for k in range(1, 50):
        f = tissue.force(k * dt, (0.0, -0.001), (0.0, 1.0))
        assert f[1] <= 0.0
    assert tissue._state < 0.0
    assert tissue.force(0.05, (0.0, -0.001), (0.0, 1.0)) == (0.0, -0.0)


def test_unilateral_surface_moves_with_the_heart():
    s = HeartSurface(offset=0.002, amplitude=0.005, omega=2.0)
    assert s.height(0.0, 1.0) == pytest.approx(1.002)
    assert s.height(math.pi / 4, 1.0) == pytest.approx(1.007)
    assert s.speed(0.0) == pytest.approx(0.01)


# --- operator (eq. 5) -------------------------------------------------------------


def test_operator_acceleration_term_uses_the_previous_step():
    dt = 0.001
    p = ImpedanceParams(stiffness=100.0, damping=2.0, mass=0.01, intent_amplitude=5.0,
                        intent_omega=0.1, intent_direction=(1.0, 0.5))
    op = ImpedanceOperator(p, dt)
    home = (0.9, 0.4)
    v0, v1, v2 = (0.0, 0.0), (0.1, -0.2), (0.4, 0.1)
    f0 = op.force(0.0, home, v0)
    assert f0 == pytest.approx((0.0, 0.0), abs=1e-15)  # no intent, no displacement, x'' = 0
    tip1 = (0.91, 0.38)
    f1 = op.force(dt, tip1, v1)
    intent = 5.0 * math.sin(0.1 * dt)
    expect = [intent * d - (100.0 * (x - h) + 2.0 * v + 0.01 * (v - vp) / dt)
              for d, x, h, v, vp in zip((1.0, 0.5), tip1, home, v1, v0)]
    assert f1 == pytest.approx(tuple(expect), rel=1e-13)
    f2 = op.force(2 * dt, tip1, v2)  # x'' = (v2 - v1) / dt, not v2 - v0
    intent = 5.0 * math.sin(0.1 * 2 * dt)
    expect = [intent * d - (100.0 * (x - h) + 2.0 * v + 0.01 * (v - vp) / dt)
              for d, x, h, v, vp in zip((1.0, 0.5), tip1, home, v2, v1)]
    assert f2 == pytest.approx(tuple(expect), rel=1e-13)


def test_zero_operator_mass_removes_the_acceleration_term():
    dt = 0.001
    op = ImpedanceOperator(ImpedanceParams(mass=0.0, intent_amplitude=0.0), dt)
    op.force(0.0, (0.0, 0.0), (0.0, 0.0))
    assert op.force(dt, (0.0, 0.0), (1.0, -1.0)) == pytest.approx((-2.0, 2.0), rel=1e-15)
