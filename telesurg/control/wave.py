"""Wave variables per joint (MODELS.md 1; Niemeyer and Slotine 1991, 2004), on any arm.

The channel carries waves, not states; impedance b > 0. At step k, per joint::

    master:  v_m = wave held from the slave
             tau_c,m = b q_m' - sqrt(2b) v_m         (the channel's push against the master)
             tau_m = g_m - tau_c,m
             u_m = sqrt(2b) q_m' - v_m                (sent to the slave)
    slave:   u_s = wave held from the master
             tau_c,s = (K_d (sqrt(2b) u_s / b - q_s') + K_p (q_sd - q_s)) / (1 + K_d / b)
             qd_s' = (sqrt(2b) u_s - tau_c,s) / b     (velocity the wave commands)
             tau_s = g_s + tau_c,s
             v_s = u_s - sqrt(2/b) tau_c,s            (sent to the master)
             q_sd(k+1) = q_sd(k) + dt qd_s'

q_sd(0) = q_m(0). Before the first wave arrives a receiver holds the zero
wave; both delays must be at least one step (refused otherwise), and a packet
delay below one step (jitter, trace) is taken as one step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from telesurg.config import Gain, spec
from telesurg.control.base import (
    BOOK,
    Gravity,
    Packed,
    SideContext,
    empty_book,
    gravity_compensation,
    gravity_theta,
    keep_book,
    per_joint,
)
from telesurg.kernel import kernel
from telesurg.layout import (
    SIDE_DQ,
    SIDE_HELD,
    SIDE_LAW_P,
    SIDE_LAW_S,
    SIDE_N,
    SIDE_OUT,
    SIDE_Q,
    SIDE_SCRATCH,
    SIDE_TAU,
)

NAME = "wave"
CODE = 3
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = True
MIN_DELAY_STEPS = 1
ENERGY_BOOK = True  # MODELS.md 9.1: the wave ports (master: -tau_c,m, q_m'; slave: tau_c,s, qd_s'), d = 0


@dataclass(frozen=True)
class Config:
    """The ``[controller.wave]`` keys (MODELS.md section 1, ``wave``).

    ``impedance`` b (N m s/rad), ``stiffness`` K_p (N m/rad) and ``damping`` K_d (N m s/rad), the
    slave's gains, each one number or one per joint; ``gravity``, the compensation g_i.
    """

    impedance: Gain = spec(10.0, "N m s/rad", gt=0.0, doc="wave impedance b (one for every joint, or one per joint)")
    stiffness: Gain = spec(100.0, "N m/rad", gt=0.0, doc="K_p, slave position gain")
    damping: Gain = spec(10.0, "N m s/rad", gt=0.0, doc="K_d, slave velocity gain")
    gravity: Gravity = spec("estimate", doc="gravity compensation g_i: theta_hat0, the true theta, or none")


# Parameters: SIDE, DT, then per joint b, sqrt(2b), sqrt(2/b), K_p, K_d (n each, in that order), then theta_g
SIDE, DT, JOINTS = 0, 1, 2
B, SQRT_2B, SQRT_2_OVER_B, KP, KD = range(5)
# State: the energy book, then (slave) q_sd (n); the master keeps n unused entries so both sides share one layout.


def pack(config: Config, side: SideContext) -> Packed:
    """One side's parameters and initial state (the law-module protocol of telesurg.control.base).

    Parameters [side (0 master, 1 slave), dt (s), then per joint b, sqrt(2b), sqrt(2/b), K_p, K_d
    (n each), theta_g]; state: an empty energy book, then q_sd(0) = q_m(0) (n; unused on the
    master).
    """
    n = side.n
    b = per_joint(config.impedance, n)
    params = [0.0 if side.side == "master" else 1.0, side.timestep, *b, *[math.sqrt(2.0 * v) for v in b],
              *[math.sqrt(2.0 / v) for v in b], *per_joint(config.stiffness, n), *per_joint(config.damping, n),
              *gravity_theta(config.gravity, side)]
    return Packed(params, [*empty_book(), *side.master_q0])


def theta_logged(side: SideContext) -> int:
    """0: the wave law logs no theta_hat."""
    return 0


@kernel
def gain(U, p, n, which, j):
    """Joint j's value of a per-joint parameter (B, SQRT_2B, SQRT_2_OVER_B, KP, KD)."""
    return U[p + JOINTS + which * n + j]


@kernel
def slave_coupling(U, p, s, n, q, dq, u, j):
    """tau_c,s for joint j (N m): the slave's PD on the wave-commanded velocity and q_sd."""
    b, kd = gain(U, p, n, B, j), gain(U, p, n, KD, j)
    return (kd * (gain(U, p, n, SQRT_2B, j) * u / b - dq) + gain(U, p, n, KP, j) * (U[s + j] - q)) / (1.0 + kd / b)


@kernel
def message(U, port):
    """Master: u_m = sqrt(2b) q' - v_m. Slave: v_s = u_s - sqrt(2/b) tau_c,s. Then zeros to 2 n."""
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S]) + BOOK
    n, q, dq, h, out = (int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_DQ]),
                        int(U[port + SIDE_HELD]), int(U[port + SIDE_OUT]))
    if U[p + SIDE] == 0.0:
        for j in range(n):
            U[out + j] = gain(U, p, n, SQRT_2B, j) * U[dq + j] - U[h + j]
            U[out + n + j] = 0.0
        return
    for j in range(n):
        u = U[h + j]
        U[out + j] = u - gain(U, p, n, SQRT_2_OVER_B, j) * slave_coupling(U, p, s, n, U[q + j], U[dq + j], u, j)
        U[out + n + j] = 0.0


@kernel
def torque(U, port, xpos, xmat):
    """Each side's wave-variable torque (N m) at step k: MODELS.md section 1, ``wave``.

    Master: tau_m = g_m - tau_c,m with tau_c,m = b q_m' - sqrt(2b) v_m, v_m the held wave. Slave:
    tau_s = g_s + tau_c,s with tau_c,s = (K_d (sqrt(2b) u_s / b - q_s') + K_p (q_sd - q_s)) /
    (1 + K_d / b), then q_sd(k+1) = q_sd(k) + dt qd_s', qd_s' = (sqrt(2b) u_s - tau_c,s) / b. Then
    one step of the energy book on the wave ports (master: -tau_c,m, q_m'; slave: tau_c,s, qd_s'),
    d = 0 (MODELS.md section 9.1).
    """
    p, s = int(U[port + SIDE_LAW_P]), int(U[port + SIDE_LAW_S]) + BOOK
    n, q, dq, h, tau, g = (int(U[port + SIDE_N]), int(U[port + SIDE_Q]), int(U[port + SIDE_DQ]),
                           int(U[port + SIDE_HELD]), int(U[port + SIDE_TAU]), int(U[port + SIDE_SCRATCH]))
    gravity_compensation(U, port, xpos, xmat, U, p + JOINTS + 5 * n, g)
    dt = U[p + DT]
    force, velocity = g + n, g + 2 * n  # the port's force on the arm side and the velocity it sees
    if U[p + SIDE] == 0.0:
        for j in range(n):
            b, c = gain(U, p, n, B, j), gain(U, p, n, SQRT_2B, j)
            coupling = b * U[dq + j] - c * U[h + j]
            U[tau + j] = U[g + j] - coupling
            U[force + j] = -coupling
        keep_book(U, port, dt, force, dq, n, 0.0)
        return
    for j in range(n):
        b, c = gain(U, p, n, B, j), gain(U, p, n, SQRT_2B, j)
        u = U[h + j]
        coupling = slave_coupling(U, p, s, n, U[q + j], U[dq + j], u, j)
        U[tau + j] = U[g + j] + coupling
        U[force + j] = coupling
        U[velocity + j] = (c * u - coupling) / b
        U[s + j] = U[s + j] + dt * U[velocity + j]
    keep_book(U, port, dt, force, velocity, n, 0.0)


def margin(config: Config, network: dict, scenario) -> float | None:
    """None: summary.json reports no stability margin for wave (MODELS.md section 6)."""
    return None
