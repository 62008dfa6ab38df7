"""Benchmark: the full closed loop (with MCAP logging at 100 Hz) against raw mj_step.

Both run on the same compiled model, in this process, interleaved over
several trials; the script prints medians and their ratio. Shared machines are
noisy, so read the ratio, not the absolute times.

    python scripts/bench.py [--duration 10] [--trials 5]
"""

from __future__ import annotations

import argparse
import os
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


def loop_steps_per_second(plant, scenario, out_dir: str | None, scene: bool = False) -> float:
    """Closed-loop steps/s; with out_dir, MCAP logging of state and pose (and the 3D scene if scene)."""
    result = simulate(scenario, out_dir, progress=False, plant=plant, scene=scene)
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
    scene_overhead(plant, scenario, args.trials)
    video_frames_per_second(min(args.trials, 3))


def scene_overhead(plant, scenario, trials: int) -> None:
    """The Foxglove 3D scene at its scenario rate against state logging alone (interleaved, medians)."""
    state_only, with_scene = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(trials):
            state_only.append(loop_steps_per_second(plant, scenario, tmp, scene=False))
            with_scene.append(loop_steps_per_second(plant, scenario, tmp, scene=True))
    state_sps, scene_sps = statistics.median(state_only), statistics.median(with_scene)
    rate = 1.0 / (scenario.scene_every * scenario.simulation.timestep)  # scene_rate 0 is derived
    for name, sps in (("closed loop + MCAP, state only", state_sps),
                      (f"closed loop + MCAP + scene {rate:g} Hz", scene_sps)):
        print(f"{name + ':':38s} {sps:10,.0f} steps/s  ({1e6 / sps:6.2f} us/step)")
    print(f"3D scene cost: {state_sps / scene_sps:.2f}x state logging alone   (target <= 1.5x)")



def video_frames_per_second(trials: int, seconds: float = 5.0) -> None:
    """telesurg render's frames/s (offscreen render + H.264 encode) on a paper run, medians of trials."""
    from telesurg.offscreen import select_backend
    from telesurg.render import VideoSettings, render_video

    notice = select_backend()  # render contexts follow MUJOCO_GL at creation, not at mujoco's import
    scenario = load_scenario(None, [f"simulation.duration={seconds}"])
    sizes = ((640, 480), (1280, 720))
    rates: dict[tuple[int, int], list[float]] = {size: [] for size in sizes}
    with tempfile.TemporaryDirectory() as tmp:
        simulate(scenario, tmp, progress=False)
        for _ in range(trials):
            for width, height in sizes:
                result = render_video(tmp, f"{tmp}/video.mp4", VideoSettings(width=width, height=height),
                                      progress=False)
                rates[(width, height)].append(result.frames_per_second)
    print(f"video, render + H.264 encode of a {seconds:g} s run at 30 frames/s "
          f"(MUJOCO_GL={os.environ['MUJOCO_GL']}, medians of {trials}){'; ' + notice if notice else ''}:")
    for (width, height), values in rates.items():
        target = "   (target >= 30)" if (width, height) == (640, 480) else ""
        print(f"  {f'{width}x{height}:':12s} {statistics.median(values):6.1f} frames/s{target}")


if __name__ == "__main__":
    main()
