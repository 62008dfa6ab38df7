"""Communication channel between master and slave (NOTES.md, eqs. 9 and 11).

A channel is anything with ``transmit(sample) -> received``: called once per
physics step with what the sender has now, it returns what the receiver has
now. To model another network (jitter, loss, time-varying delay), write a class
with that one method and pass it to :class:`telesurg.loop.ClosedLoop`.
"""

from __future__ import annotations

from collections import deque
from typing import Generic, Protocol, TypeVar

T = TypeVar("T")

#: A delay must be a whole number of timesteps to within this (s).
DELAY_TOLERANCE = 1e-9


class Channel(Protocol[T]):
    """One direction of the network, advanced once per physics step."""

    def transmit(self, sample: T) -> T:
        """Send this step's sample; return the sample the receiver holds now."""
        ...


def delay_steps(delay: float, timestep: float) -> int:
    """Delay in whole physics steps.

    Raises:
        ValueError: if delay is negative or not a whole number of timesteps to
            within DELAY_TOLERANCE seconds.
    """
    if not delay >= 0.0:
        raise ValueError(f"delay must be >= 0 s, got {delay!r}")
    steps = round(delay / timestep)
    if abs(steps * timestep - delay) > DELAY_TOLERANCE:
        raise ValueError(
            f"delay {delay!r} s is not a whole number of timesteps of {timestep!r} s"
        )
    return steps


class DelayLine(Generic[T]):
    """Constant delay of ``steps`` physics steps.

    At step k the receiver gets the sample sent at step k - steps. Before the
    first sample arrives (k < steps) it holds the sample sent at k = 0.
    ``steps == 0`` passes each sample through unchanged. Memory grows with the
    samples sent, up to ``steps`` of them, so a delay longer than the run costs
    no more than the run.
    """

    __slots__ = ("steps", "_buffer", "_first")

    def __init__(self, steps: int) -> None:
        if steps < 0:
            raise ValueError(f"steps must be >= 0, got {steps}")
        self.steps = steps
        self._buffer: deque[T] = deque(maxlen=steps or None)
        self._first: T | None = None

    def transmit(self, sample: T) -> T:
        n = self.steps
        if n == 0:
            return sample
        buffer = self._buffer
        if len(buffer) == n:
            out = buffer[0]  # sent at k - n; append() below drops it
        else:
            if not buffer:
                self._first = sample
            out = self._first
        buffer.append(sample)
        return out
