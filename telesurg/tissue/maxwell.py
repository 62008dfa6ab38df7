"""Spring and damper in series (MODELS.md 3; the standard Maxwell model).

::

    tau F' + F = b delta',  tau = b / k;   applied F(k) + a(t_k)

F(k+1) = e^(-dt/tau) F(k) + (1 - e^(-dt/tau)) b delta'(k), the exact update
for a held input; F(0) = 0. The paper's Table 1 prints f = kx + alpha f', a
misprint-like variant of this standard form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from telesurg.config import spec
from telesurg.kernel import kernel
from telesurg.tissue.base import Packed

NAME = "maxwell"
CODE = 3


@dataclass(frozen=True)
class Config:
    """The ``[tissue.maxwell]`` keys (MODELS.md section 3, ``maxwell``).

    The series ``stiffness`` k (N/m) and ``damping`` b (N s/m).
    """

    stiffness: float = spec(100.76, "N/m", gt=0.0, doc="k (series spring)")
    damping: float = spec(30.76, "N s/m", gt=0.0, doc="b (series damper)")


DAMPING, DECAY, GAIN = 0, 1, 2


def pack(config: Config, tissue, dt: float) -> Packed:
    """The model's parameters [b (N s/m), e^(-dt/tau), 1 - e^(-dt/tau)], tau = b / k (s), and state [F(0) = 0].

    ``dt`` is the timestep (s); ``tissue`` is not used.
    """
    decay = math.exp(-dt / (config.damping / config.stiffness))
    return Packed([config.damping, decay, 1.0 - decay], [0.0])


@kernel
def force(P, p, S, s, delta, rate, a):
    """The applied F(k) + a (N); then F(k+1) = e^(-dt/tau) F(k) + (1 - e^(-dt/tau)) b delta'(k).

    The exact update, for a held input, of tau F' + F = b delta', tau = b / k: MODELS.md section 3,
    ``maxwell``. ``delta`` is the deformation (m), ``rate`` its rate (m/s), ``a`` the active force
    (N); ``delta`` itself is not used.
    """
    applied = S[s]
    S[s] = P[p + DECAY] * applied + P[p + GAIN] * (P[p + DAMPING] * rate)
    return applied + a
