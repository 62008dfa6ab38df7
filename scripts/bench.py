"""Benchmark: the full closed loop (with MCAP logging at 100 Hz) against raw mj_step.

Both run on the same compiled model, in this process, interleaved over
several trials; the script prints medians and their ratio. Shared machines are
noisy, so read the ratio, not the absolute times.

    python scripts/bench.py [--duration 10] [--trials 5]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

import mujoco

from telesurg.model import build_plant, initial_data
from telesurg.runner import simulate
from telesurg.scenario import load_scenario


def raw_steps_per_second(plant, steps: int) -> float:
    model = plant.model
    data = initial_data(plant)
    step = mujoco.mj_step
    start = time.perf_counter()
    for _ in range(steps):
        step(model, data)
    return steps / (time.perf_counter() - start)


def empty_callback_steps_per_second(plant, steps: int) -> float:
    """mj_step with a do-nothing mjcb_control: the price of the Python callback itself."""
    mujoco.set_mjcb_control(lambda m, d: None)
    try:
        return raw_steps_per_second(plant, steps)
    finally:
        mujoco.set_mjcb_control(None)


def loop_steps_per_second(plant, scenario, out_dir: str | None) -> float:
    result = simulate(scenario, out_dir, progress=False, plant=plant)
    if result.status != "ok":
        raise SystemExit(f"bench: closed loop did not finish: {result.message}")
    return result.steps / result.wall_seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds per trial")
    parser.add_argument("--trials", type=int, default=5)
    args = parser.parse_args()
    scenario = load_scenario(None, [f"simulation.duration={args.duration}"])
    plant = build_plant(scenario)
    dt = scenario.simulation.timestep
    raw, empty, bare, loop = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.trials):
            raw.append(raw_steps_per_second(plant, scenario.steps))
            empty.append(empty_callback_steps_per_second(plant, scenario.steps))
            bare.append(loop_steps_per_second(plant, scenario, None))
            loop.append(loop_steps_per_second(plant, scenario, tmp))
    raw_sps, loop_sps = statistics.median(raw), statistics.median(loop)
    print(f"model: nq={plant.model.nq} nu={plant.model.nu}, dt = {dt * 1e3:g} ms, "
          f"{scenario.steps} steps x {args.trials} trials (medians)")
    for name, sps in (("raw mj_step", raw_sps), ("mj_step + empty mjcb_control", statistics.median(empty)),
                      ("closed loop, no log", statistics.median(bare)),
                      ("closed loop + MCAP 100 Hz", loop_sps)):
        print(f"{name + ':':30s} {sps:10,.0f} steps/s  ({1e6 / sps:6.2f} us/step, "
              f"{raw_sps / sps:4.2f}x raw)")
    print(f"closed-loop step cost / raw mj_step: {raw_sps / loop_sps:.2f}x   (target <= 5x)")
    print(f"closed-loop real-time factor: {loop_sps * dt:.0f}x   (target >= 100x)")


if __name__ == "__main__":
    main()
