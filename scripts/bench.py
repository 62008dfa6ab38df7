"""Benchmark: the closed loop on both engines against raw mj_step, many runs on threads, compile time.

Everything a ratio compares runs in this process (or, for compile time and
memory, in fresh child processes), interleaved over several trials; the
script prints medians and their ratios. Shared machines are noisy, so read the
ratios, not the absolute times. Wall time is what a user waits for; CPU time
(all threads) is what a sweep pays, since a logged native run writes its log
on a second thread while the next chunk steps.

    python scripts/bench.py [--duration 20] [--trials 5] [--batch 64] [--rss] [--video]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import mujoco

from telesurg.batch import run_many
from telesurg.engine.native import callback
from telesurg.library import resolve
from telesurg.provenance import machine_line
from telesurg.runner import CHUNK, installed, make_run, simulate
from telesurg.scenario import load_scenario


def timed(fn) -> tuple[float, float]:
    """(wall s, CPU s of this process) of fn()."""
    wall, cpu = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - wall, time.process_time() - cpu


def raw_steps(model, steps: int, chunk: int = 2000) -> None:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    for _ in range(steps // chunk):
        mujoco.mj_step(model, data, chunk)


def loop_costs(duration: float, trials: int) -> None:
    overrides = [f"simulation.duration={duration}"]
    native = load_scenario(None, overrides)
    python = load_scenario(None, overrides + ["simulation.engine=python"])
    model = make_run(native).model  # the same compiled scene, userdata and all
    steps = native.steps
    def loop(scenario, scene=False, logged=True):
        """(wall, CPU) of the run's loop alone: plant build and file setup are not stepping."""
        def case(tmp):
            result = simulate(scenario, tmp if logged else None, progress=False, scene=scene)
            return result.wall_seconds, result.cpu_seconds
        return case

    cases = {
        "raw mj_step": lambda tmp: timed(lambda: raw_steps(model, steps)),
        "native, no log": loop(native, logged=False),
        "native + MCAP state/pose 100 Hz": loop(native),
        "native + MCAP + 3D scene (default run)": loop(native, scene=True),
        "python engine + MCAP state/pose": loop(python),
    }
    results: dict[str, list[tuple[float, float]]] = {name: [] for name in cases}
    with tempfile.TemporaryDirectory() as tmp:
        for trial in range(trials):
            for name, case in cases.items():
                if name.startswith("python") and trial >= 2:
                    continue  # slow and not a target: two trials are enough
                results[name].append(case(tmp))
    raw_wall = statistics.median(w for w, _ in results["raw mj_step"])
    raw_cpu = statistics.median(c for _, c in results["raw mj_step"])
    print(f"closed loop, paper scenario, {steps:,} steps of 1 ms, medians of {trials} interleaved trials:")
    targets = {"native + MCAP state/pose 100 Hz": "target <= 1.3x", "native + MCAP + 3D scene (default run)":
               "target <= 2x"}
    for name, values in results.items():
        wall = statistics.median(w for w, _ in values)
        cpu = statistics.median(c for _, c in values)
        note = f"   ({targets[name]})" if name in targets else ""
        print(f"  {name + ':':42s} {1e6 * wall / steps:6.2f} us/step  wall {wall / raw_wall:5.2f}x raw,"
              f"  CPU {cpu / raw_cpu:5.2f}x raw{note}")
    logged = statistics.median(w for w, _ in results["native + MCAP state/pose 100 Hz"])
    print(f"  real-time factor, native + MCAP: {duration / logged:.0f}x")


ARM_CASES = {
    # name: (named scenario, target on the logged run, target on the run without a log)
    "twin-PSM pd (psm-palpation)": ("psm-palpation", "target <= 1.3x", None),
    "twin-panda adaptive (panda-teleop)": ("panda-teleop", None, "target <= 2x"),
    "MTM to PSM task_pf (dvrk-palpation)": ("dvrk-palpation", "target <= 1.5x", None),
}


def held_at_home(model) -> mujoco.MjData:
    """The model at its home keyframe, every arm joint's motor holding its gravity torque there: mj_step
    alone keeps the arms at home, clear of their joint limits (whose constraints would make the bare
    step dearer than the controlled one)."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    arm_joints = (int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE))
    for actuator in range(model.nu):
        joint = model.actuator_trnid[actuator, 0]
        if model.jnt_type[joint] in arm_joints and model.body(model.jnt_bodyid[joint]).name != "tissue":
            data.ctrl[actuator] = data.qfrc_bias[model.jnt_dofadr[joint]]
    return data


def held_steps(model, steps: int) -> mujoco.MjData:
    """raw mj_step: ``steps`` steps of the model held at home, in chunks as a run takes them."""
    data = held_at_home(model)
    for _ in range(steps // CHUNK):
        mujoco.mj_step(model, data, CHUNK)
    return data


def outside_mujoco_stages(data) -> float:
    """us per step mj_forward spent outside MuJoCo's own timed stages: the control callback and the
    applied wrenches' accumulation (MuJoCo's timers, mjTIMER_*)."""
    timer = mujoco.mjtTimer
    def per_step(stage):
        t = data.timer[stage]
        return t.duration / max(t.number, 1)
    rest = per_step(timer.mjTIMER_FORWARD) - sum(per_step(stage) for stage in (
        timer.mjTIMER_POSITION, timer.mjTIMER_VELOCITY, timer.mjTIMER_ACTUATION, timer.mjTIMER_CONSTRAINT))
    return 1e6 * rest


def arm_costs(duration: float, trials: int) -> None:
    """The named n-DOF scenarios on the native engine against raw mj_step of the same compiled model."""
    print(f"n-DOF arms, native engine, {duration:g} s of each named scenario, medians of {trials} interleaved "
          "trials;\n  raw: mj_step(m, d, 2000) on the same compiled model, its arms held at home by their "
          "gravity torques:")
    for name, (scenario_name, logged_target, unlogged_target) in ARM_CASES.items():
        scenario = load_scenario(resolve(scenario_name), [f"simulation.duration={duration}"])
        model = make_run(scenario).model
        steps = scenario.steps
        raw_times, bare, logged = [], [], []
        held = []  # the last raw run's data, for its timers
        with tempfile.TemporaryDirectory() as tmp:
            for _ in range(trials):
                raw_times.append(timed(lambda m=model, k=steps, h=held: h.append(held_steps(m, k)))[0])
                bare.append(simulate(scenario, None, progress=False, scene=False).wall_seconds)
                logged.append(simulate(scenario, tmp, progress=False, scene=False).wall_seconds)
        # where the time goes: MuJoCo's stage timers of a run against those of the held model
        run = make_run(scenario, rows=False)
        with installed(callback()):
            for _ in range(steps // CHUNK):
                run.advance(CHUNK)
        raw_wall = statistics.median(raw_times)
        print(f"  {name}: {steps:,} steps; raw {1e6 * raw_wall / steps:.2f} us/step")
        for label, values, target in (("native, no log", bare, unlogged_target),
                                      ("native + MCAP state/pose", logged, logged_target)):
            wall = statistics.median(values)
            note = f"   ({target})" if target else ""
            print(f"    {label + ':':28s} {1e6 * wall / steps:6.2f} us/step  {wall / raw_wall:5.2f}x raw{note}")
        print(f"    in mj_forward outside MuJoCo's stages (the callback, the applied wrenches): "
              f"{outside_mujoco_stages(run.data):.2f} us/step, held model {outside_mujoco_stages(held[-1]):.2f}")


def batch_speedup(n: int, trials: int, duration: float = 20.0) -> None:
    scenarios = [load_scenario(None, [f"simulation.duration={duration}",
                                      f"channel.forward_delay={0.001 * (i % 200)}"]) for i in range(n)]
    one, two = [], []
    for _ in range(trials):
        one.append(timed(lambda: run_many(scenarios, threads=1))[0])
        two.append(timed(lambda: run_many(scenarios, threads=2))[0])
    a, b = statistics.median(one), statistics.median(two)
    print(f"batch of {n} scenarios x {duration:g} s (summaries only), medians of {trials}:")
    print(f"  1 thread {a:.2f} s, 2 threads {b:.2f} s: {a / b:.2f}x   (target >= 1.8x); "
          f"{n * duration / b:,.0f}x real time in aggregate")


# Imports first (the python engine needs them too): what the native engine adds is the callback.
CHILD_LOAD = ("import time; from telesurg.engine import native; import telesurg.runner; "
              "t = time.perf_counter(); native.callback(); print(time.perf_counter() - t)")


def compile_times() -> None:
    """The native callback's compile (empty cache) and load (cached) in fresh processes."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "TELESURG_NATIVE_CACHE": cache}
        cold = float(subprocess.run([sys.executable, "-c", CHILD_LOAD], env=env, capture_output=True,
                                    text=True, check=True).stdout)
        cached = [float(subprocess.run([sys.executable, "-c", CHILD_LOAD], env=env, capture_output=True,
                                       text=True, check=True).stdout) for _ in range(3)]
    installed = [float(subprocess.run([sys.executable, "-c", CHILD_LOAD], capture_output=True, text=True,
                                      check=True).stdout) for _ in range(3)]
    print("native callback, in a fresh process:")
    print(f"  compile with an empty cache:        {cold:5.2f} s   (done once, at pip install, by setup.py)")
    print(f"  load from that cache:               {statistics.median(cached):5.2f} s   (target <= 0.5 s)")
    print(f"  load as installed (packaged cache): {statistics.median(installed):5.2f} s")


CHILD_RSS = ("import resource, sys, tempfile; from telesurg.runner import simulate; "
             "from telesurg.scenario import load_scenario; d = tempfile.mkdtemp(); "
             "r = simulate(load_scenario(None, [f'simulation.duration={sys.argv[1]}']), d, progress=False); "
             "print(r.status, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)")


def peak_rss() -> None:
    """Peak RSS of a whole logged run (3D scene included) of 20 s and of 3600 s, each in a fresh process."""
    out = {}
    for duration in ("20", "3600"):
        status, kib = subprocess.run([sys.executable, "-c", CHILD_RSS, duration], capture_output=True,
                                     text=True, check=True).stdout.split()
        out[duration] = int(kib) / 1024
    print(f"peak RSS, logged paper run with scene: 20 s {out['20']:.0f} MB, 3600 s {out['3600']:.0f} MB "
          f"({out['3600'] / out['20'] - 1:+.1%}; target within 10%)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0, help="simulated seconds per trial")
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--batch", type=int, default=64, help="scenarios in the batch comparison")
    parser.add_argument("--rss", action="store_true", help="also measure peak RSS of a 3600 s run (~1 min)")
    parser.add_argument("--video", action="store_true", help="also measure video rendering")
    args = parser.parse_args()
    print(machine_line())
    callback()  # compiled or loaded once, outside every timing
    loop_costs(args.duration, args.trials)
    arm_costs(args.duration, args.trials)
    batch_speedup(args.batch, max(3, args.trials // 2))
    compile_times()
    if args.rss:
        peak_rss()
    if args.video:
        video_frames_per_second(min(args.trials, 3))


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
