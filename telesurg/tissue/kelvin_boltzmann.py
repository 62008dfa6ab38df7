"""Standard linear solid, the paper's tissue (NOTES.md eq. 2; MODELS.md 3).

::

    gamma F' + F = beta delta + alpha delta' + a(t)

Discretised exactly for an input held over the step (zero-order hold):
F(k+1) = e^(-dt/gamma) F(k) + (1 - e^(-dt/gamma)) u(k), u(k) = beta delta(k) +
alpha delta'(k) + a(t_k); the applied force at step k is the state F(k),
F(0) = 0. Its keys are the paper's, at the top of ``[tissue]``: stiffness
(beta), damping (alpha), relaxation_time (gamma). Passive only if
alpha >= beta gamma (the summary says when a scenario is not).
"""

from __future__ import annotations

import math

from telesurg.kernel import kernel
from telesurg.tissue.base import Packed

NAME = "kelvin_boltzmann"
CODE = 2
Config = None

BETA, ALPHA, DECAY, GAIN = 0, 1, 2, 3


def relaxation_factor(timestep: float, relaxation_time: float) -> float:
    """e^(-dt/gamma): the exact zero-order-hold discretization of the first-order lag."""
    return math.exp(-timestep / relaxation_time)


def pack(config, tissue, dt: float) -> Packed:
    """The model's parameters [beta (N/m), alpha (N s/m), e^(-dt/gamma), 1 - e^(-dt/gamma)] and state [F(0) = 0].

    From the paper's keys at the top of ``[tissue]`` (``stiffness`` beta, ``damping`` alpha,
    ``relaxation_time`` gamma in s); ``config`` is None and ``dt`` is the timestep (s).
    """
    decay = relaxation_factor(dt, tissue.relaxation_time)
    return Packed([tissue.stiffness, tissue.damping, decay, 1.0 - decay], [0.0])


def passive(tissue) -> bool:
    """alpha >= beta gamma: the model stores no energy it did not receive."""
    return tissue.damping >= tissue.stiffness * tissue.relaxation_time


@kernel
def force(P, p, S, s, delta, rate, a):
    """The applied F(k), the state (N); then F(k+1) = e^(-dt/gamma) F(k) + (1 - e^(-dt/gamma)) u(k).

    u(k) = beta delta(k) + alpha delta'(k) + a(t_k): the exact zero-order-hold update of gamma F' +
    F = beta delta + alpha delta' + a (NOTES.md, Tissue, eqs. 1 and 2; MODELS.md section 3,
    ``kelvin_boltzmann``). ``delta`` is the deformation (m), ``rate`` its rate (m/s), ``a`` the
    active force (N).
    """
    applied = S[s]
    drive = P[p + BETA] * delta + P[p + ALPHA] * rate + a
    S[s] = P[p + DECAY] * applied + P[p + GAIN] * drive
    return applied
