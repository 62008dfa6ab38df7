"""The Foxglove 3D scene and the live view: real MCAP files, a real WebSocket server on 127.0.0.1."""

import dataclasses
import json
import re
import struct
import subprocess
import sys
import time
from collections import Counter

import mujoco
import numpy as np
import pytest
from _cli import read_line
from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory

from telesurg.foxglove_scene import (
    EVENTS_TOPIC,
    MODEL_TOPIC,
    NETWORK_TOPIC,
    SCENE_TOPIC,
    TISSUE_TOPIC,
    TRANSFORMS_TOPIC,
    WORLD_FRAME,
    quaternion_multiply,
    rotate,
)
from telesurg.mcaplog import POSE_TOPIC, STATE_TOPIC
from telesurg.model import build_plant
from telesurg.runner import simulate
from telesurg.scenario import load_scenario

FOXGLOVE_SCHEMAS = {TRANSFORMS_TOPIC: "foxglove.FrameTransforms", MODEL_TOPIC: "foxglove.SceneUpdate",
                    SCENE_TOPIC: "foxglove.SceneUpdate", EVENTS_TOPIC: "foxglove.Log"}


class JsonDecoderFactory(McapDecoderFactory):
    def decoder_for(self, message_encoding, schema):
        return json.loads if message_encoding == "json" else None


@pytest.fixture(scope="module")
def beating_run(tmp_path_factory):
    """3 s against a surface beating hard enough that the tip loses and regains contact."""
    out = tmp_path_factory.mktemp("scene")
    scenario = load_scenario(None, ['tissue.contact="unilateral"', "simulation.duration=3",
                                    "tissue.surface_amplitude=0.01", "tissue.surface_omega=6"])
    result = simulate(scenario, out, progress=False)
    assert result.status == "ok"
    messages = []
    with open(out / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[ProtobufDecoderFactory(), JsonDecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            messages.append((schema, channel, message, decoded))
    return out, scenario, messages


def test_every_message_decodes_with_the_schemas_foxglove_expects(beating_run):
    out, scenario, messages = beating_run
    counts = Counter(channel.topic for _, channel, _, _ in messages)
    for schema, channel, _, _ in messages:
        if channel.topic in FOXGLOVE_SCHEMAS:
            assert (schema.name, schema.encoding, channel.message_encoding) == (
                FOXGLOVE_SCHEMAS[channel.topic], "protobuf", "protobuf")
    # 3 s at 50 Hz (scene), 100 Hz (state, pose), the model once per second.
    assert counts[TRANSFORMS_TOPIC] == counts[SCENE_TOPIC] == 150
    assert counts[STATE_TOPIC] == counts[POSE_TOPIC] == 301  # 100 Hz over 3 s, and t = 3 s
    assert counts[MODEL_TOPIC] == 3
    with open(out / "run.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    assert sum(summary.statistics.channel_message_counts.values()) == len(messages)


def test_events_say_when_contact_is_made_and_lost_and_when_the_run_starts_and_ends(beating_run):
    _, _, messages = beating_run
    events = [(m.log_time, d.message) for _, c, m, d in messages if c.topic == EVENTS_TOPIC]
    texts = [text for _, text in events]
    assert texts[0].startswith("run started") and texts[-1] == "run finished at t = 3.000 s"
    assert "contact made" in texts and "contact lost" in texts
    assert [t for t, _ in events] == sorted(t for t, _ in events)


def test_every_entity_frame_has_a_chain_of_transforms_to_the_world(beating_run):
    _, _, messages = beating_run
    parents = {}
    for _, channel, _, decoded in messages:
        if channel.topic == TRANSFORMS_TOPIC:
            for tf in decoded.transforms:
                parents[tf.child_frame_id] = tf.parent_frame_id
    frames = {e.frame_id for _, c, _, d in messages if c.topic in (MODEL_TOPIC, SCENE_TOPIC)
              for e in d.entities}
    assert {"master/link2", "slave/link2", "tissue", WORLD_FRAME} <= frames
    for frame in frames:
        seen = [frame]
        while seen[-1] != WORLD_FRAME:
            assert seen[-1] in parents, f"{frame}: no transform from {seen[-1]}"
            seen.append(parents[seen[-1]])
            assert len(seen) < 20


def test_transforms_compose_to_mujocos_body_poses(beating_run):
    """Chaining the logged parent->child transforms (x, y, z, w) gives MuJoCo's xpos/xquat.

    Both come from the same doubles (the run's own compiled model, not model.xml,
    whose 6 printed digits move bodies by ~1e-6 m) through a few quaternion products: 1e-12.
    """
    _, scenario, messages = beating_run
    model = build_plant(scenario).model
    data = mujoco.MjData(model)
    poses = {m.log_time: d for _, c, m, d in messages if c.topic == POSE_TOPIC}
    last = [(m.log_time, d) for _, c, m, d in messages if c.topic == TRANSFORMS_TOPIC][-1]
    stamp, transforms = last
    data.qpos[:] = poses[stamp]["qpos"]
    mujoco.mj_kinematics(model, data)
    local = {tf.child_frame_id: (tf.parent_frame_id, (tf.translation.x, tf.translation.y, tf.translation.z),
                                 (tf.rotation.w, tf.rotation.x, tf.rotation.y, tf.rotation.z))
             for tf in transforms.transforms}

    def world(frame):
        if frame == WORLD_FRAME:
            return (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)
        parent, p, q = local[frame]
        pp, pq = world(parent)
        return tuple(a + b for a, b in zip(pp, rotate(pq, p))), quaternion_multiply(pq, q)

    for body in range(1, model.nbody):
        position, quaternion = world(model.body(body).name)
        np.testing.assert_allclose(position, data.xpos[body], rtol=0, atol=1e-12)
        np.testing.assert_allclose(quaternion, data.xquat[body], rtol=0, atol=1e-12)


def test_scene_is_built_from_the_compiled_model(odd_arms, tmp_path):
    """Another arm geometry needs no code change: every geom is drawn, capsules at the model's lengths."""
    scenario = dataclasses.replace(odd_arms, simulation=dataclasses.replace(odd_arms.simulation,
                                                                            duration=0.02))
    simulate(scenario, tmp_path, progress=False)
    with open(tmp_path / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[ProtobufDecoderFactory()])
        update = next(d for _, _, _, d in reader.iter_decoded_messages(topics=[MODEL_TOPIC]))
    entities = {e.id: e for e in update.entities}
    model = build_plant(scenario).model
    assert {"master/label", "slave/label", "master/tip_marker", "slave/tip_marker"} <= set(entities)
    capsule, cylinder, box, plane, sphere, ellipsoid = (
        int(getattr(mujoco.mjtGeom, f"mjGEOM_{name}"))
        for name in ("CAPSULE", "CYLINDER", "BOX", "PLANE", "SPHERE", "ELLIPSOID"))
    for body in set(model.geom_bodyid.tolist()):
        entity = entities["model/" + model.body(body).name]
        assert entity.frame_id == model.body(body).name and entity.frame_locked
        geoms = [int(model.geom_type[g]) for g in range(model.ngeom) if model.geom_bodyid[g] == body]
        assert len(entity.cylinders) == sum(g in (capsule, cylinder) for g in geoms)
        assert len(entity.cubes) == sum(g in (box, plane) for g in geoms)
        assert len(entity.spheres) == sum({sphere: 1, ellipsoid: 1, capsule: 2}.get(g, 0) for g in geoms)
    link_lengths = {round(c.size.z, 6) for e in entities.values() for c in e.cylinders if c.size.x < 0.05}
    assert {0.45, 0.6, 0.55, 0.35} <= link_lengths  # the odd arms' l1, l2, not the paper's 0.5




def test_live_view_streams_the_run_over_websocket_on_loopback(tmp_path):
    from websockets.sync.client import connect

    out = tmp_path / "live"
    proc = subprocess.Popen([sys.executable, "-m", "telesurg", "run", "--live", "--port", "0",
                             "--realtime", "2", "--set", "simulation.duration=60", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line, _ = read_line(proc, "live view: ", timeout=30)
        url = line.split()[2]
        assert url.startswith("ws://127.0.0.1:")
        with connect(url, subprotocols=["foxglove.sdk.v1"], open_timeout=10, close_timeout=2) as ws:
            assert ws.subprotocol == "foxglove.sdk.v1"
            channels = {}
            deadline = time.monotonic() + 10
            while (set(FOXGLOVE_SCHEMAS) | {STATE_TOPIC}) - set(channels) and time.monotonic() < deadline:
                frame = ws.recv(timeout=5)
                if isinstance(frame, str):
                    op = json.loads(frame)
                    if op["op"] == "advertise":
                        channels.update({c["topic"]: c for c in op["channels"]})
            assert channels[SCENE_TOPIC]["schemaName"] == "foxglove.SceneUpdate"
            assert channels[TRANSFORMS_TOPIC]["schemaName"] == "foxglove.FrameTransforms"
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": 7, "channelId": channels[STATE_TOPIC]["id"]}]}))
            while True:
                frame = ws.recv(timeout=5)
                if isinstance(frame, bytes) and frame[0] == 0x01:  # message data
                    subscription, _ = struct.unpack_from("<IQ", frame, 1)
                    state = json.loads(frame[13:])
                    break
            assert subscription == 7 and state["t"] >= 0 and len(state["slave"]["q"]) == 2
        proc.terminate()  # stopping the run stops the server
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    assert proc.returncode == 143, err
    assert "run interrupted by SIGTERM" in err and str(out / "run.mcap") in err
    with pytest.raises(OSError):
        with connect(url, subprotocols=["foxglove.sdk.v1"], open_timeout=2):
            pass


def _layout_leaves(node):
    return [node] if isinstance(node, str) else _layout_leaves(node["first"]) + _layout_leaves(node["second"])


def _resolve(message, fields):
    value = message
    for part in re.findall(r"\w+|\[\d+\]", fields):
        value = value[int(part[1:-1])] if part.startswith("[") else value[part]
    return value


def test_shipped_layout_plots_fields_the_state_log_has(beating_run):
    """docs/foxglove_layout.json: every plotted path resolves to a number; the 3D panel shows our topics."""
    from pathlib import Path

    docs = Path(__file__).resolve().parent.parent / "docs"
    layout = json.loads((docs / "foxglove_layout.json").read_text())
    panels = layout["configById"]
    assert sorted(_layout_leaves(layout["layout"])) == sorted(panels)
    _, _, messages = beating_run
    state = next(d for _, c, _, d in messages if c.topic == STATE_TOPIC)
    plotted = [p["value"] for key, cfg in panels.items() if key.startswith("Plot!") for p in cfg["paths"]]
    assert len(plotted) == 2 + 2 + 2 + 4 + 6  # Figs. 4 (two joints), 5, 8, 9
    for path in plotted:
        topic, _, fields = path.partition(".")
        assert "/" + topic.strip("/") == STATE_TOPIC
        assert isinstance(_resolve(state, fields), float), path
    assert set(panels["3D!scene"]["topics"]) == {MODEL_TOPIC, SCENE_TOPIC}
    assert panels["RosOut!events"]["topicToRender"] == EVENTS_TOPIC


@pytest.mark.parametrize("name", ["network", "tissue", "sweep_run"])
def test_the_network_tissue_and_sweep_run_layouts_plot_what_a_run_logs(beating_run, name):
    """Every plotted path of docs/foxglove_<name>_layout.json is a number in a unilateral run's first message."""
    from pathlib import Path

    layout = json.loads((Path(__file__).resolve().parent.parent / "docs" / f"foxglove_{name}_layout.json")
                        .read_text())
    panels = layout["configById"]
    assert sorted(_layout_leaves(layout["layout"])) == sorted(panels)
    _, _, messages = beating_run
    first = {}
    for _, channel, _, decoded in messages:
        first.setdefault(channel.topic, decoded)
    plotted = [p["value"] for key, cfg in panels.items() if key.startswith("Plot!") for p in cfg["paths"]]
    topics = set()
    for path in plotted:
        topic, _, fields = path.partition(".")
        topics.add(topic)
        assert topic in first, path
        assert isinstance(_resolve(first[topic], fields), (int, float)), path
    assert set(panels["3D!scene"]["topics"]) == {MODEL_TOPIC, SCENE_TOPIC}
    wanted = {"network": {STATE_TOPIC, NETWORK_TOPIC}, "tissue": {STATE_TOPIC, TISSUE_TOPIC},
              "sweep_run": {STATE_TOPIC, TISSUE_TOPIC}}[name]
    assert topics == wanted


def test_derived_network_and_tissue_signals_agree_with_the_run(tmp_path):
    """/telesurg/network counts the losses summary.json counts; /telesurg/tissue is |F_e| against the limit."""
    out = tmp_path / "lossy"
    scenario = load_scenario(None, ['channel.preset="satellite"', "channel.send_period=0.05",
                                    "simulation.duration=4", "metrics.force_limit=3"])
    result = simulate(scenario, out, progress=False)
    assert result.status == "ok"
    with open(out / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[JsonDecoderFactory()])
        by_topic = {}
        for _, channel, message, decoded in reader.iter_decoded_messages(
                topics=[STATE_TOPIC, NETWORK_TOPIC, TISSUE_TOPIC]):
            by_topic.setdefault(channel.topic, []).append((message.log_time, decoded))
    state, network, tissue = (by_topic[t] for t in (STATE_TOPIC, NETWORK_TOPIC, TISSUE_TOPIC))
    # at the 3D scene's rate, stamped as the /telesurg/state samples of those steps
    every = scenario.scene_every // scenario.log_every
    assert [t for t, _ in network] == [t for t, _ in tissue] == [t for t, _ in state[:-1:every]]
    summary = result.summary()["network"]
    last = network[-1][1]
    for direction in ("forward", "backward"):
        lost = [m[direction]["lost"] for _, m in network]
        assert lost == sorted(lost) and 0 < lost[-1] <= summary[direction]["lost"]
        assert last[direction]["sent"] == round(last["t"] / 0.001) // 50 + 1  # packets at steps 0, 50, ...
    # the run's own counters at t = duration, where the final sample adds no loss here
    assert summary["forward"]["lost"] - last["forward"]["lost"] <= 1
    for (_, s), (_, d) in zip(state[::every], tissue):
        assert d["force"] == float(np.hypot(*s["tissue_force"]))
        assert d["force_limit"] == 3.0 and d["above_limit"] == float(d["force"] > 3.0)
    assert {d["above_limit"] for _, d in tissue} == {0.0, 1.0}


def test_a_busy_live_port_leaves_an_earlier_log_alone(tmp_path):
    import socket
    import subprocess
    import sys

    out = tmp_path / "run"
    base = [sys.executable, "-m", "telesurg", "run", "--set", "simulation.duration=0.5", "--out", str(out)]
    subprocess.run(base, check=True, capture_output=True, timeout=120)
    before = (out / "run.mcap").read_bytes()
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        proc = subprocess.run([*base, "--live", "--port", str(port)], capture_output=True, text=True,
                              timeout=120)
    assert proc.returncode == 1
    assert "cannot serve on 127.0.0.1" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert (out / "run.mcap").read_bytes() == before


def test_quaternion_helpers_on_random_3d_rotations():
    """Every body here turns about y, so a swapped x/z would pass the run tests; general rotations won't."""
    import mujoco
    import numpy as np

    from telesurg.foxglove_scene import quaternion_multiply, relative_pose, rotate

    rng = np.random.default_rng(5)
    for _ in range(50):
        a, b = (q / np.linalg.norm(q) for q in rng.normal(size=(2, 4)))
        v = rng.normal(size=3)
        m = np.zeros(9)
        mujoco.mju_quat2Mat(m, a)
        np.testing.assert_allclose(rotate(a, v), m.reshape(3, 3) @ v, atol=1e-12)
        ab = np.zeros(4)
        mujoco.mju_mulQuat(ab, a, b)
        np.testing.assert_allclose(quaternion_multiply(a, b), ab, atol=1e-12)
        pa, pb = rng.normal(size=(2, 3))
        position, quaternion = relative_pose(pa, a, pb, ab)  # child = parent composed with b
        np.testing.assert_allclose(np.abs(np.dot(quaternion, b)), 1.0, atol=1e-12)
        np.testing.assert_allclose(np.asarray(pa) + m.reshape(3, 3) @ np.asarray(position), pb, atol=1e-12)


def test_foxglove_quaternion_field_order_survives_a_real_file(tmp_path):
    """MuJoCo w, x, y, z in; Foxglove's protobuf x, y, z, w out, read back from an MCAP file."""
    import foxglove
    from foxglove.channels import FrameTransformsChannel
    from foxglove.messages import FrameTransform, FrameTransforms, Vector3

    from telesurg.foxglove_scene import foxglove_quaternion

    wxyz = (0.5, 0.1, -0.7, 0.5)
    context = foxglove.Context()
    writer = foxglove.open_mcap(tmp_path / "q.mcap", context=context)
    channel = FrameTransformsChannel("/q", context=context)
    channel.log(FrameTransforms(transforms=[FrameTransform(
        parent_frame_id="a", child_frame_id="b", translation=Vector3(x=0, y=0, z=0),
        rotation=foxglove_quaternion(wxyz))]), log_time=0)
    channel.close()
    writer.close()
    with open(tmp_path / "q.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[ProtobufDecoderFactory()])
        (_, _, _, decoded), = list(reader.iter_decoded_messages())
    r = decoded.transforms[0].rotation
    assert (r.x, r.y, r.z, r.w) == (0.1, -0.7, 0.5, 0.5)


def test_force_arrows_draw_the_force_on_each_tip_as_the_video_does(beating_run):
    """F_h at the master tip, -F_e (the tissue's push) at the slave tip: telesurg.force_arrows' convention.

    Each arrow is parallel to its force, FORCE_SCALE m per N, starts where the video's arrow starts
    (the tip ball's surface, the link's radius towards the camera) and has the video's colour.
    """
    from telesurg import force_arrows, render
    from telesurg.foxglove_scene import arm_plane_to_world

    out, scenario, messages = beating_run
    states = {m.log_time: d for _, c, m, d in messages if c.topic == STATE_TOPIC}
    model = build_plant(scenario).model
    bases = {side: tuple(model.body(f"{side}/link1").pos[[0, 2]]) for side in ("master", "slave")}
    tip_radius, link_radius = model.geom("slave/tip").size[0], model.geom("slave/link2").size[0]
    checked = {"operator_force": 0, "tissue_force": 0}
    for _, channel, message, decoded in messages:
        if channel.topic != SCENE_TOPIC:
            continue
        state = states[message.log_time]
        for entity in decoded.entities:
            key = entity.id.removeprefix("forces/")
            if key not in checked or not entity.arrows:
                continue
            side, sign, colour = {"operator_force": ("master", 1.0, force_arrows.OPERATOR_FORCE_COLOUR),
                                  "tissue_force": ("slave", -1.0, force_arrows.TISSUE_FORCE_COLOUR)}[key]
            arrow = entity.arrows[0]
            o = arrow.pose.orientation
            axis = rotate((o.w, o.x, o.y, o.z), (1.0, 0.0, 0.0))  # a Foxglove arrow points along +x
            length = arrow.shaft_length + arrow.head_length
            force = sign * np.asarray(state[key])  # the force on the tip
            drawn = force_arrows.FORCE_SCALE * force
            np.testing.assert_allclose(np.multiply(axis, length), [drawn[0], 0.0, drawn[1]], atol=1e-9)
            tip = arm_plane_to_world(bases[side], state[side]["tip"])
            start, _ = force_arrows.arrow_segment(tip, tip_radius, force, link_radius)
            p = arrow.pose.position
            np.testing.assert_allclose((p.x, p.y, p.z), start, atol=1e-6)
            c = arrow.color
            assert (c.r, c.g, c.b, c.a) == pytest.approx(colour)
            checked[key] += 1
    assert min(checked.values()) > 100
    # The video draws the same forces, in the same colours, from the same module.
    assert render.tip_forces is force_arrows.tip_forces and render.FORCE_SCALE == force_arrows.FORCE_SCALE
    assert (render.OPERATOR_FORCE_COLOUR, render.TISSUE_FORCE_COLOUR) == (
        force_arrows.OPERATOR_FORCE_COLOUR, force_arrows.TISSUE_FORCE_COLOUR)
    on_master, on_slave = force_arrows.tip_forces((1.0, 2.0), (3.0, -4.0))
    assert on_master.tolist() == [1.0, 2.0] and on_slave.tolist() == [-3.0, 4.0]


def test_transforms_from_joints_equal_mujocos_kinematics(odd_plant):
    """The scene's fast path (each body's one joint) against mj_kinematics' poses, on random states.

    Both compose unit quaternions in double precision: 1e-12 covers the rounding of a few
    products; a wrong axis, sign or order would be off by O(1)."""
    from telesurg.foxglove_scene import joint_frames, joint_local_pose, local_pose

    model = odd_plant.model
    frames = joint_frames(model)
    assert frames is not None and len(frames) == model.nbody - 1  # every body has at most one joint
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    for _ in range(20):
        data.qpos[:] = rng.uniform(-3, 3, model.nq)
        mujoco.mj_kinematics(model, data)
        for b, (_, _, kind, address, pos, quat, axis) in enumerate(frames, start=1):
            parent = int(model.body_parentid[b])
            want_p, want_q = local_pose(data.xpos[parent], data.xmat[parent].tolist(), data.xquat[parent],
                                        data.xpos[b], data.xquat[b])
            got_p, got_q = joint_local_pose(kind, data.qpos[address] if kind >= 0 else 0.0, pos, quat, axis)
            np.testing.assert_allclose(got_p, want_p, rtol=0, atol=1e-12)
            sign = 1.0 if np.dot(got_q, want_q) >= 0 else -1.0  # q and -q are one rotation
            np.testing.assert_allclose(got_q, sign * np.asarray(want_q), rtol=0, atol=1e-12)
