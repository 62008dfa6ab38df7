"""Wave variables per joint (MODELS.md 1; Niemeyer and Slotine 1991, 2004).

The channel carries waves, not states; impedance b > 0. At step k:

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

from telesurg.config import spec
from telesurg.control.base import Gravity, Packed, SideContext, gravity_theta
from telesurg.dynamics import gravity_terms
from telesurg.kernel import kernel

NAME = "wave"
CODE = 3
LOGS_THETA_HAT = False
MIN_DELAY_STEPS = 1


@dataclass(frozen=True)
class Config:
    impedance: float = spec(10.0, "N m s/rad", gt=0.0, doc="wave impedance b")
    stiffness: float = spec(100.0, "N m/rad", gt=0.0, doc="K_p, slave position gain")
    damping: float = spec(10.0, "N m s/rad", gt=0.0, doc="K_d, slave velocity gain")
    gravity: Gravity = spec("estimate", doc="gravity compensation g_i: theta_hat0, the true theta, or none")


SIDE, B, SQRT_2B, SQRT_2_OVER_B, KP, KD, DT, G_OVER_L1, THETA_G = 0, 1, 2, 3, 4, 5, 6, 7, 8
PARAMS = 10
# State (slave): q_sd (2); the master keeps two unused entries so both sides share one layout.


def pack(config: Config, side: SideContext) -> Packed:
    b = config.impedance
    params = [0.0 if side.side == "master" else 1.0, b, math.sqrt(2.0 * b), math.sqrt(2.0 / b),
              config.stiffness, config.damping, side.timestep, side.g_over_l1,
              *gravity_theta(config.gravity, side)]
    return Packed(params, list(side.master_q0))


@kernel
def slave_coupling(P, p, S, s, q, dq, u, j):
    """tau_c,s for joint j (N m): the slave's PD on the wave-commanded velocity and q_sd."""
    b, kd = P[p + B], P[p + KD]
    return (kd * (P[p + SQRT_2B] * u / b - dq) + P[p + KP] * (S[s + j] - q)) / (1.0 + kd / b)


@kernel
def message(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3):
    """Master: u_m = sqrt(2b) q' - v_m. Slave: v_s = u_s - sqrt(2/b) tau_c,s."""
    if P[p + SIDE] == 0.0:
        c = P[p + SQRT_2B]
        return c * dq1 - h0, c * dq2 - h1, 0.0, 0.0
    c = P[p + SQRT_2_OVER_B]
    return (h0 - c * slave_coupling(P, p, S, s, q1, dq1, h0, 0),
            h1 - c * slave_coupling(P, p, S, s, q2, dq2, h1, 1), 0.0, 0.0)


@kernel
def torque(P, p, S, s, q1, q2, dq1, dq2, h0, h1, h2, h3):
    g1, g2 = gravity_terms(q1, q2, P[p + THETA_G], P[p + THETA_G + 1], P[p + G_OVER_L1])
    if P[p + SIDE] == 0.0:
        b, c = P[p + B], P[p + SQRT_2B]
        return g1 - (b * dq1 - c * h0), g2 - (b * dq2 - c * h1)
    b, c, dt = P[p + B], P[p + SQRT_2B], P[p + DT]
    tc1 = slave_coupling(P, p, S, s, q1, dq1, h0, 0)
    tc2 = slave_coupling(P, p, S, s, q2, dq2, h1, 1)
    S[s] = S[s] + dt * ((c * h0 - tc1) / b)
    S[s + 1] = S[s + 1] + dt * ((c * h1 - tc2) / b)
    return g1 + tc1, g2 + tc2


def margin(config: Config, network: dict, scenario) -> float | None:
    return None
