"""Benchmark: sweeps at stability-map scale, measured in one run on this machine (issue: sweeps at scale).

Every figure is a whole command as a new user runs it (``python -m telesurg sweep SPEC --out DIR``,
a fresh folder each time), unless it says in-process. Paired figures are measured interleaved
(A, B, A, B, ...), and medians are printed, since these machines are noisy.

    python scripts/bench_sweep.py            # everything (about 6 minutes on 2 cores)
    python scripts/bench_sweep.py --quick    # smaller counts, the same rows
    python scripts/bench_sweep.py --baseline /tmp/old   # also an older checkout's telesurg, interleaved

Rows:
  1. 5,000 runs of 0.05 s, --jobs 2, --no-report: wall                       (target <= 5 s)
  2. 160 runs of 5 s with the figure, --jobs 2: aggregate real-time factor  (target >= 600x)
  3. the same, --jobs 2 against --jobs 1                                     (target >= 1.8x)
  4. per-run overhead: an in-process sweep's time per run, less its stepping (target <= 0.5 ms)
  5. 100,000 runs of 0.02 s: finishes; peak RSS; its heat map's draw time   (targets < 600 MB, < 1 s)
  6. 1,000 runs of 20 s, every core: aggregate real-time factor              (target >= 744x)
and where a short run's time goes (per run, in-process, one thread).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from telesurg.provenance import machine_line


def write_spec(folder: Path, name: str, text: str) -> Path:
    path = folder / f"{name}.toml"
    path.write_text(text)
    return path


def random_spec(n: int, duration: float) -> str:
    return (f"[set]\nsimulation.duration = {duration}\n[random]\nn = {n}\nseed = 0\n"
            "controller.coupling_gain = { uniform = [1.0, 10.0] }\ncontroller.leakage = { uniform = [0.0, 0.5] }\n")


def map_spec(side: int, duration: float) -> str:
    """A side x side grid of pd over the round-trip delay and its stiffness (a stability map)."""
    delays = [round(0.4 * i / (side - 1), 3) for i in range(side)]
    gains = [round(10.0 * 100 ** (i / (side - 1)), 6) for i in range(side)]
    return (f"[set]\nsimulation.duration = {duration}\ncontroller.law = \"pd\"\n[grid]\n"
            f"delay = {{ keys = [\"channel.forward_delay\", \"channel.backward_delay\"], values = {delays} }}\n"
            f"controller.pd.stiffness = {gains}\n")


BASELINE: list[str] = []  # --baseline: an older checkout whose telesurg the same commands also run


def command(spec: Path, out: Path, *extra: str, baseline: bool = False) -> tuple[float, int, str]:
    """(wall seconds, peak RSS in kB of the child, stdout) of one whole sweep command (``baseline``: the
    older checkout's, first on PYTHONPATH)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    env = {**os.environ, "PYTHONPATH": BASELINE[0]} if baseline else None
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "telesurg", "sweep", str(spec), "--out", str(out), *extra],
                          capture_output=True, text=True, env=env)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"sweep failed ({proc.returncode}): {proc.stderr.strip()[-400:]}")
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return wall, max(peak, before), proc.stdout


def rss_of(spec: Path, out: Path, *extra: str) -> tuple[float, float, float]:
    """(wall s, peak RSS MB of the sweep's process, of its largest worker process) of a sweep command, each
    measured by the process itself (a forked worker shares its parent's pages until it writes them)."""
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", _RSS_CHILD, str(spec), str(out), *extra], capture_output=True,
                          text=True)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"sweep failed: {proc.stderr.strip()[-400:]}")
    found = json.loads(proc.stdout.strip().splitlines()[-1])
    return wall, found["peak_mb"], found["worker_mb"]


# A sweep in a fresh process that reports its own peak RSS (ru_maxrss of itself, in kB on Linux).
_RSS_CHILD = """
import json, resource, sys
from telesurg.cli import main
sys.argv = ["telesurg", "sweep", sys.argv[1], "--out", sys.argv[2], *sys.argv[3:]]
status = 0
try:
    status = main() or 0
except SystemExit as exc:
    status = exc.code or 0
own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
workers = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
print(json.dumps({"peak_mb": own, "worker_mb": workers, "status": status}))
"""


def _runs_wall(stdout: str) -> float:
    """The sweep's own time for its runs, from its closing line ("N runs in X s (...)")."""
    first = stdout.strip().splitlines()[0]
    return float(first.split(" runs in ")[1].split(" s ")[0])


def medians(pairs: list[tuple[float, ...]]) -> tuple[float, ...]:
    return tuple(statistics.median(p[i] for p in pairs) for i in range(len(pairs[0])))


def short_run_profile(n: int) -> None:
    """Where one short run's time goes, in-process on one thread (RunSlot reused, as a sweep's thread does)."""
    import mujoco

    from telesurg.engine.components import pack
    from telesurg.engine.native import RunSlot, callback
    from telesurg.runner import installed
    from telesurg.sweep import load_sweep
    from telesurg.sweep.run import run_indices
    from telesurg.sweep.table import summary_row

    with tempfile.TemporaryDirectory() as folder:
        sweep = load_sweep(write_spec(Path(folder), "short", random_spec(n, 0.05)))
    callback()
    slot = RunSlot()
    timings: dict[str, list[float]] = {k: [] for k in ("validate", "build", "pack", "prepare", "step", "row")}
    with installed(callback()):
        run_indices(sweep, list(range(min(50, n))), [None] * min(50, n), True, slot)  # warm
        start = time.perf_counter()
        run_indices(sweep, list(range(n)), [None] * n, True, slot,
                    lambda i, s: summary_row(i, sweep.keys[i], s))
        whole = (time.perf_counter() - start) / n
        for i in range(n):
            t0 = time.perf_counter()
            sweep.scenario(i)
            t1 = time.perf_counter()
            scenario = sweep.scenario(i, check=False)
            t2 = time.perf_counter()
            packs = pack(scenario, memo=slot.memo)
            t3 = time.perf_counter()
            plant, data, buffer = slot.prepare(scenario, packs, 0, 2002)
            data.userdata[:] = buffer.image
            t4 = time.perf_counter()
            mujoco.mj_step(plant.model, data, scenario.steps)
            t5 = time.perf_counter()
            for key, value in zip(timings, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)):
                timings[key].append(value)
        summary = None
        for i in range(min(n, 500)):
            from telesurg.runner import simulate

            summary = simulate(sweep.scenario(i, check=False), None, progress=False, scene=False,
                               callback_installed=True, overlap=False, slot=slot).summary()
            t0 = time.perf_counter()
            summary_row(i, sweep.keys[i], summary)
            timings["row"].append(time.perf_counter() - t0)
    ms = {k: 1e3 * statistics.median(v) for k, v in timings.items()}
    step = ms["step"]
    print(f"  4. per-run overhead (in-process, one thread, {n} runs of 0.05 s): {whole * 1e3:.3f} ms a run, of "
          f"which stepping {step:.3f} ms: overhead {whole * 1e3 - step:.3f} ms   (target <= 0.5 ms)")
    print("     where a short run's time goes (medians, ms): "
          + ", ".join(f"{k} {v:.3f}" for k, v in ms.items())
          + f"; the rest (the run loop, its summary) {whole * 1e3 - sum(ms.values()):.3f}")


def draw_seconds(folder: Path) -> tuple[float, float]:
    """(seconds to draw the sweep's figures in-process once matplotlib is imported, whole sweep-report command)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401

    from telesurg.sweep.report import draw

    draw(folder)  # warm: fonts
    start = time.perf_counter()
    draw(folder)
    inside = time.perf_counter() - start
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "telesurg", "sweep-report", str(folder)], check=True, capture_output=True)
    return inside, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller counts (rows 5 and 6 scaled down)")
    parser.add_argument("--trials", type=int, default=3)
    parser.add_argument("--baseline", metavar="CHECKOUT", help="an older checkout: rows 1, 2 and 6 also run its "
                        "telesurg, interleaved, and print the ratio (git worktree add /tmp/old REV)")
    args = parser.parse_args()
    if args.baseline:
        BASELINE.append(str(Path(args.baseline).resolve()))
    big, long_runs = (20_000, 200) if args.quick else (100_000, 1_000)
    side = int(round(big ** 0.5))
    print(machine_line())
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        short = write_spec(folder, "short", random_spec(5000, 0.05))
        five = write_spec(folder, "five", random_spec(160, 5.0))
        trials_short, trials_five = [], []
        base = bool(BASELINE)
        for k in range(args.trials):
            s_new = command(short, folder / f"s{k}", "--jobs", "2", "--no-report")
            s_old = command(short, folder / f"so{k}", "--jobs", "2", "--no-report", baseline=True) if base else None
            one = command(five, folder / f"a{k}", "--jobs", "1")
            two = command(five, folder / f"b{k}", "--jobs", "2")
            two_old = command(five, folder / f"bo{k}", "--jobs", "2", baseline=True) if base else None
            trials_short.append((s_new[0], _runs_wall(s_new[2]), s_old[0] if base else 0.0))
            trials_five.append((one[0], two[0], _runs_wall(one[2]), _runs_wall(two[2]), two_old[0] if base else 0.0))
        short_wall, short_runs, short_old = medians(trials_short)
        one, two, one_runs, two_runs, two_old = medians(trials_five)
        print(f"  1. 5,000 runs of 0.05 s, whole command, --jobs 2, --no-report: {short_wall:.2f} s   (target <= 5 s)"
              f"; its runs {short_runs:.2f} s" + (f"; the baseline's whole command {short_old:.2f} s" if base else ""))
        print(f"  2. 160 runs of 5 s, whole command with its figure, --jobs 2: {two:.2f} s, "
              f"{160 * 5 / two:,.0f}x real time   (target >= 600x); its runs alone {two_runs:.2f} s, "
              f"{160 * 5 / two_runs:,.0f}x" + (f"; the baseline's whole command {two_old:.2f} s, "
                                               f"{160 * 5 / two_old:,.0f}x" if base else ""))
        print(f"  3. the same, --jobs 1: {one:.2f} s: 2 jobs against 1: {one / two:.2f}x   (target >= 1.8x); "
              f"its runs alone {one_runs:.2f} s against {two_runs:.2f} s: {one_runs / two_runs:.2f}x")
        short_run_profile(2000)
        grid = write_spec(folder, "grid", map_spec(side, 0.02))
        wall, peak, worker = rss_of(grid, folder / "grid", "--no-report", "--max-runs", str(side * side))
        inside, report = draw_seconds(folder / "grid")
        print(f"  5. {side * side:,} runs of 0.02 s ({side} x {side} grid), whole command: {wall:.1f} s, "
              f"peak RSS {peak:.0f} MB, its largest worker's {worker:.0f} MB   (target < 600 MB); its stability "
              f"map draws in {inside:.2f} s in-process, "
              f"{report:.2f} s as `telesurg sweep-report`   (target < 1 s)")
        long = write_spec(folder, "long", random_spec(long_runs, 20.0))
        wall = command(long, folder / "long", "--no-report")[0]
        line = (f"  6. {long_runs:,} runs of 20 s, every core, whole command: {wall:.1f} s, "
                f"{long_runs * 20 / wall:,.0f}x real time   (target >= 744x, as before or better)")
        if base:
            old_wall = command(long, folder / "long_old", "--no-report", baseline=True)[0]
            line += (f"; the baseline's {old_wall:.1f} s, {long_runs * 20 / old_wall:,.0f}x: "
                     f"{old_wall / wall:.2f}x faster")
        print(line)
    fixed = subprocess.run([sys.executable, "-c", "import time; t = time.perf_counter(); import telesurg.sweep.run, "
                            "telesurg.runner; from telesurg.engine.native import callback; callback(); "
                            "print(time.perf_counter() - t)"], capture_output=True, text=True, check=True)
    print(f"  fixed cost of a command besides its runs: importing telesurg and loading the native callback "
          f"{float(fixed.stdout):.2f} s (plus the interpreter's own start)")


if __name__ == "__main__":
    main()
