"""Per-packet jitter and loss, drawn before the run (MODELS.md section 2, "Randomness").

``channel.seed`` seeds a ``numpy.random.SeedSequence``; ``spawn(2)`` gives the
forward and backward directions, and each direction's ``spawn(2)`` its jitter
and loss streams (so changing the jitter model leaves the loss pattern as it
was). Per packet, in send order:

- jitter J (s): "uniform" ``rng.uniform(-w, w)``, "normal" ``rng.normal(0, w)``,
  "exponential" ``rng.exponential(w)``, "pareto" ``w ((1 - U)^(-1/shape) - 1)``
  with U = ``rng.random()`` (Lomax), "none" 0;
- loss: "bernoulli" U < loss_rate with U = ``rng.random()``; "gilbert_elliott"
  draws ``rng.random((n, 2))``: column 0 moves the chain before the packet
  (G->B when < p, B->G when < r; it starts in G), column 1 loses it when
  below the state's loss probability.

The result is one float64 array per direction: J for a delivered packet, NaN
for a lost one. Both engines and every thread read the same bits.
"""

from __future__ import annotations

import numpy as np

from telesurg.network.config import ChannelConfig

DIRECTIONS = ("forward", "backward")


def streams(seed: int, direction: str) -> tuple[np.random.Generator, np.random.Generator]:
    """(jitter, loss) generators of one direction."""
    jitter, loss = np.random.SeedSequence(seed).spawn(2)[DIRECTIONS.index(direction)].spawn(2)
    return np.random.default_rng(jitter), np.random.default_rng(loss)


def jitter_draws(config: ChannelConfig, rng: np.random.Generator, n: int) -> np.ndarray:
    """J for n packets (s), drawn from ``rng`` (the direction's jitter stream): MODELS.md section 2, "Delay".

    "uniform" U(-w, w), "normal" N(0, w^2), "exponential" of mean w, "pareto" (Lomax)
    w ((1 - U)^(-1/shape) - 1), "none" zeros; w = ``jitter_scale``.
    """
    w = config.jitter_scale
    kind = config.jitter
    if kind == "uniform":
        return rng.uniform(-w, w, n)
    if kind == "normal":
        return rng.normal(0.0, w, n)
    if kind == "exponential":
        return rng.exponential(w, n)
    if kind == "pareto":
        return w * ((1.0 - rng.random(n)) ** (-1.0 / config.pareto_shape) - 1.0)
    return np.zeros(n)


def gilbert_elliott_states(u: np.ndarray, p: float, r: float) -> np.ndarray:
    """Bad-state flags per packet of the two-state chain (starts Good, moves before each packet).

    Vectorised: where exactly one of (u < p, u < r) holds, the next state is
    fixed whatever the last one (u < p alone: Bad; u < r alone: Good); where
    both hold the state flips; where neither, it stays. So a state is the
    last fixed value XOR the parity of the flips since.
    """
    to_bad, to_good = u < p, u < r
    flip = to_bad & to_good
    fixed = to_bad != to_good
    flips = np.cumsum(flip)
    last = np.maximum.accumulate(np.where(fixed, np.arange(u.size), -1))
    has = last >= 0
    at = np.where(has, last, 0)
    base = np.where(has, to_bad[at], False)
    since = flips - np.where(has, flips[at], 0)
    return base ^ (since % 2 == 1)


def loss_draws(config: ChannelConfig, rng: np.random.Generator, n: int) -> np.ndarray:
    """Lost flags per packet."""
    if config.loss == "bernoulli":
        return rng.random(n) < config.loss_rate
    if config.loss == "gilbert_elliott":
        u = rng.random((n, 2))
        bad = gilbert_elliott_states(u[:, 0], config.ge_good_to_bad, config.ge_bad_to_good)
        return u[:, 1] < np.where(bad, config.ge_loss_bad, config.ge_loss_good)
    return np.zeros(n, dtype=bool)


def packet_draws(config: ChannelConfig, direction: str, packets: int) -> np.ndarray:
    """J per packet (s), NaN where lost; a trace's delays (s, cycled by the kernel) when traced."""
    trace = config.trace_ms(direction)
    if trace:
        return np.asarray(trace, dtype=float) / 1000.0
    jitter_rng, loss_rng = streams(config.seed, direction)
    jitter = jitter_draws(config, jitter_rng, packets)
    lost = loss_draws(config, loss_rng, packets)
    return np.where(lost, np.nan, jitter)
