"""Benchmark: sweep throughput on this machine, and what a run costs besides stepping.

A sweep of N paper-scenario runs (20 s each, summaries only), each with a
different coupling gain so every run is its own scenario, run with --jobs 1
and --jobs 2 (interleaved, fresh folders), then the full N at every core.
Prints the aggregate real-time factor and the jobs-2/jobs-1 ratio, and the
per-run overhead: parsing and validating a scenario, compiling its model
(cold and from the plant cache), and loading the native callback.

    python scripts/bench_sweep.py [--runs 1000] [--ratio-runs 200]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time

from telesurg.engine.native import callback
from telesurg.model import build_plant, plant_for
from telesurg.scenario import load_scenario
from telesurg.sweep import load_sweep, run_sweep


def spec(n: int) -> dict:
    return {"grid": {"controller": {"coupling_gain": [2.5 + i * 1e-3 for i in range(n)]}}}


def sweep_seconds(n: int, jobs: int | None) -> tuple[float, float]:
    """Wall time from the spec to the table (expansion and validation included), aggregate real-time factor."""
    start = time.perf_counter()
    sweep = load_sweep(data=spec(n))
    with tempfile.TemporaryDirectory() as out:
        outcome = run_sweep(sweep, f"{out}/s", jobs=jobs, progress=False)
    wall = time.perf_counter() - start
    assert outcome.ran == n and outcome.failed == 0, outcome
    return wall, n * 20.0 / wall


def per_run_overhead() -> None:
    def ms(fn, n=20):
        values = []
        for _ in range(n):
            start = time.perf_counter()
            fn()
            values.append(time.perf_counter() - start)
        return 1e3 * statistics.median(values)

    scenario = load_scenario(None, [])
    parse = ms(lambda: load_scenario(None, ["controller.coupling_gain=2.7", "channel.forward_delay=0.2"]))
    expand = ms(lambda: load_sweep(data=spec(100)), 3) / 100
    cold = ms(lambda: build_plant(scenario, nuserdata=8192))
    cached = ms(lambda: plant_for(scenario, 8192))
    load = float(subprocess.run(
        [sys.executable, "-c", "import time; from telesurg.engine import native; import telesurg.runner; "
         "t = time.perf_counter(); native.callback(); print(time.perf_counter() - t)"],
        capture_output=True, text=True, check=True).stdout)
    print("per-run overhead besides stepping (medians):")
    print(f"  parse and validate a scenario:        {parse:6.2f} ms")
    print(f"  expand one run of a sweep spec:       {expand:6.2f} ms  (hashing included)")
    print(f"  compile its MuJoCo model, cold:       {cold:6.2f} ms")
    print(f"  ... from the plant cache:             {cached:6.3f} ms  (runs sharing a model)")
    print(f"  load the native callback (once per process): {load * 1e3:.0f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--ratio-runs", type=int, default=200, help="runs in each jobs-1/jobs-2 trial")
    parser.add_argument("--trials", type=int, default=3)
    args = parser.parse_args()
    callback()
    ones, twos = [], []
    for _ in range(args.trials):
        ones.append(sweep_seconds(args.ratio_runs, 1)[0])
        twos.append(sweep_seconds(args.ratio_runs, 2)[0])
    one, two = statistics.median(ones), statistics.median(twos)
    print(f"sweep of {args.ratio_runs} paper runs x 20 s, medians of {args.trials} interleaved trials:")
    print(f"  --jobs 1: {one:.2f} s, --jobs 2: {two:.2f} s: {one / two:.2f}x   (target >= 1.8x)")
    wall, factor = sweep_seconds(args.runs, None)
    print(f"sweep of {args.runs} paper runs x 20 s (summaries only), every core, spec to table: {wall:.1f} s, "
          f"{factor:,.0f}x real time in aggregate   (target >= 600x, i.e. <= {args.runs * 20 / 600:.0f} s)")
    per_run_overhead()


if __name__ == "__main__":
    main()
