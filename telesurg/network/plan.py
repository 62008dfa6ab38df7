"""A direction's kernel parameters and initial state, from the scenario (MuJoCo-free)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from telesurg.network import channel
from telesurg.network.draws import packet_draws


@dataclass(frozen=True)
class DirectionPlan:
    """What :mod:`telesurg.network.channel` needs for one direction."""

    params: list[float]  # channel.PARAMS entries; DRAWS is 0 (the caller relocates it)
    state: list[float]
    draws: np.ndarray  # per-packet J (s) or NaN (lost); empty for a formula channel


def whole_steps(seconds: float, dt: float) -> int:
    """``round(seconds / dt)``: a duration (s) in whole physics steps of dt (s), rounded half to even."""
    return round(seconds / dt)


def plan_direction(scenario, direction: str, min_steps: int, width: int = channel.PLANAR_WIDTH) -> DirectionPlan:
    """Sizes the bucket ring and payload ring by the largest delay the run can see; ``width`` is the
    payload's (telesurg.layout.payload_width)."""
    c = scenario.channel
    dt = scenario.simulation.timestep
    last = scenario.steps  # the final sample at t = duration is step n
    period = whole_steps(c.send_period, dt) if c.send_period is not None else 1
    playout = whole_steps(c.playout_delay, dt)
    traced = bool(c.trace_ms(direction))
    base = 0.0 if traced else getattr(c, f"{direction}_delay")
    amplitude = 0.0 if traced else c.delay_amplitude
    drawn = c.random
    packets = last // period + 1
    draws = packet_draws(c, direction, packets) if drawn else np.zeros(0)
    if drawn and draws.size:
        finite = draws[np.isfinite(draws)]
        largest = base + amplitude + (float(finite.max()) if finite.size else 0.0)
    else:
        largest = base + amplitude
    largest_steps = max(min_steps, math.ceil(max(largest, 0.0) / dt) + 1, playout)
    largest_steps = min(largest_steps, last + 1)
    buckets = largest_steps + 2
    capacity = largest_steps // period + 2
    params = [0.0] * channel.PARAMS
    params[channel.DRAWN] = 1.0 if drawn else 0.0
    params[channel.BASE] = base
    params[channel.AMPLITUDE] = amplitude
    params[channel.FREQUENCY] = 0.0 if traced else c.delay_frequency
    params[channel.DT] = dt
    params[channel.PERIOD] = float(period)
    params[channel.PLAYOUT] = float(playout)
    params[channel.MIN_STEPS] = float(min_steps)
    params[channel.LAST_STEP] = float(last)
    params[channel.BUCKETS] = float(buckets)
    params[channel.CAPACITY] = float(capacity)
    params[channel.DRAWS] = 0.0
    params[channel.NDRAWS] = float(draws.size)
    params[channel.WIDTH] = float(width)
    return DirectionPlan(params, channel.initial_state(buckets, capacity, width), draws)


def network_summary(state: list[float] | np.ndarray, dt: float, samples: int) -> dict:
    """summary.json's per-direction packet counters from a channel's final state.

    stale: packets that arrived within the run (arrival step <= n) but were
    never held, because a newer one was held first or arrived in the same step
    (with a playout buffer, also those still waiting in it at the end).
    """
    arrived = float(state[channel.ARRIVED])
    held = float(state[channel.HELD_COUNT])
    return {"sent": int(state[channel.SENT]), "lost": int(state[channel.LOST]), "stale": int(arrived - held)}
