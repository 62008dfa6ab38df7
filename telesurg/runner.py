"""Headless runs: the closed loop stepped to the end, logged to MCAP.

A run stops early, with :class:`Diverged`, when the state is non-finite,
MuJoCo raises a warning, or the state leaves these bounds (checked at every
logged sample):
"""

from __future__ import annotations

import contextlib
import json
import math
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from telesurg.loop import MAX_TORQUE, ClosedLoop, Diverged, Sample
from telesurg.mcaplog import FLUSH_INTERVAL, StateLogWriter
from telesurg.metrics import SETTLING_FRACTION, rms, settling_time
from telesurg.model import Plant, build_plant, initial_data, warning_names
from telesurg.scenario import Scenario

#: Divergence bounds on the logged state (documented in the README).
MAX_JOINT_ANGLE = 100.0  # rad, |q| of any joint
MAX_JOINT_SPEED = 1000.0  # rad/s, |q'| of any joint
MAX_THETA_HAT = 1e6  # |theta_hat| of any component

__doc__ += f"""
    |q| <= {MAX_JOINT_ANGLE:g} rad, |q'| <= {MAX_JOINT_SPEED:g} rad/s, |theta_hat| <= {MAX_THETA_HAT:g},
    and |tau| <= {MAX_TORQUE:g} N m at every step.
"""


class LiveViewError(RuntimeError):
    """The live view's server could not start; the run did not begin."""


class Interrupted(KeyboardInterrupt):
    """A run stopped by a signal (``signal_name``); its log was finished. ``result`` is the partial run."""

    def __init__(self, signal_name: str = "SIGINT", result: RunResult | None = None) -> None:
        super().__init__(signal_name)
        self.signal_name = signal_name
        self.result = result


@contextlib.contextmanager
def installed(callback: Callable[[mujoco.MjModel, mujoco.MjData], None]) -> Iterator[None]:
    """Install ``callback`` as the process-global mjcb_control; always uninstall it."""
    if mujoco.get_mjcb_control() is not None:
        raise RuntimeError("an mjcb_control callback is already installed")
    mujoco.set_mjcb_control(callback)
    try:
        yield
    finally:
        mujoco.set_mjcb_control(None)


def check_sample(s: Sample) -> str | None:
    """Why this sample is out of bounds, or None."""
    q = s.q_master + s.q_slave
    dq = s.dq_master + s.dq_slave
    theta = s.theta_hat_master + s.theta_hat_slave
    # One sum is non-finite if any term is (or if they overflow, which the
    # bounds below would flag anyway); map(abs) keeps the checks in C.
    if not math.isfinite(sum(q + dq + theta + s.operator_force + s.tissue_force)):
        return "non-finite state"
    if max(map(abs, q)) > MAX_JOINT_ANGLE:
        return f"|q| > {MAX_JOINT_ANGLE:g} rad"
    if max(map(abs, dq)) > MAX_JOINT_SPEED:
        return f"|dq| > {MAX_JOINT_SPEED:g} rad/s"
    if max(map(abs, theta)) > MAX_THETA_HAT:
        return f"|theta_hat| > {MAX_THETA_HAT:g}"
    return None


@dataclass
class RunResult:
    scenario: Scenario
    steps: int
    wall_seconds: float
    t: np.ndarray
    sync_error: np.ndarray  # (n, 2) rad
    theta_hat_master: np.ndarray  # (3,) at the last logged sample
    theta_hat_slave: np.ndarray
    status: str = "ok"  # "ok" | "diverged" | "failed" | "interrupted"
    message: str = ""
    files: dict[str, str] = field(default_factory=dict)

    @property
    def sim_time(self) -> float:
        return self.steps * self.scenario.simulation.timestep

    def summary(self) -> dict:
        e = self.sync_error
        has = e.shape[0] > 0
        return {
            "status": self.status,
            "message": self.message,
            "steps": self.steps,
            "sim_time": self.sim_time,
            "wall_seconds": self.wall_seconds,
            "real_time_factor": self.sim_time / self.wall_seconds if self.wall_seconds > 0 else None,
            "sync_error": {
                "definition": "q_master(t - forward_delay) - q_slave(t), rad, per joint",
                "rms": rms(e).tolist() if has else None,
                "final": e[-1].tolist() if has else None,
                "initial": e[0].tolist() if has else None,
                "settling_fraction": SETTLING_FRACTION,
                "settling_time": settling_time(self.t, e) if has else None,
                "settling_definition": "earliest t after which max_j |e_j(t)| <= "
                                       "settling_fraction * max_j |e_j(0)| at every logged sample",
            },
            "theta_hat": {"master": self.theta_hat_master.tolist(),
                          "slave": self.theta_hat_slave.tolist()},
            "files": self.files,
        }


def _progress(total: int, enabled: bool | None):
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="step", unit_scale=True, desc="simulating",
                dynamic_ncols=True, leave=False)


class _Pacer:
    """Holds sim time to ``rate`` sim seconds per wall second, flushing the log while it waits."""

    def __init__(self, rate: float, writer: StateLogWriter | None) -> None:
        self.rate = rate
        self.writer = writer
        self.start = time.perf_counter()

    def wait(self, t: float) -> None:
        target = self.start + t / self.rate
        while (delay := target - time.perf_counter()) > 0:
            time.sleep(min(delay, FLUSH_INTERVAL / 2))
            if self.writer is not None:
                self.writer.flush_if_due()


def _end_event(scene, status: str, message: str, t: float) -> None:
    from foxglove.messages import LogLevel

    level = {"ok": LogLevel.Info, "interrupted": LogLevel.Warning}.get(status, LogLevel.Error)
    scene.event(t, message or f"run finished at t = {t:.3f} s", level)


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
) -> RunResult:
    """Run a scenario to its end (or divergence); log to out_dir/run.mcap if given.

    Raises nothing for divergence: the result's status says so, and the log
    up to that point is a complete MCAP file. A KeyboardInterrupt (Ctrl-C, or
    the CLI's SIGTERM handler) also finishes the log, then raises
    :class:`Interrupted` carrying the partial result.

    Args:
        scene: also log the Foxglove 3D scene and events (telesurg.foxglove_scene).
        live_port: serve the log's channels over Foxglove's WebSocket protocol on
            127.0.0.1 at this port (0: any free port) while the run goes on; needs out_dir.
        realtime: pace the run to this many sim seconds per wall second.
        notify: called with one line when the live server is up and when pacing starts.
    """
    plant = plant or build_plant(scenario)
    model = plant.model
    data = initial_data(plant)
    loop = ClosedLoop.from_scenario(plant, scenario)
    dt = scenario.simulation.timestep
    writer = None
    scene_log = None
    server = None
    files: dict[str, str] = {}
    if live_port is not None and out_dir is None:
        raise ValueError("a live view needs a log: pass out_dir")
    if out_dir is not None:
        import foxglove

        context = foxglove.Context()
        if live_port is not None:
            # Bind the port before touching the output: a busy port must not
            # truncate the run.mcap of an earlier run in the same directory.
            try:
                server = foxglove.start_server(name="telesurg", host="127.0.0.1", port=live_port,
                                               context=context)
            except RuntimeError as exc:
                raise LiveViewError(f"--live: cannot serve on 127.0.0.1:{live_port} ({exc}); "
                                    "nothing was run") from None
            if notify is not None:
                notify(f"live view: ws://127.0.0.1:{server.port} (Foxglove: Open connection, "
                       "Foxglove WebSocket)")
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        try:
            writer = StateLogWriter(out / "run.mcap", scenario, plant.mjcf(), context)
        except BaseException:
            if server is not None:
                server.stop()
            raise
        files = {"log": str(out / "run.mcap"), "summary": str(out / "summary.json")}
        if scene:
            from telesurg.foxglove_scene import FoxgloveScene
            from telesurg.provenance import scenario_hash

            scene_log = FoxgloveScene(writer.context, plant, scenario,
                                      getattr(loop.tissue, "contact_changes", None))
            scene_log.announce(f"run started: {scenario.steps} steps of {dt:g} s, "
                               f"scenario sha256 {scenario_hash(scenario)[:12]}")
    n = scenario.steps
    log_every = scenario.log_every
    times: list[float] = []
    errors: list[tuple[float, float]] = []
    last: Sample | None = None
    status, message = "ok", ""
    bar = _progress(n, progress)
    warnings = memoryview(data.warning.number)  # live view of MuJoCo's warning counters
    interrupted: KeyboardInterrupt | None = None
    start = time.perf_counter()
    if realtime is not None and notify is not None:
        notify(f"pacing at {realtime:g} sim s per wall s; Ctrl-C stops the run and finishes its log")
    pacer = _Pacer(realtime, writer) if realtime is not None else None
    end_t: float | None = None

    def stepped() -> int:
        """Physics steps integrated (the final sample at t = duration is not a step)."""
        return min(loop.step_index, n)

    def handle(s: Sample, final: bool = False) -> None:
        """Check, log and collect one sample; raise Diverged when it is out of bounds."""
        reason = check_sample(s)
        if reason is None or reason != "non-finite state":
            if writer is not None:
                writer.write(s, final=final)
            if scene_log is not None and not final:
                scene_log.write(s)
            if pacer is not None:
                pacer.wait(s.t)
            if final or s.step % log_every == 0:
                times.append(s.t)
                errors.append(s.sync_error)
                nonlocal last
                last = s
        if reason is None and any(warnings):
            reason = "MuJoCo warning " + ", ".join(warning_names(data))
        if reason is not None:
            raise Diverged(s.t, reason)

    try:
        with installed(loop):
            step = loop.step
            for _ in range(n):
                step(model, data)
                s = loop.sample
                if s is None:
                    continue
                loop.sample = None
                handle(s)
                if bar is not None:
                    bar.update(loop.sample_every)
            # The state at t = duration, after the last step: logged whatever the rates.
            handle(loop.sample_final(model, data), final=True)
            end_t = n * dt
    except Diverged as exc:
        status, message, end_t = "diverged", str(exc), exc.t
    except KeyboardInterrupt as exc:
        name = exc.signal_name if isinstance(exc, Interrupted) else "SIGINT"
        status, message = "interrupted", f"run interrupted by {name} at t = {stepped() * dt:.3f} s"
        interrupted = Interrupted(name)
    except Exception as exc:
        status, message = "failed", f"run failed at t = {stepped() * dt:.3f} s: {exc}"
        raise
    finally:
        wall = time.perf_counter() - start
        if bar is not None:
            bar.close()
        if scene_log is not None:
            _end_event(scene_log, status, message, stepped() * dt if end_t is None else end_t)
            scene_log.close()
        if server is not None:
            server.stop()
        if writer is not None:
            writer.close()
        result = RunResult(
            scenario, stepped(), wall, np.asarray(times),
            np.asarray(errors, dtype=float).reshape(-1, 2),
            np.asarray(last.theta_hat_master if last else scenario.controller.theta_hat0),
            np.asarray(last.theta_hat_slave if last else scenario.controller.theta_hat0),
            status, message, files)
        if out_dir is not None:
            Path(files["summary"]).write_text(json.dumps(result.summary(), indent=2) + "\n")
    if interrupted is not None:
        interrupted.result = result
        raise interrupted
    return result
