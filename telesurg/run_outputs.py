"""What a run writes as it steps: pluggable outputs of :class:`telesurg.runner.Simulation`.

An output is told, in this order: :meth:`Output.open` before the clock starts
(where it may refuse, with nothing written yet), :meth:`Output.rows` with each
chunk's sampled rows and contact events, :meth:`Output.after_chunk` once the
chunk is logged, and :meth:`Output.close` however the run ended (ok, diverged,
failed, interrupted). The outputs of one run share its foxglove Context
(``simulation.context``): the MCAP log, the 3D scene, a live server and a
person's commands all see the same channels.

- :class:`LiveServer`: Foxglove's WebSocket server on the run's channels (``--live``);
- :class:`McapLog`: run.mcap (telesurg.mcaplog), then summary.json beside it;
- :class:`Signals`: /telesurg/state's fields as arrays in memory (the Python API);
- :class:`Scene`: the Foxglove 3D scene and events (telesurg.foxglove_scene);
- :class:`Operator`: a person at the master (telesurg.teleop's session);
- :class:`Pacing`: sim time held to a rate of wall time (``--realtime``);
- :class:`Progress`: a progress bar on a terminal;
- :class:`ChunkHook`: a callable told the steps done after each chunk.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from telesurg.engine.rows import Sample, StateEncoder
from telesurg.mcaplog import FLUSH_INTERVAL, StateLogWriter, model_binary


class LiveViewError(RuntimeError):
    """The live view's server could not start; the run did not begin."""


class Output:
    """A run's output; every hook does nothing unless overridden."""

    #: Outputs that need the run's foxglove Context (a log, a scene, a server) ask for one.
    needs_context = False

    def open(self, simulation) -> None:
        """Before the clock starts; may raise to refuse the run (nothing is written yet)."""

    def rows(self, rows: list[list[float]], events: list[tuple[float, bool]], final: bool) -> None:
        """A chunk's sampled rows (Python floats) and contact events, in order; ``final``: the state at
        t = duration."""

    def after_chunk(self, steps_done: int) -> None:
        """After each chunk has been logged."""

    def close(self, simulation, status: str, message: str, end_t: float) -> None:
        """However the run ended; must not raise over another error."""


def _host_port(host: str, port: int) -> str:
    return f"[{host}]:{port}" if ":" in host else f"{host}:{port}"


def _loopback(host: str) -> bool:
    import ipaddress

    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return host == "localhost"


def encoder_of(run) -> StateEncoder:
    """The run's /telesurg/state encoder: its row layout, and whether its law logs theta_hat."""
    theta = any(run.packs.theta)
    unilateral = run.scenario.tissue.contact == "unilateral" and run.packs.tissue is not None
    return StateEncoder(run.row, theta, unilateral)


class LiveServer(Output):
    """Foxglove's WebSocket protocol on the run's channels, on ``host:port`` (0: any free port)."""

    needs_context = True

    def __init__(self, host: str, port: int, notify: Callable[[str], None] | None = None,
                 options: dict | None = None) -> None:
        self.host, self.port, self.notify, self.options = host, port, notify, options or {}
        self.server = None

    def open(self, simulation) -> None:
        """Start the server on the run's context, before the log opens, and say where it listens.

        Raises
        ------
        LiveViewError
            The port cannot be served (busy, or the address refused); nothing was run.
        """
        import foxglove

        # Bound before the log is opened: a busy port must not truncate the run.mcap of an earlier run.
        try:
            self.server = foxglove.start_server(name="telesurg", host=self.host, port=self.port,
                                                context=simulation.context, **self.options)
        except RuntimeError as exc:
            raise LiveViewError(f"--live: cannot serve on {_host_port(self.host, self.port)} ({exc}); "
                                "nothing was run") from None
        if self.notify is not None:
            self.notify(f"live view: ws://{_host_port(self.host, self.server.port)} (Foxglove: Open connection, "
                        "Foxglove WebSocket)" + ("" if _loopback(self.host) else
                                                  "; not loopback: anyone who can reach this port can connect"))

    def close(self, simulation, status: str, message: str, end_t: float) -> None:
        """Stop the server."""
        if self.server is not None:
            self.server.stop()


class McapLog(Output):
    """``out/run.mcap`` as the run goes (crash-safe, telesurg.mcaplog), and ``out/summary.json`` at its end."""

    needs_context = True

    def __init__(self, out: str | Path, metadata: dict[str, dict[str, str]] | None = None) -> None:
        self.out = Path(out)
        self.metadata = metadata
        self.writer: StateLogWriter | None = None

    @property
    def files(self) -> dict[str, str]:
        """The files this output writes: ``{"log": out/run.mcap, "summary": out/summary.json}``."""
        return {"log": str(self.out / "run.mcap"), "summary": str(self.out / "summary.json")}

    def open(self, simulation) -> None:
        """Create the folder and open run.mcap (its scenario, versions and model written first)."""
        run = simulation.run
        self.out.mkdir(parents=True, exist_ok=True)
        self.writer = StateLogWriter(self.out / "run.mcap", simulation.scenario, run.plant.mjcf(),
                                     simulation.context, encoder_of(run), metadata=self.metadata,
                                     binary=model_binary(run.plant.model))
        simulation.writer = self.writer

    def rows(self, rows, events, final: bool) -> None:
        """Log the rows (/telesurg/state and /telesurg/pose, each at its rate), flushing when due."""
        write = self.writer.write
        for row in rows:
            write(row, final=final)
        self.writer.flush_if_due()

    def close(self, simulation, status: str, message: str, end_t: float) -> None:
        """Finish run.mcap (its summary section and footer), however the run ended."""
        if self.writer is not None:
            self.writer.close()

    def write_summary(self, summary: dict) -> None:
        """Write ``summary`` as out/summary.json (indented JSON), once the run has closed."""
        Path(self.files["summary"]).write_text(json.dumps(summary, indent=2) + "\n")


class Signals(Output):
    """/telesurg/state's fields as arrays, collected in memory: what read_state_log gives for the log.

    Each sampled row becomes the message the log would hold (telesurg.engine.rows.StateEncoder),
    flattened the same way ("master.q", "energy.slave_in"...), so the arrays equal those read back
    from run.mcap. ``t`` and ``fields`` are set when the run closes.
    """

    wants_rows = True

    def __init__(self) -> None:
        self.t = np.zeros(0)
        self.fields: dict[str, np.ndarray] = {}
        self._encoder = None
        self._times: list[float] = []
        self._columns: dict[str, list] = {}

    def open(self, simulation) -> None:
        """Take the run's /telesurg/state encoder."""
        self._encoder = encoder_of(simulation.run)

    def rows(self, rows, events, final: bool) -> None:
        """Encode each row as its message and append its flattened fields to the columns."""
        from telesurg.mcaplog import _flatten

        message, columns = self._encoder.message, self._columns
        for row in rows:
            msg = message(row)
            self._times.append(float(msg["t"]))
            _flatten(msg, columns)

    def close(self, simulation, status: str, message: str, end_t: float) -> None:
        """Set ``t`` (s) and ``fields`` (each column as a float array, a row per sample)."""
        self.t = np.asarray(self._times, dtype=float)
        self.fields = {k: np.asarray(v, dtype=float) for k, v in self._columns.items()}


class Scene(Output):
    """The Foxglove 3D scene and the events on the log's context (telesurg.foxglove_scene)."""

    needs_context = True

    def __init__(self) -> None:
        self.scene = None

    def open(self, simulation) -> None:
        """Draw the scene's fixed entities and announce the run (steps, timestep, engine, scenario hash)."""
        from telesurg.foxglove_scene import FoxgloveScene
        from telesurg.provenance import scenario_hash

        s, run = simulation.scenario, simulation.run
        self.scene = FoxgloveScene(simulation.context, run.plant, s)
        self.layout = run.row
        self.scene.announce(f"run started: {s.steps} steps of {s.simulation.timestep:g} s on the {run.engine} "
                            f"engine, scenario sha256 {scenario_hash(s)[:12]}")
        simulation.scene = self.scene

    def rows(self, rows, events, final: bool) -> None:
        """Log the contact events, then draw each row's pose (not the final sample's)."""
        scene = self.scene
        for t, made in events:
            scene.event(t, "contact made" if made else "contact lost")
        if not final:
            for row in rows:
                scene.write(Sample(row, self.layout))

    def close(self, simulation, status: str, message: str, end_t: float) -> None:
        """Log how the run ended at ``end_t`` (s) as an event (info, warning or error), then close."""
        if self.scene is None:
            return
        from foxglove.messages import LogLevel

        level = {"ok": LogLevel.Info, "interrupted": LogLevel.Warning}.get(status, LogLevel.Error)
        self.scene.event(end_t, message or f"run finished at t = {end_t:.3f} s", level)
        self.scene.close()


class Operator(Output):
    """A person at the master (telesurg.teleop.OperatorSession): its channels, events and counts."""

    needs_context = True

    def __init__(self, session, notify: Callable[[str], None] | None = None) -> None:
        self.session, self.notify = session, notify

    def open(self, simulation) -> None:
        """Tell the session's notice (how to connect and send commands)."""
        if self.notify is not None:
            self.notify(self.session.notice)

    def start(self, simulation) -> None:
        """Once the log and the scene are open (the session logs on their channels)."""
        self.session.start(simulation.context, simulation.scene)

    def close(self, simulation, status: str, message: str, end_t: float) -> None:
        """Close the session (its listener and channels)."""
        self.session.close()


class Pacing(Output):
    """Holds sim time to ``rate`` sim seconds per wall second, flushing the log while it waits."""

    def __init__(self, rate: float, notify: Callable[[str], None] | None = None) -> None:
        self.rate, self.notify = rate, notify
        self.writer = None

    def open(self, simulation) -> None:
        """Start the wall clock the sim time is held to (after the log, whose writer it flushes)."""
        self.writer = simulation.writer
        if self.notify is not None:
            self.notify(f"pacing at {self.rate:g} sim s per wall s; Ctrl-C stops the run and finishes its log")
        self.start = time.perf_counter()

    def rows(self, rows, events, final: bool) -> None:
        """Sleep until each row's sim time t is due, ``start + t / rate`` on the wall clock (s)."""
        for row in rows:
            target = self.start + row[1] / self.rate
            while (delay := target - time.perf_counter()) > 0:
                time.sleep(min(delay, FLUSH_INTERVAL / 2))
                if self.writer is not None:
                    self.writer.flush_if_due()


class Progress(Output):
    """A progress bar of the physics steps, on a terminal only (never in CI logs)."""

    def __init__(self, enabled: bool | None = None) -> None:
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.bar = None

    def open(self, simulation) -> None:
        """Show the bar (when enabled) over the scenario's steps."""
        if self.enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=simulation.scenario.steps, unit="step", unit_scale=True, desc="simulating",
                            dynamic_ncols=True, leave=False)

    def after_chunk(self, steps_done: int) -> None:
        """Move the bar to ``steps_done`` physics steps."""
        if self.bar is not None:
            self.bar.update(steps_done - self.bar.n)

    def close(self, simulation, status: str, message: str, end_t: float) -> None:
        """Remove the bar."""
        if self.bar is not None:
            self.bar.close()


class ChunkHook(Output):
    """Calls ``hook(steps_done)`` after each chunk (a soak test samples RSS there)."""

    def __init__(self, hook: Callable[[int], None]) -> None:
        self.hook = hook

    def after_chunk(self, steps_done: int) -> None:
        """Call the hook with the physics steps done."""
        self.hook(steps_done)
