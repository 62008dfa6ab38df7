"""Spring and damper in series (MODELS.md 3; the standard Maxwell model).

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
    stiffness: float = spec(100.76, "N/m", gt=0.0, doc="k (series spring)")
    damping: float = spec(30.76, "N s/m", gt=0.0, doc="b (series damper)")


DAMPING, DECAY, GAIN = 0, 1, 2


def pack(config: Config, tissue, dt: float) -> Packed:
    decay = math.exp(-dt / (config.damping / config.stiffness))
    return Packed([config.damping, decay, 1.0 - decay], [0.0])


@kernel
def force(P, p, S, s, delta, rate, a):
    applied = S[s]
    S[s] = P[p + DECAY] * applied + P[p + GAIN] * (P[p + DAMPING] * rate)
    return applied + a
