"""The native engine and the python engine (the oracle) give the same run, byte for byte.

Both compose the same kernels in the same order of operations
(telesurg/engine/step.py and telesurg/engine/python.py), so every
/telesurg/state and /telesurg/pose message must be identical, and so must
every number in summary.json (except wall time). Checked on the paper
scenario and on randomized scenarios drawn, with a fixed seed, from every
law, tissue, contact mode, motion, intent and channel feature, under each
integrator.
"""

import json
import math

import numpy as np
import pytest
from mcap.reader import make_reader

from telesurg.control import LAWS, TASK_LAWS
from telesurg.mcaplog import POSE_TOPIC, STATE_TOPIC
from telesurg.runner import simulate
from telesurg.scenario import ControllerConfig, load_scenario
from telesurg.tissue import TISSUES

INTEGRATORS = ["euler", "rk4", "implicitfast", "implicit"]
WALL = {"wall_seconds", "real_time_factor", "engine", "files"}


#: The paper run as the two-joint engine logged it before arms became n-DOF (commit ec0f44c), recorded
#: with the versions below: sha256 over every /telesurg/state and /telesurg/pose message (topic, log
#: time, bytes), and the summary's sync error. The n-DOF layout and kernels must reproduce it exactly.
PAPER_BEFORE_NDOF = {
    "versions": {"mujoco": "4.1.0", "numba": "0.68.1"},
    "state": ("fbe6b134d72ec94c14bc07d123c09c3407a3a927683a6216a7b9173c610a35e2", 2001),
    "pose": ("545430b24b77662286878433ebdd91a2e472a3e4b6fc8af0773651c1d6a3783a", 2001),
    "final": [-0.00021886774092983949, -2.2262843600354053e-05],
    "rms": [0.061785685248620825, 0.029279001087202224],
    "theta_hat": {"master": [2.175008410451491, 0.04594822242449891, 0.6211588429898948],
                  "slave": [0.6371254617408019, 1.0286749049128223, 1.6042876202991656]},
}


#: The joint-space laws (the task-space ones couple two MJCF tips: tests/test_task_space.py draws those).
JOINT_LAWS = [name for name in LAWS if name not in TASK_LAWS]

def _recorded_versions() -> bool:
    import mujoco
    import numba

    return {"mujoco": mujoco.__version__, "numba": numba.__version__} == PAPER_BEFORE_NDOF["versions"]


@pytest.mark.skipif(not _recorded_versions(), reason="recorded with MuJoCo 4.1.0 and numba 0.68.1: another "
                    "version may round differently")
def test_the_paper_run_is_bit_for_bit_what_the_two_joint_engine_logged(tmp_path):
    import hashlib

    result = simulate(load_scenario(None), tmp_path, progress=False, scene=False)
    for topic, key in ((STATE_TOPIC, "state"), (POSE_TOPIC, "pose")):
        digest, count = hashlib.sha256(), 0
        for name, log_time, data in messages(tmp_path):
            if name == topic:
                digest.update(name.encode())
                digest.update(str(log_time).encode())
                digest.update(data)
                count += 1
        assert (digest.hexdigest(), count) == PAPER_BEFORE_NDOF[key], topic
    summary = result.summary()
    assert summary["sync_error"]["final"] == PAPER_BEFORE_NDOF["final"]
    assert summary["sync_error"]["rms"] == PAPER_BEFORE_NDOF["rms"]
    assert summary["theta_hat"] == PAPER_BEFORE_NDOF["theta_hat"]


def messages(out):
    with open(out / "run.mcap", "rb") as f:
        return [(c.topic, m.log_time, m.data) for _, c, m in make_reader(f).iter_messages(
            topics=[STATE_TOPIC, POSE_TOPIC])]


def both(tmp_path, overrides, name="run"):
    results = {}
    for engine in ("native", "python"):
        s = load_scenario(None, [*overrides, f'simulation.engine="{engine}"'])
        out = tmp_path / f"{name}-{engine}"
        result = simulate(s, out, progress=False, scene=False)
        summary = json.loads((out / "summary.json").read_text())
        results[engine] = (result.status, messages(out), {k: v for k, v in summary.items() if k not in WALL})
    (sn, mn, dn), (sp, mp, dp) = results["native"], results["python"]
    assert sn == sp
    assert len(mn) == len(mp) and len(mn) > 0
    for a, b in zip(mn, mp):
        assert a == b
    assert dn == dp
    return sn, dn


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_the_paper_scenario(tmp_path, integrator):
    status, summary = both(tmp_path, ["simulation.duration=0.5", "simulation.log_rate=1000",
                                      f'simulation.integrator="{integrator}"'])
    assert status == "ok"


def passivity_variants(law: str, pick) -> list[str]:
    """The MODELS.md 9 laws' switches, drawn: TDPA's and the tanks' base couplings, a nearly empty tank, the
    four-channel's local force feedback, MMT rendering from its first contact sample."""
    return {"tdpa": [f'controller.tdpa.base="{pick(["pp", "pf"])}"',
                     f"controller.tdpa.velocity_threshold={pick([0.0, 0.05])}"],
            "energy_tank": [f'controller.energy_tank.base="{pick(["pd", "pf"])}"',
                            f"controller.energy_tank.tank_initial={pick([0.02, 0.5])}"],
            "four_channel": [f"controller.four_channel.c5={pick([0.0, -0.5])}",
                             f"controller.four_channel.c6={pick([0.0, 0.5])}"],
            "mmt": [f"controller.mmt.min_samples={pick([1, 20])}"]}.get(law, [])


def random_scenario(rng: np.random.Generator, index: int, trace_dir) -> list[str]:
    """One scenario's --set list: a law, a tissue, a contact mode, a motion, an intent and a channel."""
    pick = lambda items: items[int(rng.integers(len(items)))]  # noqa: E731
    law = JOINT_LAWS[index % len(JOINT_LAWS)]  # the registries: a model added there is drawn here too
    args = [f"simulation.duration={pick([0.2, 0.3, 0.5])}", f"simulation.log_rate={pick([1000, 1000, 200])}",
            f'simulation.integrator="{INTEGRATORS[(index // 4) % 4]}"', f'controller.law="{law}"',
            f"master.q0=[{rng.uniform(-0.5, 0.8):.3f}, {rng.uniform(-0.3, 0.9):.3f}]",
            f"slave.q0=[{rng.uniform(-0.5, 0.8):.3f}, {rng.uniform(-0.3, 0.9):.3f}]",
            f"slave.m2={rng.uniform(2.0, 5.0):.3f}", f"operator.intent_omega={rng.uniform(0.1, 20):.3f}"]
    if law == "adaptive":
        args.append(f"controller.leakage={pick([0.0, 0.5, 3.0])}")
    elif hasattr(getattr(ControllerConfig(), law, None), "gravity"):
        args.append(f'controller.{law}.gravity="{pick(["estimate", "true", "none"])}"')
    variants = np.random.default_rng(index)  # its own stream: the other draws stay as they were
    args += passivity_variants(law, lambda items: items[int(variants.integers(len(items)))])
    model = list(TISSUES)[index % len(TISSUES)]
    args.append(f'tissue.model="{model}"')
    if model == "fractional":
        args.append(f"tissue.fractional.memory={pick([0.05, 0.3])}")
    if model == "hunt_crossley":
        args.append(f"tissue.hunt_crossley.exponent={pick([1.5, 2.0, 1.2])}")
    if rng.random() < 0.5:
        args += ['tissue.contact="unilateral"', f"tissue.surface_offset={pick([-0.002, 0.0, 0.003])}",
                 f"tissue.surface_amplitude={pick([0.002, 0.006])}"]
    if rng.random() < 0.4:
        args += ['tissue.motion="cardiac"', f"tissue.heart_rate={rng.uniform(1, 8):.2f}",
                 f"tissue.respiration_rate={rng.uniform(0.2, 2):.2f}"]
    else:
        args += [f"tissue.active_omega={rng.uniform(1, 30):.2f}", f"tissue.surface_omega={rng.uniform(1, 40):.2f}"]
    if rng.random() < 0.3:
        args += ['operator.intent="waypoints"',
                 "operator.waypoints=[[0, 0, 0], [0.1, 0.01, -0.005], [0.15, 0.01, -0.005], [0.4, 0, 0.002]]"]
    # the channel
    minimum = 1 if law == "wave" else 0
    delays = [d for d in (0.0, 0.001, 0.003, 0.02, 0.05) if round(d / 0.001) >= minimum]
    args += [f"channel.forward_delay={pick(delays)}", f"channel.backward_delay={pick(delays)}",
             f"channel.seed={int(rng.integers(1000))}"]
    feature = index % 5
    if feature == 0:
        args += [f'channel.jitter="{pick(["uniform", "normal", "exponential", "pareto"])}"',
                 f"channel.jitter_scale={pick([0.001, 0.004])}"]
    elif feature == 1:
        args += [f'channel.loss="{pick(["bernoulli", "gilbert_elliott"])}"', "channel.loss_rate=0.2",
                 "channel.ge_good_to_bad=0.1", "channel.ge_bad_to_good=0.4", "channel.ge_loss_good=0.05"]
    elif feature == 2:
        args += ['channel.jitter="normal"', "channel.jitter_scale=0.003", "channel.playout_delay=0.01",
                 f"channel.send_period={pick([0.001, 0.002, 0.003])}"]
    elif feature == 3:
        # half-millisecond delays: exact ties for the round-half-to-even rule
        path = trace_dir / f"trace{index}.txt"
        path.write_text("\n".join(pick(["0.5", "1.5", "2.5", "lost", "", "4", "12.5", "0"]) for _ in range(37)))
        args += [f'channel.forward_trace="{path}"', f'channel.{pick(["backward", "forward"])}_trace="{path}"']
    else:
        args += ["channel.delay_amplitude=0.004", f"channel.delay_frequency={rng.uniform(1, 30):.2f}",
                 'channel.preset="lan"' if law != "wave" else "channel.jitter_scale=0"]
    return args


SCENARIOS = 24  # three per joint-space law


@pytest.mark.parametrize("index", range(SCENARIOS))
def test_randomized_scenarios(tmp_path, index):
    rng = np.random.default_rng(1000 + index)
    args = random_scenario(rng, index, tmp_path)
    status, summary = both(tmp_path, args)
    assert status in ("ok", "diverged")
    assert all(isinstance(v, (int, float)) or v is None for v in summary["network"]["forward"].values())


def test_the_randomized_scenarios_cover_every_feature(tmp_path):
    """The draw above reaches every law, tissue, contact mode, motion, intent, integrator and channel
    feature (so a new engine disagreement cannot hide in an untested corner)."""
    drawn = " ".join(" ".join(random_scenario(np.random.default_rng(1000 + i), i, tmp_path))
                     for i in range(SCENARIOS))
    for word in (*(f'"{name}"' for name in [*JOINT_LAWS, *TISSUES]), '"unilateral"',
                 '"cardiac"', '"waypoints"', '"euler"', '"rk4"', '"implicitfast"', '"implicit"', "jitter=",
                 '"bernoulli"', '"gilbert_elliott"', "playout_delay", "send_period=0.002", "_trace=",
                 "delay_amplitude", '"lan"', "forward_delay=0.0 ", '"estimate"', '"true"', '"none"'):
        assert word in drawn + " ", word


# -- any arm: the same composer, n joints and a task space in 3-D ----------------------------------

#: Gains per arm that keep a short run bounded (the wrist joints of the PSM and MTM are light).
ARM_GAINS = {
    "psm": ("[20.0, 20.0, 300.0, 0.05, 0.05, 0.05, 0.01]", "[2.0, 2.0, 20.0, 0.005, 0.005, 0.005, 0.001]"),
    "mtm": ("[2.0, 2.0, 2.0, 0.1, 0.05, 0.05, 0.01, 0.001]", "[0.2, 0.2, 0.2, 0.01, 0.005, 0.005, 0.001, 0.0001]"),
    "panda": ("[100.0, 100.0, 100.0, 100.0, 10.0, 10.0, 5.0]", "[10.0, 10.0, 10.0, 10.0, 1.0, 1.0, 0.5]"),
}


def random_arm_scenario(rng: np.random.Generator, index: int, folder) -> list[str]:
    """One n-DOF scenario's --set list: an arm (shipped or a random chain), a law, a tissue in space (a
    plane or a dome, attached or with friction), an intent in 2 or 3 components and a channel."""
    from chains import write_chain

    pick = lambda items: items[int(rng.integers(len(items)))]  # noqa: E731
    arm = pick(["psm", "mtm", "panda", "chain"])
    if arm == "chain":
        n = int(rng.integers(2, 6))
        arm = str(write_chain(folder, rng, n, branch=bool(rng.random() < 0.5)))
        stiffness, damping = f"{rng.uniform(1, 5):.3f}", f"{rng.uniform(0.2, 0.6):.3f}"
    else:
        stiffness, damping = ARM_GAINS[arm]
    law = JOINT_LAWS[index % len(JOINT_LAWS)]
    args = [f"simulation.duration={pick([0.1, 0.15])}", "simulation.log_rate=1000",
            f'simulation.integrator="{INTEGRATORS[(index // 4) % 4]}"', f'controller.law="{law}"',
            f'master.arm="{arm}"', f'slave.arm="{arm}"', f"operator.intent_omega={rng.uniform(0.1, 20):.3f}"]
    if law == "adaptive":
        args += [f"controller.leakage={pick([0.0, 0.5])}", f"controller.theta_hat0_scale={pick([0.5, 1.0])}",
                 f"controller.coupling_gain={damping}"]
    else:
        table = {"passive_pd": ("stiffness", "velocity_gain"), "four_channel": ("cs_position", "cs_velocity")
                 }.get(law, ("stiffness", "damping"))
        args += [f"controller.{law}.{table[0]}={stiffness}", f"controller.{law}.{table[1]}={damping}",
                 f'controller.{law}.gravity="{pick(["estimate", "true", "none"])}"']
        if law == "passive_pd":
            args.append(f"controller.passive_pd.extra_damping={damping}")
        if law == "wave":
            args.append(f"controller.wave.impedance={damping}")
        if law == "four_channel":
            args += [f"controller.four_channel.cm_position={stiffness}",
                     f"controller.four_channel.cm_velocity={damping}",
                     f"controller.four_channel.c5={pick([0.0, -0.5])}"]
        args += passivity_variants(law, pick)
    model = list(TISSUES)[index % len(TISSUES)]
    args.append(f'tissue.model="{model}"')
    if model == "fractional":
        args.append("tissue.fractional.memory=0.05")
    if rng.random() < 0.75:
        args += ['tissue.contact="unilateral"', f"tissue.surface_offset={pick([-0.002, 0.0, 0.003])}",
                 f'tissue.surface="{pick(["plane", "dome"])}"', f"tissue.dome_radius={pick([0.02, 0.05])}",
                 f"tissue.normal={pick(['[0, 0, 1]', '[0.3, -0.2, 1]'])}",
                 f"tissue.friction={pick([0.0, 0.3])}", f"tissue.viscous_friction={pick([0.0, 2.0])}"]
    if rng.random() < 0.4:
        args += ['tissue.motion="cardiac"', f"tissue.heart_rate={rng.uniform(1, 8):.2f}"]
    if rng.random() < 0.4:
        args += ['operator.intent="waypoints"',
                 "operator.waypoints=[[0, 0, 0, 0], [0.05, 0.004, -0.002, -0.005], [0.1, 0, 0.003, 0.002]]"]
    else:
        args.append(f"operator.intent_direction={pick(['[1, 1]', '[0.5, -1, 1]'])}")
    minimum = 1 if law == "wave" else 0
    delays = [d for d in (0.0, 0.002, 0.01) if round(d / 0.001) >= minimum]
    args += [f"channel.forward_delay={pick(delays)}", f"channel.backward_delay={pick(delays)}",
             f"channel.seed={int(rng.integers(1000))}", 'channel.jitter="normal"', "channel.jitter_scale=0.002",
             f'channel.loss="{pick(["none", "bernoulli"])}"', "channel.loss_rate=0.1"]
    return args


ARM_SCENARIOS = 16


@pytest.mark.parametrize("index", range(ARM_SCENARIOS))
def test_randomized_arm_scenarios(tmp_path, index):
    """n joints, 3-D contact, every law and integrator: the two engines agree byte for byte."""
    rng = np.random.default_rng(4000 + index)
    args = random_arm_scenario(rng, index, tmp_path)
    status, summary = both(tmp_path, args)
    assert status in ("ok", "diverged")
    assert len(summary["sync_error"]["rms"] or [0, 0, 0]) >= 2


def test_the_randomized_arm_scenarios_cover_every_arm_and_feature(tmp_path):
    drawn = " ".join(" ".join(random_arm_scenario(np.random.default_rng(4000 + i), i, tmp_path))
                     for i in range(ARM_SCENARIOS))
    for word in ('"psm"', '"mtm"', '"panda"', "chain", *(f'"{name}"' for name in [*JOINT_LAWS, *TISSUES]),
                 '"dome"', '"plane"', "friction=0.3", '"euler"', '"rk4"', '"implicitfast"', '"implicit"',
                 '"waypoints"', "[0.5, -1, 1]"):
        assert word in drawn, word


def test_round_half_to_even_on_trace_ties():
    """A traced delay of 0.5, 1.5, 2.5 ms at dt = 1 ms rounds half to even (Python's round): 0, 2, 2."""
    from telesurg.network import channel
    from telesurg.network.plan import plan_direction

    s = load_scenario(None, ["simulation.duration=0.01", "channel.forward_trace_ms=[0.5, 1.5, 2.5, 3.5]"])
    plan = plan_direction(s, "forward", 0)
    got = [channel.packet_delay(plan.params, 0, plan.draws, 0, k) for k in range(4)]
    assert got == [round(x / 1000 / 0.001) for x in (0.5, 1.5, 2.5, 3.5)] == [0, 2, 2, 4]
    assert all(math.isfinite(x) for x in plan.draws)


# -- the registries and the native dispatch ---------------------------------------------------------

def _same(a, b) -> bool:
    return all(x == y or (math.isnan(x) and math.isnan(y)) for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize("name", JOINT_LAWS)
def test_every_registered_law_has_its_own_branch_in_the_native_dispatch(name):
    """law_message and law_torque (what the native callback calls) reach this law's own kernels: a
    law registered without a branch gets NaN there, and the run stops instead of running another law."""
    from telesurg.control import law_message, law_torque
    from telesurg.engine.components import pack
    from telesurg.engine.objects import KernelLaw

    law = LAWS[name]
    extra = ["channel.forward_delay=0.002", "channel.backward_delay=0.002"]
    packed = pack(load_scenario(None, [f'controller.law="{name}"', *extra])).master
    rng = np.random.default_rng(7)
    for _ in range(5):
        args = [float(v) for v in rng.uniform(-1.0, 1.0, 8)]
        for dispatch, own in ((law_message, law.message), (law_torque, law.torque)):
            via, direct = KernelLaw(law, packed), KernelLaw(law, packed)
            for harness in (via, direct):
                harness._set(args[0:2], args[2:4], args[4:8])
            extra_args = () if dispatch is law_message else ([], [])
            dispatch(law.CODE, via.U, 0, *extra_args)
            own(direct.U, 0, *extra_args)
            assert _same(via.U, direct.U)  # the same outputs and the same state
    harness = KernelLaw(law, packed)
    law_torque(max(m.CODE for m in LAWS.values()) + 1, harness.U, 0, [], [])
    tau = harness.at["tau"]
    assert all(math.isnan(v) for v in harness.U[tau:tau + 2])


@pytest.mark.parametrize("name", list(TISSUES))
def test_every_registered_tissue_has_its_own_branch_in_the_native_dispatch(name):
    from telesurg.engine.components import pack_tissue
    from telesurg.tissue.contact import AXES, MODEL_PARAMS, model_force

    model = TISSUES[name]
    packed = pack_tissue(load_scenario(None, [f'tissue.model="{name}"', "tissue.fractional.memory=0.01"]))
    s1, s2 = list(packed.state), list(packed.state)
    rng = np.random.default_rng(8)
    for delta, rate, a in rng.uniform(-0.01, 0.01, (20, 3)):
        got = model_force(model.CODE, packed.params, MODEL_PARAMS, s1, AXES, delta, rate, a)
        assert got == model.force(packed.params, MODEL_PARAMS, s2, AXES, delta, rate, a)
        assert s1 == s2
    assert math.isnan(model_force(max(m.CODE for m in TISSUES.values()) + 1, packed.params, MODEL_PARAMS,
                                  s1, AXES, 0.001, 0.0, 0.0))


@pytest.mark.parametrize("contact", ["attached", "unilateral"])
@pytest.mark.parametrize("penetration", [0.01, -0.01])
def test_a_tissue_code_without_a_branch_gives_nan_in_both_contact_modes(contact, penetration):
    """In contact or not, clamped or not: the NaN reaches the force, and the run stops as diverged."""
    from telesurg.engine.components import pack_tissue
    from telesurg.tissue.contact import MODEL, tissue_force

    packed = pack_tissue(load_scenario(None, [f'tissue.contact="{contact}"', 'tissue.model="elastic"']))
    P, S = list(packed.params), list(packed.state)
    tissue_force(P, 0, S, 0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # step 0: records the tip's start
    P[MODEL] = float(max(m.CODE for m in TISSUES.values()) + 1)
    fx, fy = tissue_force(P, 0, S, 0, 0.5, -penetration, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert math.isnan(fy)


def test_every_motion_and_intent_reaches_its_own_kernel_and_an_unknown_code_gives_nan():
    from telesurg import motion as motion_family
    from telesurg import operator as operator_family

    for name, module in motion_family.MOTIONS.items():
        s = load_scenario(None, [f'tissue.motion="{name}"'])
        P = module.pack(s.tissue)
        for t in (0.0, 0.37, 2.9):
            assert motion_family.motion(module.CODE, P, 0, t) == module.motion(P, 0, t)
    assert all(math.isnan(v) for v in motion_family.motion(99, P, 0, 0.5))
    for name, module in operator_family.INTENTS.items():
        s = load_scenario(None, [f'operator.intent="{name}"', "operator.waypoints=[[0, 0, 0], [1, 0.01, 0]]"])
        packed = operator_family.pack(s.operator, s.simulation.timestep)
        P = list(packed.params)
        for t in (0.0, 0.4, 3.0):
            own, via = [0.0, 0.0], [0.0, 0.0]
            module.intent(P, operator_family.INTENT_PARAMS, t, P[0], 2, own, 0)
            operator_family.intent_force(P, 0, t, P[0], via, 0)
            assert via == own
        P[operator_family.INTENT] = 99.0
        out = [0.0, 0.0]
        operator_family.intent_force(P, 0, 0.5, P[0], out, 0)
        assert all(math.isnan(v) for v in out)


def test_two_models_with_one_code_are_refused_on_import():
    from telesurg.kernel import check_codes
    from telesurg.tissue import elastic, maxwell

    class Twin:
        CODE = maxwell.CODE

    with pytest.raises(RuntimeError, match="'twin': CODE = 3 is already 'maxwell''s"):
        check_codes("tissue.model", {"elastic": elastic, "maxwell": maxwell, "twin": Twin})
