"""Headless runs: a scenario stepped to its end on its engine, logged to MCAP, summarised.

Both engines step in chunks and hand back the rows of the sampled steps
(telesurg.engine); this module logs them, draws the 3D scene, paces a live
view, shows progress and writes summary.json. A run stops early when it
diverges (telesurg.engine.checks); its log up to then is a complete MCAP file.
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import mujoco

from telesurg.engine.checks import MAX_JOINT_ANGLE, MAX_JOINT_SPEED, MAX_THETA_HAT, MAX_TORQUE  # noqa: F401
from telesurg.model import Plant
from telesurg.scenario import Scenario
from telesurg.summary import run_summary

#: Physics steps per chunk: mj_step(m, d, CHUNK) between two drains of the logged rows.
CHUNK = 2000
#: The shortest chunk of an overlapped run's tail (telesurg.runner.overlapped_chunk).
TAIL = 32


def overlapped_chunk(remaining: int, chunk: int = CHUNK) -> int:
    """The next chunk's steps when the log of each chunk is written while the next one steps.

    The last chunk's rows are written with nothing left to overlap them, so the run's last chunks
    halve, down to TAIL steps: each still steps for longer than the log of
    the one before takes to write while a row's log costs less than half of its steps' stepping,
    and the write left at the end is of a few rows, not of a whole chunk's.
    """
    if remaining <= TAIL:
        return remaining
    return min(chunk, remaining - max(TAIL, remaining // 2))


from telesurg.run_outputs import LiveViewError  # noqa: E402,F401  (the CLI catches it here)


class Interrupted(KeyboardInterrupt):
    """A run stopped by a signal (``signal_name``); its log was finished. ``result`` is the partial run."""

    def __init__(self, signal_name: str = "SIGINT", result: RunResult | None = None) -> None:
        super().__init__(signal_name)
        self.signal_name = signal_name
        self.result = result


#: MuJoCo warnings raised while a loop was installed (the run reports them as its divergence).
MUJOCO_WARNINGS: list[str] = []


def _record_warning(message: str) -> None:
    if len(MUJOCO_WARNINGS) < 100:
        MUJOCO_WARNINGS.append(message)


@contextlib.contextmanager
def installed(callback) -> Iterator[None]:
    """Install ``callback`` as the process-global mjcb_control; always uninstall it.

    MuJoCo's warnings are recorded instead of printed meanwhile: a run reports
    them itself, in its one-line divergence message.
    """
    if mujoco.get_mjcb_control() is not None:
        raise RuntimeError("an mjcb_control callback is already installed")
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mjcb_control(callback)
    mujoco.set_mju_user_warning(_record_warning)
    try:
        yield
    finally:
        mujoco.set_mjcb_control(None)
        mujoco.set_mju_user_warning(previous)


def make_run(scenario: Scenario, *, rows: bool = True, plant: Plant | None = None, chunk: int = CHUNK,
             operator=None, slot=None):
    """The scenario's engine run (telesurg.engine.native.NativeRun or .python.PythonRun).

    Parameters
    ----------
    scenario : telesurg.scenario.Scenario
        The validated scenario.
    rows : bool, default True
        Keep the sampled rows (for a log or an output that wants them); False: summaries only.
    plant : telesurg.model.Plant, optional
        A compiled plant to reuse (default: compiled for the scenario).
    chunk : int, default CHUNK
        Physics steps per chunk, which sizes the row and event buffers.
    operator : object, optional
        A Python operator component in place of the scenario's (python engine only).
    slot : telesurg.engine.native.RunSlot, optional
        Whose MjData and buffer the run reuses (native only).

    Returns
    -------
    telesurg.engine.native.NativeRun or telesurg.engine.python.PythonRun
        The run, not yet stepped.
    """
    capacity = chunk // scenario.sample_every + 2 if rows else 0
    if scenario.simulation.engine == "native":
        from telesurg.engine.native import NativeRun

        return NativeRun(scenario, row_capacity=capacity, event_capacity=chunk + 2, plant=plant, slot=slot)
    from telesurg.engine.python import PythonRun

    return PythonRun(scenario, plant=plant, row_capacity=max(capacity, 2), operator=operator)


def callback_of(run):
    """What to install as mjcb_control for this run."""
    if run.engine == "native":
        from telesurg.engine.native import callback

        return callback()
    return run.loop


@dataclass
class RunResult:
    """One finished run (or one stopped early): what summary.json is made from.

    Parameters
    ----------
    scenario : telesurg.scenario.Scenario
        The scenario that ran.
    steps : int
        Physics steps done (``scenario.steps`` for a run that reached its end).
    wall_seconds : float
        Wall-clock time of the loop, s.
    engine : str
        "native" or "python".
    accumulators : list of float
        The run's flat metric accumulators (telesurg.metrics), then the law's ``SUMMARY_STATE``.
    channel_states : object
        The two channel directions' state blocks (telesurg.network.channel), or None for a channel
        of the user's own.
    status : str, default "ok"
        "ok", "diverged", "failed" or "interrupted".
    message : str, default ""
        The one-line reason when the status is not "ok".
    files : dict of str to str, optional
        The files the run wrote: ``{"log": ".../run.mcap", "summary": ".../summary.json"}``; empty
        without a log.
    cpu_seconds : float, default 0.0
        The process's CPU time over the loop, every thread, s (0 when not measured: a sweep's runs).
    diverged_at : float, optional
        The sim time of the divergence, s.
    operator : dict, optional
        An operator session's counts (telesurg.teleop), reported as summary.json's "operator".
    """

    scenario: Scenario
    steps: int
    wall_seconds: float
    engine: str
    accumulators: list[float]
    channel_states: object
    status: str = "ok"  # "ok" | "diverged" | "failed" | "interrupted"
    message: str = ""
    files: dict[str, str] = field(default_factory=dict)
    cpu_seconds: float = 0.0  # process CPU time over the loop, every thread
    diverged_at: float | None = None  # sim time of the divergence, s
    operator: dict | None = None  # an operator session's counts (telesurg.teleop)

    @property
    def sim_time(self) -> float:
        """The sim time the run reached: steps times the timestep.

        Returns
        -------
        float
            Simulated time, s.
        """
        return self.steps * self.scenario.simulation.timestep

    def summary(self) -> dict:
        """The run's summary.json (MODELS.md section 6), as telesurg.summary.run_summary writes it.

        Returns
        -------
        dict
            ``status``, ``message``, ``sync_error``, ``tissue``, ``energy``, ``network``,
            ``controller`` and the rest, plus ``operator`` after an operator session.
        """
        summary = run_summary(self.scenario, status=self.status, message=self.message, steps=self.steps,
                              wall_seconds=self.wall_seconds, engine=self.engine,
                              accumulators=self.accumulators, channel_states=self.channel_states,
                              files=self.files, diverged_at=self.diverged_at)
        if self.operator is not None:
            summary["operator"] = self.operator
        return summary


class Simulation:
    """One scenario stepped to its end (or divergence) on its engine, its outputs told as it goes.

    The outputs (telesurg.run_outputs) are pluggable: a log, the 3D scene, a live server, pacing, a
    person's commands, a progress bar -- or none (a sweep's summaries only). :meth:`run_loop` returns the
    :class:`RunResult`; a KeyboardInterrupt (Ctrl-C, or the CLI's SIGTERM handler) closes every output,
    then raises :class:`Interrupted` carrying the partial result.
    """

    def __init__(self, scenario: Scenario, outputs=(), *, plant: Plant | None = None, chunk: int = CHUNK,
                 overlap: bool = True, callback_installed: bool = False, operator=None, slot=None,
                 cpu_time: bool = True) -> None:
        from telesurg.run_outputs import McapLog

        self.scenario = scenario
        self.outputs = list(outputs)
        self.log = next((o for o in self.outputs if isinstance(o, McapLog)), None)
        self.chunk = chunk
        rows = self.log is not None or any(getattr(o, "wants_rows", False) for o in self.outputs)
        self.run = make_run(scenario, rows=rows, plant=plant, chunk=chunk, operator=operator, slot=slot)
        # A logged native run steps the next chunk on a worker thread (mj_step releases the GIL) while
        # this thread encodes and writes the last one: the log costs a second core, not time.
        self.overlap = overlap and self.log is not None and self.run.engine == "native" and chunk == CHUNK
        self.callback = None if callback_installed else callback_of(self.run)  # compiled before the clock
        self.context = None
        self.writer = None
        self.scene = None
        # process CPU time: two clock_gettime(CLOCK_PROCESS_CPUTIME_ID) calls, ~70 us each on a VM, and
        # meaningless when other runs step on other threads (a sweep's runs leave it at 0)
        self.cpu_time = cpu_time

    def _open(self) -> None:
        from telesurg.run_outputs import Operator

        if any(o.needs_context for o in self.outputs):
            import foxglove

            self.context = foxglove.Context()
        opened = []
        try:
            for output in self.outputs:
                output.open(self)
                opened.append(output)
            for output in self.outputs:
                if isinstance(output, Operator):
                    output.start(self)  # on the log's and the scene's channels
        except BaseException:
            for output in reversed(opened):
                output.close(self, "failed", "", 0.0)
            raise

    def _write(self, rows, events, final: bool = False) -> None:
        if not isinstance(rows, list):
            rows = rows.tolist()  # a native block: Python floats, as the python engine makes them
        for output in self.outputs:
            output.rows(rows, events, final)

    def run_loop(self) -> RunResult:
        """Open every output, step the run chunk by chunk to its end, close the outputs.

        The rows of each chunk go to every output; after the last chunk the final sample (the
        state at t = duration) is taken and logged. A logged native run steps its next chunk on a
        worker thread while this one writes the last (``overlap``).

        Returns
        -------
        RunResult
            The run, with status "ok", or "diverged" and its message (a divergence is not raised).

        Raises
        ------
        Interrupted
            On a KeyboardInterrupt (Ctrl-C, or the CLI's SIGTERM handler), once every output is
            closed; it carries the partial result.
        Exception
            Whatever failed the run (a user's component raising), once the outputs are closed.
        """
        self._open()
        scenario, run, chunk = self.scenario, self.run, self.chunk
        dt = scenario.simulation.timestep
        n = scenario.steps
        status, message = "ok", ""
        interrupted: KeyboardInterrupt | None = None
        end_t: float | None = None
        start, cpu_start = time.perf_counter(), time.process_time() if self.cpu_time else 0.0
        overlap = self.overlap
        pool = ThreadPoolExecutor(1, thread_name_prefix="telesurg-step") if overlap else None
        # The worker takes the GIL back for a moment at each chunk's end: ask for it to be handed
        # over within 0.2 ms, not CPython's 5 ms, while this thread is busy writing the log.
        switch = sys.getswitchinterval()
        if overlap:
            sys.setswitchinterval(min(switch, 0.0002))
        pending = None
        started_at = 0

        def start_chunk() -> None:
            nonlocal pending, started_at
            started_at = run.steps_done
            steps = overlapped_chunk(n - started_at, chunk) if overlap else min(chunk, n - started_at)
            if overlap:
                # Wait until the worker is in mj_step (which releases the GIL): else this thread's
                # Python, holding the GIL, keeps the chunk from starting until it is done logging.
                entered = threading.Event()

                def advance() -> None:
                    entered.set()
                    run.advance(steps)

                pending = pool.submit(advance)
                entered.wait()
            else:
                run.advance(steps)

        try:
            with contextlib.nullcontext() if self.callback is None else installed(self.callback):
                try:
                    start_chunk()
                    while True:
                        if pending is not None:
                            pending.result()
                            pending = None
                        if run.running and run.steps_done == started_at:
                            raise RuntimeError(f"the {run.engine} engine made no progress at step {started_at}")
                        rows, events = run.drain()
                        reached = run.steps_done
                        more = run.running and reached < n
                        if more and overlap:
                            start_chunk()  # steps on the worker while this thread logs
                        self._write(rows, events)
                        for output in self.outputs:
                            output.after_chunk(reached)
                        if not more:
                            break
                        if not overlap:
                            start_chunk()  # after the log: a chunk that fails must not take the last one's rows
                finally:
                    if pending is not None:  # interrupted while a chunk steps: let it finish first
                        pending.result()
                    if pool is not None:
                        pool.shutdown()
                        sys.setswitchinterval(switch)
                if run.running:
                    run.final_sample()  # the state at t = duration: logged whatever the rates
                    self._write(*run.drain(), final=True)
            diverged = run.divergence()
            if diverged is not None:
                end_t, reason = diverged
                status, message = "diverged", f"run diverged at t = {end_t:.3f} s: {reason}"
            else:
                end_t = n * dt
        except KeyboardInterrupt as exc:
            name = exc.signal_name if isinstance(exc, Interrupted) else "SIGINT"
            status, message = "interrupted", f"run interrupted by {name} at t = {run.steps_done * dt:.3f} s"
            interrupted = Interrupted(name)
        except Exception as exc:
            status, message = "failed", f"run failed at t = {run.steps_done * dt:.3f} s: {exc}"
            try:  # the rows the failing chunk made before it failed (a user's component raised)
                self._write(*run.drain())
            except Exception:  # the log is being closed anyway; the failure is what is reported
                pass
            raise
        finally:
            wall = time.perf_counter() - start
            cpu = time.process_time() - cpu_start if self.cpu_time else 0.0
            closing_t = run.steps_done * dt if end_t is None else end_t
            for output in reversed(self.outputs):
                output.close(self, status, message, closing_t)
            close = getattr(run, "close", None)
            if close is not None:
                close()
            result = self._result(wall, cpu, status, message, end_t)
            if self.log is not None:
                self.log.write_summary(result.summary())
        if interrupted is not None:
            interrupted.result = result
            raise interrupted
        return result

    def _result(self, wall: float, cpu: float, status: str, message: str, end_t: float | None) -> RunResult:
        from telesurg.run_outputs import Operator

        run = self.run
        operator = next((o.session.summary() for o in self.outputs if isinstance(o, Operator)), None)
        return RunResult(self.scenario, run.steps_done, wall, run.engine, run.accumulators().tolist(),
                         run.channel_states(), status, message, self.log.files if self.log is not None else {},
                         cpu, end_t if status == "diverged" else None, operator)


def simulate(
    scenario: Scenario,
    out_dir: str | Path | None = None,
    progress: bool | None = None,
    plant: Plant | None = None,
    *,
    scene: bool = True,
    live_port: int | None = None,
    realtime: float | None = None,
    notify: Callable[[str], None] | None = None,
    callback_installed: bool = False,
    overlap: bool = True,
    on_chunk: Callable[[int], None] | None = None,
    live_host: str = "127.0.0.1",
    operator=None,
    slot=None,
    signals=None,
    cpu_time: bool = True,
) -> RunResult:
    """Run a scenario to its end (or divergence); log to out_dir/run.mcap if given.

    Raises nothing for divergence: the result's status says so, and the log
    up to that point is a complete MCAP file. A KeyboardInterrupt (Ctrl-C, or
    the CLI's SIGTERM handler) also finishes the log, then raises
    :class:`Interrupted` carrying the partial result.

    Parameters
    ----------
    scenario : telesurg.scenario.Scenario
        The validated scenario to run.
    out_dir : str or pathlib.Path, optional
        Write run.mcap and summary.json into this folder (default: no file).
    progress : bool, optional
        Show a progress bar on stderr (None: when stderr is a terminal).
    plant : telesurg.model.Plant, optional
        A compiled plant for this scenario to reuse (default: compiled for it).
    scene : bool, default True
        With ``out_dir``, also log the Foxglove 3D scene and events (telesurg.foxglove_scene).
    live_port : int, optional
        Serve the log's channels over Foxglove's WebSocket protocol on ``live_host`` at this port
        (0: any free port) while the run goes on; needs ``out_dir``.
    realtime : float, optional
        Pace the run to this many sim seconds per wall second (one sample per chunk).
    notify : callable, optional
        Called with one line when the live server is up and when pacing starts.
    callback_installed : bool, default False
        The caller has installed the native callback (telesurg.batch: many runs on threads share
        it); only for the native engine.
    overlap : bool, default True
        Let a logged native run step its next chunk while it writes the last one.
    on_chunk : callable, optional
        Called with the physics steps done after each chunk (a soak test samples RSS).
    live_host : str, default "127.0.0.1"
        The address the live server listens on.
    operator : telesurg.teleop.OperatorSession, optional
        A person's commands (python engine only): its component is the run's operator, it adds
        its server options, metadata and channels, and its summary goes into summary.json as
        "operator".
    slot : telesurg.engine.native.RunSlot, optional
        The run reuses its MjData and repacks its last buffer (many short runs on one thread;
        native engine only, the result is the same).
    signals : telesurg.run_outputs.Signals, optional
        Collects /telesurg/state's fields as arrays, in memory, with or without a log (the Python
        API's telesurg.run).
    cpu_time : bool, default True
        Measure the process's CPU time over the loop (RunResult.cpu_seconds; False: 0).

    Returns
    -------
    RunResult
        The run: its status ("ok", "diverged", "failed"), steps, times and what summary.json
        reports.

    Raises
    ------
    ValueError
        ``live_port`` without ``out_dir``, or ``operator`` on the native engine.
    Interrupted
        On a KeyboardInterrupt, once the log is finished; it carries the partial result.
    """
    from telesurg.run_outputs import ChunkHook, LiveServer, McapLog, Operator, Pacing, Progress, Scene

    if live_port is not None and out_dir is None:
        raise ValueError("a live view needs a log: pass out_dir")
    if operator is not None and scenario.simulation.engine != "python":
        raise ValueError("an operator session runs on the python engine")
    outputs = []
    if out_dir is not None:
        if live_port is not None:
            outputs.append(LiveServer(live_host, live_port, notify,
                                      operator.server_options() if operator is not None else None))
        if operator is not None:
            outputs.append(Operator(operator, notify))
        outputs.append(McapLog(out_dir, operator.metadata() if operator is not None else None))
        if scene:
            outputs.append(Scene())
    if signals is not None:
        outputs.append(signals)
    outputs.append(Progress(progress))
    if realtime is not None:
        outputs.append(Pacing(realtime, notify))
    if on_chunk is not None:
        outputs.append(ChunkHook(on_chunk))
    # Paced or live runs step one sample at a time so a viewer sees every sample as it happens.
    chunk = scenario.sample_every if realtime is not None else CHUNK
    simulation = Simulation(scenario, outputs, plant=plant, chunk=chunk, overlap=overlap,
                            callback_installed=callback_installed,
                            operator=operator.component if operator is not None else None,
                            slot=slot if scenario.simulation.engine == "native" else None, cpu_time=cpu_time)
    return simulation.run_loop()
