"""Many runs at once: scenarios on the native engine, stepping on native threads.

One native callback serves every run (its state is each run's own
``MjData.userdata``), and ``mj_step(m, d, nstep)`` releases the GIL, so a
thread pool steps several runs truly in parallel; each thread reuses one
MjData from run to run (telesurg.engine.native.RunSlot). Each run is the same as
running it alone: the same kernels over its own MjData, so its summary and
log are bit-identical to ``telesurg run``'s (wall times aside).

::

    from telesurg.batch import run_many
    summaries = run_many([scenario_a, scenario_b, ...], threads=2)

Python-only components (``package.module:Class``) cannot run here; a sweep
runs those in processes instead (telesurg.sweep).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from telesurg.runner import installed, simulate
from telesurg.scenario import Scenario


def default_threads() -> int:
    """How many threads a batch uses by default: the cores this process may run on (its CPU affinity)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def run_many(scenarios: Sequence[Scenario], *, threads: int | None = None,
             out_dirs: Sequence[str | Path | None] | None = None, scene: bool = False,
             on_done: Callable[[int, dict], None] | None = None) -> list[dict]:
    """Run every scenario on native threads; return their summary.json dicts, in order.

    Parameters
    ----------
    scenarios : Sequence of telesurg.scenario.Scenario
        Validated scenarios, each on the native engine.
    threads : int, optional
        How many run at once (default: every core this process may use).
    out_dirs : Sequence of str, pathlib.Path or None, optional
        Per scenario, a directory for its run.mcap and summary.json (None: no log).
    scene : bool, default False
        Also log the Foxglove 3D scene in the kept logs.
    on_done : callable, optional
        Called from a worker thread with (index, summary) as each run ends.

    Returns
    -------
    list of dict
        Each scenario's summary.json, in the order given.

    Raises
    ------
    ValueError
        A scenario is not on the native engine, or ``out_dirs`` has another length.
    """
    import threading

    from telesurg.engine.native import RunSlot, callback

    for i, s in enumerate(scenarios):
        if s.simulation.engine != "native":
            raise ValueError(f"scenario {i}: simulation.engine = {s.simulation.engine!r}; run_many runs the "
                             "native engine only")
    dirs = list(out_dirs) if out_dirs is not None else [None] * len(scenarios)
    if len(dirs) != len(scenarios):
        raise ValueError(f"{len(dirs)} out_dirs for {len(scenarios)} scenarios")
    threads = max(1, threads or default_threads())
    local = threading.local()  # each thread's RunSlot: its MjData, reused from run to run

    def one(i: int) -> dict:
        if not hasattr(local, "slot"):
            local.slot = RunSlot()
        result = simulate(scenarios[i], dirs[i], progress=False, scene=scene, callback_installed=True,
                          overlap=False, slot=local.slot, cpu_time=False)
        summary = result.summary()
        if on_done is not None:
            on_done(i, summary)
        return summary

    with installed(callback()):
        if threads == 1:
            return [one(i) for i in range(len(scenarios))]
        with ThreadPoolExecutor(threads, thread_name_prefix="telesurg-run") as pool:
            return list(pool.map(one, range(len(scenarios))))
