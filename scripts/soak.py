"""Soak: memory and resources over long and many runs (a script, not a CI test: about 10 minutes).

1. One hour of simulated time with the 3D scene, unilateral contact on a beating
   cardiac surface, and a lossy, jittery network (the satellite preset), on the
   native engine, logging RSS at every simulated minute.
2. 500 consecutive runs in one process through the Python API (both engines,
   all four laws, several tissues and networks), RSS every 50 runs, then a
   count of live MjData objects and the installed mjcb_control.
3. 200 renders of short runs (EGL offscreen), RSS every 25, then the live
   render contexts.

Target: RSS flat within 10% (peak against the level after warm-up), no leaked
MjData, callbacks or GL contexts.

    python scripts/soak.py [--hour 3600] [--runs 500] [--renders 200]
"""

from __future__ import annotations

import argparse
import gc
import itertools
import os
import sys
import tempfile
import time
from pathlib import Path


def rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def report(name: str, curve: list[tuple[str, float]], warmup: int = 1) -> bool:
    values = [v for _, v in curve]
    base = values[min(warmup, len(values) - 1)]
    peak = max(values[warmup:] or values)
    growth = peak / base - 1
    print(f"{name}: start {values[0]:.0f} MB, after warm-up {base:.0f} MB, peak {peak:.0f} MB, "
          f"end {values[-1]:.0f} MB: growth {growth:+.1%} (target within 10%)")
    print("  curve: " + ", ".join(f"{label} {v:.0f}" for label, v in curve))
    return growth <= 0.10


def hour(seconds: float) -> bool:
    from telesurg.runner import simulate
    from telesurg.scenario import load_scenario

    scenario = load_scenario(None, [f"simulation.duration={seconds}", "channel.preset=satellite",
                                    "tissue.contact=unilateral", "tissue.motion=cardiac",
                                    "tissue.surface_offset=0.004", "channel.seed=7"])
    per_minute = round(60.0 / scenario.simulation.timestep)
    curve = [("0 min", rss_mb())]
    next_mark = [per_minute]

    def sample(steps: int) -> None:
        while steps >= next_mark[0]:
            curve.append((f"{next_mark[0] // per_minute} min", rss_mb()))
            next_mark[0] += per_minute

    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        result = simulate(scenario, out, progress=False, on_chunk=sample)
        size = (Path(out) / "run.mcap").stat().st_size / 1e6
    print(f"{seconds:g} s simulated in {time.perf_counter() - start:.0f} s ({result.status}), "
          f"log {size:.0f} MB with the scene")
    return report(f"{seconds / 60:g}-minute run", curve, warmup=1)


def many_runs(n: int) -> bool:
    import mujoco

    from telesurg.runner import simulate
    from telesurg.scenario import load_scenario

    choices = itertools.cycle([
        ["controller.law=adaptive"], ["controller.law=pd", "channel.preset=lan"],
        ["controller.law=passive_pd", "channel.preset=transatlantic", "tissue.model=maxwell"],
        ["controller.law=wave", "tissue.contact=unilateral", "tissue.model=hunt_crossley"],
        ["simulation.engine=python", "tissue.model=fractional", "tissue.fractional.memory=0.2"],
        ["operator.intent=waypoints", "operator.waypoints=[[0, 0, 0], [0.5, 0.01, -0.01]]"],
    ])
    curve = [("0", rss_mb())]
    with tempfile.TemporaryDirectory() as out:
        for i in range(1, n + 1):
            scenario = load_scenario(None, ["simulation.duration=0.5", *next(choices)])
            result = simulate(scenario, out if i % 2 else None, progress=False)
            assert result.status == "ok", result.message
            if i % 50 == 0:
                gc.collect()
                curve.append((str(i), rss_mb()))
    gc.collect()
    datas = sum(isinstance(o, mujoco.MjData) for o in gc.get_objects())
    print(f"after {n} runs: {datas} MjData alive (the plant cache keeps models, not data), "
          f"mjcb_control installed: {mujoco.get_mjcb_control() is not None}")
    ok = report(f"{n} runs in one process", curve, warmup=2)
    return ok and mujoco.get_mjcb_control() is None and datas <= 2


def renders(n: int) -> bool:
    from telesurg.offscreen import select_backend

    select_backend()
    import mujoco

    from telesurg.render import VideoSettings, render_video
    from telesurg.runner import simulate
    from telesurg.scenario import load_scenario

    curve = [("0", rss_mb())]
    with tempfile.TemporaryDirectory() as out:
        simulate(load_scenario(None, ["simulation.duration=0.5"]), out, progress=False)
        for i in range(1, n + 1):
            render_video(out, f"{out}/v.mp4", VideoSettings(width=320, height=240), progress=False)
            if i % 25 == 0:
                gc.collect()
                curve.append((str(i), rss_mb()))
    gc.collect()
    kinds = tuple(k for k in (getattr(mujoco, "MjrContext", None), getattr(mujoco, "GLContext", None)) if k)
    contexts = sum(isinstance(o, kinds) for o in gc.get_objects())
    print(f"after {n} renders: {contexts} MuJoCo render/GL contexts alive")
    return report(f"{n} renders", curve, warmup=1) and contexts == 0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hour", type=float, default=3600.0, help="simulated seconds of the long run")
    parser.add_argument("--runs", type=int, default=500)
    parser.add_argument("--renders", type=int, default=200)
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    results = [hour(args.hour), many_runs(args.runs), renders(args.renders)]
    print("soak:", "flat" if all(results) else "NOT flat (see above)")
    sys.exit(0 if all(results) else 1)


if __name__ == "__main__":
    main()
