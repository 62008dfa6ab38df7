"""Running a sweep: every core locally (native threads, or processes for Python-only components) or Ray.

The output folder holds ``sweep.json`` (what the spec expanded to, with its
fingerprint), ``sweep.toml`` (the spec as given), the Parquet parts and tables
(telesurg.sweep.table), and ``runs/<key>/`` for kept logs. Re-running the same
spec into the same folder skips every finished run; a different spec is refused.

Native runs go to threads that each take the next run when free, each thread
keeping one MjData and repacking only what differs between its runs
(telesurg.engine.native.RunSlot); short native runs (SHORT_RUN_STEPS), whose
Python would hold the GIL as long as they step, go to forked processes instead.
Runs with Python components go to processes, and to Ray, in batches, the sweep
itself sent once per worker.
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
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from telesurg.config import shown
from telesurg.outputs import LOCK_NAME, check_output_dir, make_output_dir, output_lock, short_text, write_text_atomic
from telesurg.sweep.spec import Sweep, SweepError
from telesurg.sweep.table import CSV, PARQUET, ResultStore, summary_row, write_tables

SWEEP_JSON = "sweep.json"
SPEC_COPY = "sweep.toml"
RUNS = "runs"


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` did: the runs made now, skipped and failed, and the tables written.

    Parameters
    ----------
    out_dir : pathlib.Path
        The sweep's results folder.
    total : int
        The sweep's runs.
    skipped : int
        Runs already in the folder's journal, not run again.
    ran : int, default 0
        Runs made now.
    failed : int, default 0
        Runs made now whose status is not "ok".
    failed_in_all : int, default 0
        Runs of the whole table whose status is not "ok", earlier ones included.
    wall_seconds : float, default 0.0
        Wall-clock time of this invocation, s.
    sim_seconds : float, default 0.0
        Simulated time of the runs made now, s.
    tables : tuple of pathlib.Path, optional
        The results tables written (results.parquet, results.csv).
    interrupted : BaseException, optional
        The KeyboardInterrupt that stopped the sweep, when one did.
    """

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
        """Simulated seconds per wall second over the runs made now (0 before any wall time).

        Returns
        -------
        float
            ``sim_seconds / wall_seconds``, dimensionless.
        """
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
    elif out.is_dir() and any(p.name != LOCK_NAME for p in out.iterdir()):  # its owner's lock file aside
        raise SweepError(f"--out {out}: exists and is not a sweep's folder; give a new or empty one")
    make_output_dir(out)
    write_text_atomic(described, json.dumps(sweep.describe(), indent=2) + "\n")
    if spec_text is not None:
        write_text_atomic(out / SPEC_COPY, spec_text)
    return out


def log_dir(out: Path, key: str) -> Path:
    """Where a run's kept log goes: runs/ and the first 16 hex digits of its key."""
    return out / RUNS / key[:16]


# -- the work done for runs, wherever they run ----------------------------------------------------

def _simulate(scenario, log: Path | None, callback_installed: bool, slot=None) -> dict:
    from telesurg.runner import simulate

    result = simulate(scenario, log, progress=False, scene=log is not None,
                      callback_installed=callback_installed, overlap=False, slot=slot, cpu_time=False)
    return result.summary()


def run_indices(sweep: Sweep, indices: list[int], logs: list[str | None], callback_installed: bool,
                slot=None, done: Callable[[int, dict], None] | None = None) -> list[dict]:
    """Runs of the sweep one after another on this thread (their scenarios built here, already validated).

    With ``slot`` (telesurg.engine.native.RunSlot) native runs reuse one MjData and repack only
    what differs from the run before.
    """
    out = []
    for i, log in zip(indices, logs):
        scenario = sweep.scenario(i, check=False)
        native = callback_installed and scenario.simulation.engine == "native"
        summary = _simulate(scenario, Path(log) if log else None, native, slot if native else None)
        if done is not None:
            done(i, summary)
        else:
            out.append(summary)
    return out


_WORKER: dict = {}  # in a worker process: the sweep it runs, and (native) its RunSlot


def _process_init(sweep: Sweep, native: bool = False) -> None:
    """A worker process's start: the sweep, sent once; a native worker installs the callback for good.

    SIGINT is ignored here: Ctrl-C reaches the whole process group, and the sweep's own process
    decides what stops (the batches in flight finish).
    """
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _WORKER["sweep"] = sweep
    if native:
        import mujoco

        from telesurg.engine.native import RunSlot, callback
        from telesurg.runner import _record_warning

        if mujoco.get_mjcb_control() is None:
            mujoco.set_mjcb_control(callback())
            mujoco.set_mju_user_warning(_record_warning)
        _WORKER["slot"] = RunSlot()


def _process_batch(indices: list[int], logs: list[str | None]) -> list[dict]:
    """In a worker process: a batch of runs of the sweep it was started with."""
    slot = _WORKER.get("slot")
    return run_indices(_WORKER["sweep"], indices, logs, slot is not None, slot)


def _ray_batch(sweep: Sweep, indices: list[int], logs: list[str | None]) -> list[dict]:
    """In a Ray worker: a batch of runs, one after another (each worker is one core)."""
    from telesurg.engine.native import RunSlot, callback
    from telesurg.runner import installed

    if _native(sweep):
        with installed(callback()):
            return run_indices(sweep, indices, logs, True, RunSlot())
    return run_indices(sweep, indices, logs, False)


def ray_batch_workers() -> list[int]:
    """PIDs of this machine's Ray worker processes running a batch of a sweep (their process title is
    ray::_ray_batch, after :func:`_ray_batch`); Linux's /proc, else none. For killing one mid-sweep
    (scripts/ray_at_scale.py, the tests)."""
    found = []
    proc = Path("/proc")
    for entry in proc.iterdir() if proc.is_dir() else ():
        if entry.name.isdigit():
            try:
                if b"ray::_ray_batch" in (entry / "cmdline").read_bytes():
                    found.append(int(entry.name))
            except OSError:
                continue
    return found


# -- backends --------------------------------------------------------------------------------------

def _native(sweep: Sweep) -> bool:
    """Every run is on the native engine with built-in components: no axis changes the engine or names a
    component of the user's (``package.module:Class``)."""
    from telesurg.scenario import is_import_path

    base = sweep.base_scenario
    if base.simulation.engine != "native" or base.python_components():
        return False
    for axis in sweep.axes:
        if "simulation.engine" in axis.keys:
            return False
        settings = axis.values if axis.cases is None else [v for case in axis.cases.values() for v in case.values()]
        if any(isinstance(v, str) and is_import_path(v) for v in settings):
            return False
    return True


def _run_threads(sweep: Sweep, todo: list[int], logs: list[str | None], jobs: int, done) -> None:
    """Native runs on ``jobs`` threads, each taking the next run when it is free, on its own RunSlot.

    mj_step releases the GIL, so the threads step in parallel; a KeyboardInterrupt in this
    thread lets each finish its run in flight and start no other.
    """
    from telesurg.engine.native import RunSlot, callback
    from telesurg.runner import installed

    work = iter(list(zip(todo, logs)))
    lock, stop = threading.Lock(), threading.Event()
    failures: list[BaseException] = []

    def worker() -> None:
        slot = RunSlot()
        try:
            while not stop.is_set():
                with lock:
                    item = next(work, None)
                if item is None:
                    return
                run_indices(sweep, [item[0]], [item[1]], True, slot, done)
        except BaseException as exc:  # noqa: BLE001 - handed to the main thread, which raises it
            failures.append(exc)
            stop.set()

    with installed(callback()):
        threads = [threading.Thread(target=worker, name=f"telesurg-sweep-{k}", daemon=True) for k in range(jobs)]
        for t in threads:
            t.start()
        try:
            for t in threads:
                while t.is_alive():
                    t.join(0.25)
        finally:
            stop.set()
            for t in threads:
                t.join()
    if failures:
        raise failures[0]


def _run_processes(sweep: Sweep, todo: list[int], logs: list[str | None], jobs: int, done,
                   native: bool = False) -> None:
    """Runs in ``jobs`` worker processes, in batches; native ones forked from this process, so each
    starts with its imports and the loaded callback (and steps on its own RunSlot)."""
    import multiprocessing

    context = multiprocessing.get_context("fork") if native else None
    if native:
        from telesurg.engine.native import callback

        callback()  # loaded once, here: every forked worker has it
    batches = _batches(todo, logs, jobs)
    with ProcessPoolExecutor(jobs, mp_context=context, initializer=_process_init, initargs=(sweep, native)) as pool:
        futures = {pool.submit(_process_batch, b, lg): b for b, lg in batches}
        _collect(futures, done, pool)


#: Native runs of at most this many steps go to forked processes rather than threads when there are
#: several jobs: a short run's Python (building, repacking, summarising: ~0.5 ms) holds the GIL for
#: as long as it steps, so threads would take turns; processes each have their own.
SHORT_RUN_STEPS = 2000


def _forks() -> bool:
    import multiprocessing

    return "fork" in multiprocessing.get_all_start_methods()


def _batches(todo: list[int], logs: list[str | None], workers: int, largest: int = 256):
    """Runs in batches for workers that each pay a fixed cost per batch (a process call, a Ray task)."""
    size = max(1, min(largest, len(todo) // (4 * max(1, workers)) or 1))
    return [(todo[k:k + size], logs[k:k + size]) for k in range(0, len(todo), size)]


def _collect(futures: dict[Future, list[int]], done, pool) -> None:
    pending = set(futures)
    try:
        while pending:
            finished, pending = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
            for f in finished:
                for i, summary in zip(futures.pop(f), f.result()):
                    done(i, summary)  # popped: a finished batch's summaries live in the store, not here too
    except BaseException:
        for f in pending:
            f.cancel()
        # The batches in flight finish and are kept; nothing new starts.
        for f in pending:
            if not f.cancelled():
                try:
                    for i, summary in zip(futures[f], f.result()):
                        done(i, summary)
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


def _run_ray(sweep: Sweep, todo: list[int], logs: list[str | None], done) -> None:
    import ray

    remote = ray.remote(_ray_batch)
    cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
    shared = ray.put(sweep)  # once, not once per task
    tasks = {remote.remote(shared, batch, batch_logs): batch for batch, batch_logs in _batches(todo, logs, cpus)}
    pending = list(tasks)
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1, timeout=0.25)
            for ref in ready:
                for i, summary in zip(tasks.pop(ref), ray.get(ref)):
                    done(i, summary)
    except BaseException:
        for ref in pending:
            ray.cancel(ref)
        raise


# -- the sweep ----------------------------------------------------------------------------------

def run_sweep(sweep: Sweep, out_dir: str | Path, *, jobs: int | None = None, ray: str | None | bool = False,
              progress: bool | None = None, spec_text: str | None = None) -> SweepOutcome:
    """Run every run of the sweep not yet in its folder's parts; write the tables.

    A KeyboardInterrupt (SIGINT, or the CLI's SIGTERM handler) lets the runs in flight finish,
    writes the tables of every finished run, and is re-raised; ``outcome.interrupted`` is set.

    Parameters
    ----------
    sweep : telesurg.sweep.spec.Sweep
        The expanded sweep.
    out_dir : str or pathlib.Path
        Its results folder: new, empty, or one this very spec wrote (resumed).
    jobs : int, optional
        Runs at once on local cores (default: every core this process may use).
    ray : bool, str or None, default False
        False for local cores; None or "" for a local Ray instance; an address for a cluster.
    progress : bool, optional
        A bar over the runs on stderr (None: when stderr is a terminal).
    spec_text : str, optional
        The spec as given, copied into the folder as sweep.toml.

    Returns
    -------
    SweepOutcome
        The runs made, skipped and failed, and the tables written.

    Raises
    ------
    SweepError
        ``out_dir`` holds another sweep's results or other files.
    telesurg.outputs.LockError
        Another process is writing ``out_dir`` (its worker processes and threads never take the lock).
    """
    if ray is not False:
        connect_ray(ray or None)  # before anything is written, the folder and its lock file included
    with output_lock(out_dir):  # one owner per folder; re-entrant for the CLI, which holds it already
        return _run_sweep(sweep, out_dir, jobs=jobs, ray=ray, progress=progress, spec_text=spec_text)


def _run_sweep(sweep: Sweep, out_dir: str | Path, *, jobs: int | None, ray: str | None | bool,
               progress: bool | None, spec_text: str | None) -> SweepOutcome:
    from telesurg.batch import default_threads

    out = prepare_output(sweep, out_dir, spec_text)
    store = ResultStore(out)
    keys = sweep.keys
    finished = np.zeros(sweep.total, dtype=bool)  # by place: the folder holds this very spec (its fingerprint)
    finished[store.finished_indices()] = True
    todo = np.flatnonzero(~finished).tolist()
    outcome = SweepOutcome(out, sweep.total, sweep.total - len(todo))
    jobs = max(1, jobs or default_threads())
    logs = [str(log_dir(out, keys[i])) if sweep.logs == "all" else None for i in todo]
    bar = _progress(len(todo), progress)
    start = time.perf_counter()
    counts = threading.Lock()

    def done(i: int, summary: dict) -> None:
        store.add(summary_row(i, keys[i], summary))
        with counts:
            outcome.ran += 1
            outcome.failed += summary["status"] != "ok"
            outcome.sim_seconds += summary["sim_time"]
        if bar is not None:
            bar.update(1)

    try:
        if todo:
            if ray is not False:
                _run_ray(sweep, todo, logs, done)
            elif _native(sweep) and jobs > 1 and len(todo) > 4 * jobs and \
                    sweep.base_scenario.steps <= SHORT_RUN_STEPS and _forks():
                _run_processes(sweep, todo, logs, jobs, done, native=True)
            elif _native(sweep):
                _run_threads(sweep, todo, logs, jobs, done)
            else:
                _run_processes(sweep, todo, logs, jobs, done)
        if sweep.logs == "failed":
            store.flush()
            failed = [i for i, status in store.statuses()
                      if status != "ok" and not (log_dir(out, keys[i]) / "run.mcap").is_file()]
            for i in failed:  # deterministic: the re-run is the run, now with its log
                _simulate(sweep.scenario(i, check=False), log_dir(out, keys[i]), False)
    except KeyboardInterrupt as exc:
        outcome.interrupted = exc
    finally:
        outcome.wall_seconds = time.perf_counter() - start
        if bar is not None:
            bar.close()
        store.flush()
        written = write_tables(out, store, sweep.columns())
        if written is not None:
            outcome.tables = (out / PARQUET, out / CSV)
            outcome.failed_in_all = written[1]
    if outcome.interrupted is not None:
        raise outcome.interrupted
    return outcome


def sweep_table(spec, out: str | Path | None = None, *, jobs: int | None = None, progress: bool = False,
                max_runs: int | None = None):
    """A spec (a file, a shipped name, or its TOML data as a dict) run into ``out`` (default: a temporary
    folder, removed once read); its results table (telesurg.api.sweep, and ``telesurg.sweep(...)``)."""
    import tempfile
    from collections.abc import Mapping

    from telesurg.sweep.spec import DEFAULT_MAX_RUNS, load_sweep, spec_path
    from telesurg.sweep.table import read_table

    limit = max_runs or DEFAULT_MAX_RUNS
    loaded = load_sweep(data=spec, max_runs=limit) if isinstance(spec, Mapping) else \
        load_sweep(spec_path(str(spec)), max_runs=limit)
    if out is not None:
        run_sweep(loaded, out, jobs=jobs, progress=progress)
        return read_table(Path(out))
    with tempfile.TemporaryDirectory(prefix="telesurg-sweep-") as folder:
        run_sweep(loaded, Path(folder) / "sweep", jobs=jobs, progress=progress)
        return read_table(Path(folder) / "sweep")


def _progress(total: int, enabled: bool | None):
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled or not total:
        return None
    from tqdm import tqdm

    # tqdm's bar: done/total, elapsed<remaining (the ETA) and runs/s
    return tqdm(total=total, unit="run", desc="sweeping", dynamic_ncols=True, leave=False, smoothing=0.1)
