"""Running a sweep: every core locally (native threads, or processes for Python-only components) or Ray.

The output folder holds ``sweep.json`` (what the spec expanded to, with its
fingerprint), ``sweep.toml`` (the spec as given), the journal and tables
(telesurg.sweep.table), and ``runs/<key>/`` for kept logs. Re-running the same
spec into the same folder skips every finished run; a different spec is refused.
Kept logs of failed runs are made by running them again with logging once
the sweep is through (runs are deterministic, so the re-run is the run).
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import socket
import sys
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

from telesurg.config import shown
from telesurg.outputs import check_output_dir, make_output_dir, short_text, write_text_atomic
from telesurg.scenario import scenario_from_dict
from telesurg.sweep.spec import Run, Sweep, SweepError
from telesurg.sweep.table import Journal, make_row, write_tables

SWEEP_JSON = "sweep.json"
SPEC_COPY = "sweep.toml"
RUNS = "runs"


@dataclass
class SweepOutcome:
    out_dir: Path
    total: int
    skipped: int  # already in the journal
    ran: int = 0
    failed: int = 0  # status other than ok, of the runs made now
    failed_in_all: int = 0  # ... of every run in the table, earlier ones included
    wall_seconds: float = 0.0
    sim_seconds: float = 0.0  # simulated time of the runs made now
    tables: tuple[Path, ...] = ()
    interrupted: BaseException | None = field(default=None, repr=False)

    @property
    def real_time_factor(self) -> float:
        return self.sim_seconds / self.wall_seconds if self.wall_seconds > 0 else 0.0


def prepare_output(sweep: Sweep, out_dir: str | Path, spec_text: str | None = None) -> Path:
    """Check (and create) the folder; refuse one that holds another sweep or other files."""
    out = check_output_dir(out_dir)
    described = out / SWEEP_JSON
    if described.is_file():
        try:
            theirs = json.loads(described.read_text())["fingerprint"]
        except (OSError, ValueError, KeyError, TypeError):
            theirs = None
        if theirs != sweep.fingerprint:
            raise SweepError(f"--out {out}: holds the results of another sweep spec; give a new --out "
                             "(or the spec that made it, to resume)")
    elif out.is_dir() and any(out.iterdir()):
        raise SweepError(f"--out {out}: exists and is not a sweep's folder; give a new or empty one")
    make_output_dir(out)
    write_text_atomic(described, json.dumps(sweep.describe(), indent=2) + "\n")
    if spec_text is not None:
        write_text_atomic(out / SPEC_COPY, spec_text)
    return out


def log_dir(out: Path, run: Run) -> Path:
    return out / RUNS / run.key[:16]


# -- the work done for one run, wherever it runs --------------------------------------------------

def _simulate(scenario, log: Path | None, callback_installed: bool) -> dict:
    from telesurg.runner import simulate

    result = simulate(scenario, log, progress=False, scene=log is not None,
                      callback_installed=callback_installed, overlap=False)
    return result.summary()


def _process_run(scenario_json: str, log: str | None) -> dict:
    """In a worker process: one run from its resolved scenario (Python-only components)."""
    return _simulate(scenario_from_dict(json.loads(scenario_json)), Path(log) if log else None, False)


def _ray_batch(scenario_jsons: list[str], logs: list[str | None]) -> list[dict]:
    """In a Ray worker: runs on the native engine, one after another (each worker is one core)."""
    from telesurg.engine.native import callback
    from telesurg.runner import installed

    scenarios = [scenario_from_dict(json.loads(s)) for s in scenario_jsons]
    if all(s.simulation.engine == "native" for s in scenarios):
        with installed(callback()):
            return [_simulate(s, Path(log) if log else None, True) for s, log in zip(scenarios, logs)]
    return [_simulate(s, Path(log) if log else None, False) for s, log in zip(scenarios, logs)]


# -- backends --------------------------------------------------------------------------------------

def _run_local(todo: list[Run], logs: list[Path | None], jobs: int, done: Callable[[Run, dict], None]) -> None:
    native = all(r.scenario.simulation.engine == "native" for r in todo)
    if native:
        from telesurg.engine.native import callback
        from telesurg.runner import installed

        with installed(callback()), ThreadPoolExecutor(jobs, thread_name_prefix="telesurg-sweep") as pool:
            futures = {pool.submit(_simulate, r.scenario, log, True): r for r, log in zip(todo, logs)}
            _collect(futures, done, pool)
    else:
        with ProcessPoolExecutor(jobs) as pool:
            futures = {pool.submit(_process_run, r.scenario.to_json(), str(log) if log else None): r
                       for r, log in zip(todo, logs)}
            _collect(futures, done, pool)


def _collect(futures: dict[Future, Run], done, pool) -> None:
    pending = set(futures)
    try:
        while pending:
            finished, pending = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
            for f in finished:
                done(futures[f], f.result())
    except BaseException:
        for f in pending:
            f.cancel()
        # The runs in flight finish (a thread cannot be stopped) and are kept; nothing new starts.
        for f in pending:
            if not f.cancelled():
                try:
                    done(futures[f], f.result())
                except Exception:
                    pass
        raise


def connect_ray(address: str | None, timeout: float = 5.0) -> None:
    """Connect to Ray before anything is written; SweepError (exit 2) when it cannot run the sweep.

    ``address``: None or "" for a local instance (or the cluster RAY_ADDRESS names), "auto", "local",
    ``host:port`` or ``ray://host:port``. ray.init itself retries an address where nothing answers for
    minutes, so an explicit one is probed first.
    """
    if importlib.util.find_spec("ray") is None:
        raise SweepError("--ray needs Ray: pip install \".[ray]\" in a clone, or \"telesurg[ray]\"")
    given = address or os.environ.get("RAY_ADDRESS", "")
    label = f"--ray {shown(address)}" if address else f"--ray (RAY_ADDRESS={shown(given)})"
    if given and given not in ("auto", "local"):
        where = re.sub(r"^ray://", "", given, flags=re.IGNORECASE)
        host, _, port = where.rpartition(":")
        if not host or not port.isdigit() or not 0 < int(port) < 65536:
            raise SweepError(f"{label}: expected HOST:PORT, ray://HOST:PORT, auto or local (no address: a "
                             "local Ray instance)")
        try:
            socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
        except OSError as exc:
            reason = exc.strerror or type(exc).__name__
            raise SweepError(f"{label}: no Ray cluster answers at {host}:{port} ({reason}); start one with "
                             "`ray start --head`, or give --ray alone for a local instance") from None
    import ray

    if ray.is_initialized():
        return
    try:
        ray.init(address=address or None, include_dashboard=False, log_to_driver=False,
                 ignore_reinit_error=True, runtime_env={"env_vars": {"PYTHONPATH": os.pathsep.join(sys.path)}}
                 if not address else None)
    except (ConnectionError, RuntimeError, ValueError) as exc:  # e.g. "auto" with no cluster running
        raise SweepError(f"{label}: cannot connect ({type(exc).__name__}: {short_text(str(exc), 200)})") from None


def _run_ray(todo: list[Run], logs: list[Path | None], done) -> None:
    import ray

    remote = ray.remote(_ray_batch)
    cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
    size = max(1, min(32, len(todo) // (4 * cpus) or 1))
    tasks = {}
    for i in range(0, len(todo), size):
        batch = todo[i:i + size]
        ref = remote.remote([r.scenario.to_json() for r in batch], [str(x) if x else None for x in logs[i:i + size]])
        tasks[ref] = batch
    pending = list(tasks)
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1, timeout=0.25)
            for ref in ready:
                for run, summary in zip(tasks[ref], ray.get(ref)):
                    done(run, summary)
    except BaseException:
        for ref in pending:
            ray.cancel(ref)
        raise


# -- the sweep ----------------------------------------------------------------------------------

def run_sweep(sweep: Sweep, out_dir: str | Path, *, jobs: int | None = None, ray: str | None | bool = False,
              progress: bool | None = None, spec_text: str | None = None) -> SweepOutcome:
    """Run every run of the sweep not yet in its folder's journal; write the tables.

    Args:
        ray: False for local cores; None or "" for a local Ray instance; an address for a cluster.

    A KeyboardInterrupt (SIGINT, or the CLI's SIGTERM handler) lets the runs in flight finish,
    writes the tables of every finished run, and is re-raised; ``outcome.interrupted`` is set.
    """
    from telesurg.batch import default_threads

    if ray is not False:
        connect_ray(ray or None)
    out = prepare_output(sweep, out_dir, spec_text)
    journal = Journal(out)
    finished = journal.read()
    unique: dict[str, Run] = {}
    for run in sweep.runs:
        unique.setdefault(run.key, run)
    todo = [r for r in unique.values() if r.key not in finished]
    outcome = SweepOutcome(out, len(unique), len(unique) - len(todo))
    jobs = max(1, jobs or default_threads())
    logs = [log_dir(out, r) if sweep.logs == "all" else None for r in todo]
    bar = _progress(len(todo), progress)
    start = time.perf_counter()

    def done(run: Run, summary: dict) -> None:
        journal.append(make_row(run.key, run.values, run.seed, summary))
        outcome.ran += 1
        outcome.failed += summary["status"] != "ok"
        outcome.sim_seconds += summary["sim_time"]
        if bar is not None:
            bar.update(1)

    try:
        if todo:
            if ray is not False:
                _run_ray(todo, logs, done)
            else:
                _run_local(todo, logs, jobs, done)
        if sweep.logs == "failed":
            rows = journal.read()
            failed = [r for r in unique.values() if rows.get(r.key, {}).get("status", "ok") != "ok"
                      and not (log_dir(out, r) / "run.mcap").is_file()]
            for r in failed:  # deterministic: the re-run is the run, now with its log
                _simulate(r.scenario, log_dir(out, r), False)
    except KeyboardInterrupt as exc:
        outcome.interrupted = exc
    finally:
        outcome.wall_seconds = time.perf_counter() - start
        if bar is not None:
            bar.close()
        journal.close()
        rows = journal.read()
        ordered = [rows[r.key] for r in unique.values() if r.key in rows]
        outcome.failed_in_all = sum(row["status"] != "ok" for row in ordered)
        if ordered:
            outcome.tables = write_tables(out, ordered)
    if outcome.interrupted is not None:
        raise outcome.interrupted
    return outcome


def _progress(total: int, enabled: bool | None):
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled or not total:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc="sweeping", dynamic_ncols=True, leave=False)
