"""What both engines' runs share: one buffer (telesurg.layout) read back the same way.

A run steps its MjData with the step composer installed as ``mjcb_control``
(natively compiled, or as Python), then hands back what the buffer holds: the
rows of the sampled steps, the contact events, its status and accumulators.
"""

from __future__ import annotations

import numpy as np

from telesurg import layout as L
from telesurg.engine.checks import REASONS
from telesurg.model import warning_names


class BufferRun:
    """A scenario's run over its buffer ``U`` (MjData.userdata natively, a list on the python engine)."""

    engine = ""

    def __init__(self, scenario, packs, plant, data, U, buffer) -> None:
        self.scenario = scenario
        self.packs = packs
        self.plant = plant
        self.model = plant.model
        self.data = data
        self.U = U
        self.blocks = buffer.at
        self.row = buffer.row
        self.width = buffer.row.width
        self.rows_at = int(buffer.image[L.H_ROWS])
        self.events_at = int(buffer.image[L.H_EVENTS])

    @property
    def steps_done(self) -> int:
        """Physics steps integrated (the final sample at t = duration is not a step)."""
        return min(int(self.U[L.H_STEP]), self.scenario.steps)

    @property
    def running(self) -> bool:
        """Whether the run may step on: not diverged or failed (one at its end still is), its buffer intact."""
        return self.U[L.H_STATUS] == L.RUNNING and self.U[L.H_MAGIC] == L.MAGIC

    def drain(self) -> tuple[list[list[float]], list[tuple[float, bool]]]:
        """The rows and contact events written since the last drain (then forgotten)."""
        U = self.U
        n, e = int(U[L.H_ROW_COUNT]), int(U[L.H_EVENT_COUNT])
        rows = self._rows(n)
        events = [(float(U[self.events_at + 2 * i]), U[self.events_at + 2 * i + 1] != 0.0) for i in range(e)]
        U[L.H_ROW_COUNT] = 0.0
        U[L.H_EVENT_COUNT] = 0.0
        return rows, events

    def _rows(self, n: int):
        if not n:
            return []
        block = self.U[self.rows_at:self.rows_at + n * self.width]
        return np.array(block, dtype=float).reshape(n, self.width)  # a copy: the next chunk reuses the ring

    def divergence(self) -> tuple[float, str] | None:
        """(sim time, reason) if the run diverged."""
        U = self.U
        if U[L.H_MAGIC] != L.MAGIC:
            return self.steps_done * self.scenario.simulation.timestep, "its userdata was reset mid-run"
        if U[L.H_STATUS] != L.DIVERGED:
            if int(self.data.warning.number.sum()) and self.running:
                # A warning MuJoCo raised after the last sample (it may also have reset the data).
                return self.steps_done * self.scenario.simulation.timestep, \
                    "MuJoCo warning " + ", ".join(warning_names(self.data))
            return None
        reason = REASONS[int(U[L.H_REASON])]
        if int(U[L.H_REASON]) == L.REASON_WARNING:
            reason += " " + ", ".join(warning_names(self.data))
        return float(U[L.H_DIVERGED_T]), reason

    def _block(self, name: str, size: int) -> np.ndarray:
        at = self.blocks[name]
        return np.asarray(self.U[at:at + size], dtype=float)

    def accumulators(self) -> np.ndarray:
        """summary.json's numbers (telesurg.metrics); a task-space run's (telesurg.control.task) after
        them, then the master's clutch presses; last, the passivity accumulators (telesurg.layout P_*)
        and both sides' energy books (MODELS.md 9.1; zeros for a law without one)."""
        parts = [self._block("accumulators", len(self.packs.accumulators))]
        if self.packs.task:
            from telesurg.control import task

            presses = self.U[self.blocks["s_master"] + task.S_PRESSES]
            parts += [self._block("task_accumulators", task.ACCUMULATORS), [presses]]
        parts.append(self._block("passivity_accumulators", L.PASSIVITY_ACCUMULATORS))
        for side in ("s_master", "s_slave"):
            parts.append(self._block(side, L.BOOK) if self.packs.book else np.zeros(L.BOOK))
        entries = self.packs.summary_state
        if entries:
            state = self.blocks["s_slave"]
            parts.append(np.array([self.U[state + e] for e in entries], dtype=float))
        return np.concatenate(parts)

    def channel_states(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Each direction's final channel state (forward, backward), for summary.json's packet counters.

        None for a channel of the user's own.
        """
        if self.packs.forward is None:
            return None
        return (self._block("s_forward", len(self.packs.forward.state)),
                self._block("s_backward", len(self.packs.backward.state)))
