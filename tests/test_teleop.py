"""A person at the master (telesurg.teleop): commands over a real WebSocket, logged, replayed byte for byte."""

from __future__ import annotations

import hashlib
import json
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import orjson
import pytest
from _cli import cli, one_line, read_line
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory

from telesurg.foxglove_scene import EVENTS_TOPIC
from telesurg.library import resolve
from telesurg.mcaplog import STATE_TOPIC, read_state_log
from telesurg.runner import simulate
from telesurg.scenario import load_scenario
from telesurg.teleop import (
    COMMAND_SCHEMA_NAME,
    COMMAND_TOPIC,
    MAX_MESSAGE,
    OPERATOR_TOPIC,
    CommandError,
    logged_session,
    parse_command,
    replay_session,
)

# The README's session, scenarios/teleop.toml: the paper's adaptive law regulates both arms towards
# q = 0, against the hand, so P+d coupling with exact gravity compensation, the arms starting alike,
# the tissue 5 cm under the slave.
TELEOP = resolve("teleop")
TWIST_ZERO = {"linear": {"x": 0.0, "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": 0.0}}


def twist(**linear):
    return {**TWIST_ZERO, "linear": {**TWIST_ZERO["linear"], **linear}}


# -- commands -------------------------------------------------------------------------------------

@pytest.mark.parametrize("message, command", [
    ({"target": [0.05, -0.02]}, {"target": [0.05, -0.02], "from": "command"}),
    ({"force": [1, -2.5]}, {"force": [1.0, -2.5], "from": "command"}),
    ({"velocity": [0.0, 0.1]}, {"velocity": [0.0, 0.1], "hold": 0.6, "from": "command"}),
    ({"velocity": [0.1, 0.0], "hold": 2}, {"velocity": [0.1, 0.0], "hold": 2.0, "from": "command"}),
    ({"target": [0, 0], "force": [0, 0], "t": 3, "step": 9, "from": "x"},
     {"target": [0.0, 0.0], "force": [0.0, 0.0], "from": "command"}),
    (twist(x=0.05), {"velocity": [0.05, 0.0], "hold": 0.6, "from": "twist"}),
    (twist(z=-0.5), {"velocity": [0.0, -0.5], "hold": 0.6, "from": "twist"}),
    ({"linear": {"z": 0.2}}, {"velocity": [0.0, 0.2], "hold": 0.6, "from": "twist"}),
])
def test_a_command_is_read_as_it_will_be_applied_and_logged(message, command):
    assert parse_command(orjson.dumps(message), hold=0.6) == command


@pytest.mark.parametrize("data, reason", [
    (b"not json", "not JSON"),
    (b"[0.1, 0.2]", "not a JSON object"),
    (b'{"target": [0.1, NaN]}', "not JSON"),
    (b"x" * (MAX_MESSAGE + 1), "bytes"),
    (b"{}", "none of target"),
    (b'{"t": 1}', "none of target"),
    (b'{"position": [0, 0]}', "unknown key 'position'"),
    (b'{"target": [0.31, 0]}', "target[0] = 0.31: more than 0.3 m"),
    (b'{"target": [0, -1e400]}', "not JSON"),  # orjson refuses what overflows a double
    (b'{"target": [0, 1e308]}', "target[1] = 1e+308: more than 0.3 m"),
    (b'{"target": [0.1]}', "is not [horizontal, vertical] or [x, y, z]"),
    (b'{"target": [0.1, 0, 0, 0]}', "is not [horizontal, vertical] or [x, y, z]"),
    (b'{"clutch": 1}', "clutch is not true or false"),
    (b'{"target": [0.1, "up"]}', "target[1] is not a number"),
    (b'{"target": [true, 0]}', "target[0] is not a number"),
    (b'{"force": [0, 51]}', "more than 50 N"),
    (b'{"velocity": [0.6, 0]}', "more than 0.5 m/s"),
    (b'{"velocity": [0.1, 0], "hold": 11}', "hold = 11"),
    (b'{"velocity": [0.1, 0], "hold": -1}', "hold = -1"),
    (b'{"target": [0, 0], "hold": 1}', "hold without a velocity"),
    (orjson.dumps(twist(x=1.0)), "linear.x = 1: more than 0.5 m/s"),  # the Teleop panel's default value
    (orjson.dumps({**TWIST_ZERO, "angular": {"x": 0, "y": 0, "z": 1}}),
     "angular.z = 1: the hand's commands move the tip"),
    (orjson.dumps(twist(y=0.6)), "linear.y = 0.6: more than 0.5 m/s"),
    (b'{"linear": [1, 2]}', "linear is not an object"),
    (b'{"linear": {"w": 1}}', "linear is not an object"),
])
def test_a_malformed_or_out_of_range_command_is_dropped_with_a_reason(data, reason):
    with pytest.raises(CommandError, match=None) as caught:
        parse_command(data, hold=0.6)
    assert reason in str(caught.value), str(caught.value)


# -- the operator, in process ---------------------------------------------------------------------

def _run(tmp_path, name, overrides, commands, named=None):
    base = load_scenario(named, ['simulation.engine="python"', *overrides])
    scenario, session = replay_session(base, commands, Path("commands"))
    result = simulate(scenario, tmp_path / name, progress=False, operator=session)
    assert result.status == "ok", result.message
    return result, tmp_path / name / "run.mcap"


def _state_bytes(path) -> list[bytes]:
    with open(path, "rb") as f:
        return [m.data for _, _, m in make_reader(f).iter_messages(topics=[STATE_TOPIC])]


def test_with_no_command_the_hand_holds_the_master_where_the_built_in_impedance_does(tmp_path):
    """The same kernel: a commanded operator with nothing commanded is the built-in one with F* = 0."""
    _, commanded = _run(tmp_path, "commanded", ["simulation.duration=2"], [])
    scenario = load_scenario(None, ['simulation.engine="python"', "simulation.duration=2",
                                    "operator.intent_amplitude=0"])
    simulate(scenario, tmp_path / "builtin", progress=False)
    assert _state_bytes(commanded) == _state_bytes(tmp_path / "builtin" / "run.mcap")


def test_target_velocity_and_force_commands_move_the_master(tmp_path):
    """Against the same run with no command: up 5 cm is most of 5 cm up; a velocity and a force push too."""
    duration = ["simulation.duration=5"]
    _, still = _run(tmp_path, "still", duration, [], TELEOP)
    base = read_state_log(still)["master.tip"]
    at = {t: round(t * 100) for t in (1.0, 2.0, 3.0, 5.0)}  # /telesurg/state rows, 100 Hz

    def moved(name, command):
        _, log = _run(tmp_path, name, duration, [(1000, {**command, "from": "command"})], TELEOP)
        return read_state_log(log)["master.tip"] - base

    up = moved("target", {"target": [0.0, 0.05]})
    assert np.all(up[: at[1.0] + 1] == 0.0)  # nothing before the command's step
    # Most of the way up; near full extension the arm yields slowly along itself, so x lags by ~2 cm.
    assert 0.03 < up[at[3.0], 1] < 0.055 and abs(up[at[3.0], 0]) < 0.025
    slow = moved("velocity", {"velocity": [0.0, 0.05], "hold": 1.0})  # the target rises 5 cm over 1 s
    assert 0.0 < slow[at[2.0] - 50, 1] < up[at[2.0] - 50, 1] and 0.03 < slow[at[5.0], 1]
    pushed = moved("force", {"force": [0.0, 5.0]})  # F_cmd = K_h * 5 cm: the same intent as the target
    np.testing.assert_array_equal(pushed, up)


def test_commands_are_logged_at_their_step_and_the_intent_at_the_state_rate(tmp_path):
    commands = [(0, {"force": [0.0, 1.0], "from": "command"}), (250, {"target": [0.01, 0.0], "from": "command"}),
                (250, {"velocity": [0.0, 0.1], "hold": 0.1, "from": "twist"})]
    result, log = _run(tmp_path, "logged", ["simulation.duration=1"], commands)
    assert result.summary()["operator"] == {"source": "replay", "commands": 3, "dropped": 0}
    found, logged = logged_session(log)
    assert found == {"source": "replay", "topic": COMMAND_TOPIC}
    assert logged == commands
    with open(log, "rb") as f:
        intent = [json.loads(m.data) for _, _, m in make_reader(f).iter_messages(topics=[OPERATOR_TOPIC])]
    state = read_state_log(log)
    assert [m["t"] for m in intent] == state.t.tolist()
    home = state["master.tip"][0]
    row = intent[40]  # t = 0.4 s: the velocity ran its 100 steps of 1 ms at 0.1 m/s, steps 250-349
    assert row["target"][0] == home[0] + 0.01 and abs(row["target"][1] - (home[1] + 0.01)) < 1e-12
    assert row["force"] == [0.0, 1.0] and row["velocity"] == [0.0, 0.0]
    assert intent[30]["velocity"] == [0.0, 0.1] and abs(intent[30]["target"][1] - (home[1] + 0.0051)) < 1e-12
    assert intent[20]["target"] == home.tolist() and intent[20]["intent"] == [0.0, 1.0]
    assert row["intent"][0] == 100.0 * 0.01 and abs(row["intent"][1] - (100.0 * 0.01 + 1.0)) < 1e-9


# -- the command line -----------------------------------------------------------------------------

@pytest.mark.parametrize("args, words", [
    (["--operator", "foxglove"], ["--operator foxglove needs --live"]),
    (["--host", "0.0.0.0"], ["--host needs --live"]),
    (["--live", "--host", "not a host"], ["--host", "not an IP address or host name"]),
    (["--live", "--host", "a" * 300], ["not an IP address or host name"]),
    (["--live", "--operator", "foxglove", "--set", 'simulation.engine="python"', "--set",
      'operator.model="telesurg.teleop:CommandedOperator"'], ["operator.model", "impedance"]),
])
def test_bad_operator_and_host_options_exit_2_in_one_line(tmp_path, args, words):
    status, out, err = cli("run", *args, "--out", tmp_path / "run")
    assert status == 2, err
    one_line(err, *words)
    assert not (tmp_path / "run").exists()


def test_an_unknown_operator_is_refused_in_one_line(tmp_path):
    status, _, err = cli("run", "--operator", "joystick", "--out", tmp_path / "run")
    assert status == 2 and len(err.strip().splitlines()) == 1 and "invalid choice: 'joystick'" in err


def test_a_logged_session_replays_on_the_python_engine_only(tmp_path):
    _, log = _run(tmp_path, "session", ["simulation.duration=0.2"], [(10, {"target": [0.0, 0.01]})])
    status, _, err = cli("run", "--from", log, "--set", 'simulation.engine="native"', "--out", tmp_path / "r")
    assert status == 2
    one_line(err, "replay on the python engine")


# -- a real WebSocket client -----------------------------------------------------------------------



def _listening_addresses(port: int) -> set[str]:
    """Local addresses of the TCP sockets listening on port (Linux /proc/net/tcp*; empty elsewhere)."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local, state = line.split()[1], line.split()[3]
            address, _, hex_port = local.partition(":")
            if state == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
                found.add(address)
    return found


class FoxgloveClient:
    """The client side of Foxglove's WebSocket protocol (subprotocol foxglove.sdk.v1), as a test needs it."""

    def __init__(self, ws) -> None:
        self.ws = ws
        self.channels: dict[str, dict] = {}
        self.info = None
        self.received: list[tuple[int, bytes]] = []

    def pump(self, until, timeout: float = 10.0):
        deadline = time.monotonic() + timeout
        while not until():
            frame = self.ws.recv(timeout=max(0.01, deadline - time.monotonic()))
            if isinstance(frame, str):
                op = json.loads(frame)
                if op["op"] == "serverInfo":
                    self.info = op
                elif op["op"] == "advertise":
                    self.channels.update({c["topic"]: c for c in op["channels"]})
            elif frame[0] == 0x01:  # message data: subscription id, log time, payload
                subscription, _ = struct.unpack_from("<IQ", frame, 1)
                self.received.append((subscription, frame[13:]))
            if time.monotonic() > deadline:
                raise TimeoutError

    def advertise(self, channel_id: int, topic: str, schema_name: str) -> None:
        self.ws.send(json.dumps({"op": "advertise", "channels": [
            {"id": channel_id, "topic": topic, "encoding": "json", "schemaName": schema_name}]}))

    def subscribe(self, subscription: int, topic: str) -> None:
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": subscription, "channelId": self.channels[topic]["id"]}]}))

    def publish(self, channel_id: int, message) -> None:
        data = message if isinstance(message, bytes) else json.dumps(message).encode()
        self.ws.send(b"\x01" + struct.pack("<I", channel_id) + data)

    def wait_until_serving(self, attempts: int = 10) -> int:
        """Subscribe to /telesurg/state until its samples flow; the subscription id that gets them.

        foxglove-sdk 0.30.3 may refuse a subscription sent the moment a channel is advertised, so a
        subscription that brings nothing within a second is made again, under a new id.
        """
        for attempt in range(attempts):
            subscription = 100 + attempt
            self.subscribe(subscription, STATE_TOPIC)
            try:
                self.pump(lambda s=subscription: any(sub == s for sub, _ in self.received), timeout=1.0)
                return subscription
            except TimeoutError:
                continue
        raise TimeoutError(f"no {STATE_TOPIC} sample after {attempts} subscriptions")

    def echoed(self, subscription: int) -> list[dict]:
        return [json.loads(data) for s, data in self.received if s == subscription]


def test_a_person_drives_the_master_over_websocket_and_the_replay_matches_byte_for_byte(tmp_path):
    """--live --realtime --operator foxglove: a scripted client publishes as the Teleop and Publish panels do."""
    from websockets.sync.client import connect

    out, replay = tmp_path / "session", tmp_path / "replay"
    proc = subprocess.Popen([sys.executable, "-m", "telesurg", "run", "teleop", "--live", "--port", "0",
                             "--realtime", "2", "--operator", "foxglove", "--set", "simulation.duration=12",
                             "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = read_line(proc, "live view: ", timeout=60)[0].split()[2]
        notice = read_line(proc, "operator: ", timeout=10)[0]
        assert "python engine" in notice and COMMAND_TOPIC in notice
        port = int(url.rsplit(":", 1)[1])
        assert url.startswith("ws://127.0.0.1:")
        assert _listening_addresses(port) in (set(), {"0100007F"})  # 127.0.0.1 only (where /proc tells)
        with connect(url, subprotocols=["foxglove.sdk.v1"], open_timeout=10, close_timeout=2) as ws:
            client = FoxgloveClient(ws)
            client.pump(lambda: client.info is not None and COMMAND_TOPIC in client.channels)
            assert "clientPublish" in client.info["capabilities"] and client.info["supportedEncodings"] == ["json"]
            assert client.channels[COMMAND_TOPIC]["schemaName"] == COMMAND_SCHEMA_NAME
            client.wait_until_serving()
            client.subscribe(1, COMMAND_TOPIC)  # the commands as applied, with their step
            client.advertise(10, COMMAND_TOPIC, COMMAND_SCHEMA_NAME)  # a Publish panel
            client.advertise(11, COMMAND_TOPIC, "geometry_msgs/Twist")  # the Teleop panel
            client.advertise(12, "/somewhere_else", COMMAND_SCHEMA_NAME)
            time.sleep(0.2)
            client.publish(10, {"target": [0.0, 0.05]})
            client.pump(lambda: len(client.echoed(1)) == 1)
            time.sleep(1.0)  # 2 s of sim time: the master rises
            for bad in (b"not json", {"target": [1.0, 0.0]}, {**TWIST_ZERO, "angular": {"z": 1.0}}):
                client.publish(10 if isinstance(bad, bytes) or "target" in bad else 11, bad)
            client.publish(12, {"target": [0.0, 0.0]})
            for _ in range(5):  # a button held down, published at 10 Hz
                client.publish(11, twist(z=-0.05))
                time.sleep(0.1)
            client.pump(lambda: len(client.echoed(1)) == 6)
            echoed = client.echoed(1)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    assert proc.returncode == 0, err
    assert "Callback failed" not in err, err  # every listener callback the server makes exists
    summary = json.loads((out / "summary.json").read_text())
    assert summary["engine"] == "python"
    assert summary["operator"] == {"source": "foxglove", "commands": 6, "dropped": 4, "first_dropped": "not JSON"}

    # What was applied, logged at the steps it took effect at, is what the client saw echoed.
    found, commands = logged_session(out / "run.mcap")
    assert found["source"] == "foxglove"
    assert [{"step": step, **c} for step, c in commands] == [{k: v for k, v in e.items() if k != "t"}
                                                               for e in echoed]
    assert commands[0][1] == {"target": [0.0, 0.05], "from": "command"}
    assert all(c == {"velocity": [0.0, -0.05], "hold": 0.6, "from": "twist"} for _, c in commands[1:])
    with open(out / "run.mcap", "rb") as f:
        events = [d.message for _, c, _, d in make_reader(f, decoder_factories=[ProtobufDecoderFactory()])
                  .iter_decoded_messages(topics=[EVENTS_TOPIC])]
    assert sum("operator command dropped" in e for e in events) == 1
    assert sum(f"publishes {COMMAND_TOPIC}" in e for e in events) == 2

    # The master moved accordingly: against the same run with nobody at the master.
    scenario, still = replay_session(load_scenario(TELEOP, ["simulation.duration=12", 'simulation.engine="python"']),
                                     [], Path("none"))
    simulate(scenario, tmp_path / "still", progress=False, operator=still)
    tip = read_state_log(out)["master.tip"] - read_state_log(tmp_path / "still")["master.tip"]
    up_at, down_at = commands[0][0] // 10, commands[1][0] // 10  # rows of /telesurg/state, every 10 steps
    assert np.all(tip[:up_at + 1] == 0.0)
    assert tip[down_at, 1] > 0.03  # 2 s after "5 cm up": most of the way
    assert tip[down_at + 200, 1] < tip[down_at, 1] - 0.02  # the Teleop's "down" for 1.4 s at 5 cm/s

    # Replayed with no person: the same /telesurg/state, byte for byte.
    status, stdout, err = cli("run", "--from", out / "run.mcap", "--out", replay)
    assert status == 0, err
    assert "operator: 6 commands applied, 0 dropped" in stdout
    live, again = _state_bytes(out / "run.mcap"), _state_bytes(replay / "run.mcap")
    assert len(live) == 1201 and live == again
    assert hashlib.sha256(b"".join(live)).digest() == hashlib.sha256(b"".join(again)).digest()


def test_host_binds_where_asked_and_says_when_that_is_not_loopback(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "telesurg", "run", "--live", "--port", "0", "--host", "0.0.0.0",
                             "--realtime", "4", "--set", "simulation.duration=8", "--out", str(tmp_path / "r")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = read_line(proc, "live view: ", timeout=60)[0]
        assert line.split()[2].startswith("ws://0.0.0.0:") and "not loopback" in line
        port = int(line.split()[2].rsplit(":", 1)[1])
        assert _listening_addresses(port) in (set(), {"00000000"})
    finally:
        proc.terminate()
        proc.communicate(timeout=60)


def test_the_operator_layout_publishes_commands_the_server_accepts_and_plots_what_a_session_logs(tmp_path):
    """docs/foxglove_operator_layout.json: Teleop buttons and Publish messages pass; every plot path resolves."""
    import re

    layout = json.loads((Path(__file__).resolve().parent.parent / "docs" / "foxglove_operator_layout.json")
                        .read_text())
    panels = layout["configById"]
    teleops = [c for k, c in panels.items() if k.startswith("Teleop!")]
    publishes = [c for k, c in panels.items() if k.startswith("Publish!")]
    assert teleops and publishes
    fields = {"linear-x": "x", "linear-z": "z"}
    for config in teleops:
        assert config["topic"] == COMMAND_TOPIC and config["publishRate"] >= 1 / 0.3  # a repeat before the hold ends
        for button in ("upButton", "downButton", "leftButton", "rightButton"):
            field, value = config[button]["field"], config[button]["value"]
            assert field in fields, field  # what Lichtblick's Teleop panel sends, read as the arm's plane
            command = parse_command(orjson.dumps(twist(**{fields[field]: value})), hold=0.3)
            assert command["velocity"] == ([value, 0.0] if field == "linear-x" else [0.0, value])
    for config in publishes:
        assert config["topicName"] == COMMAND_TOPIC and config["datatype"] == COMMAND_SCHEMA_NAME
        parse_command(config["value"].encode(), hold=0.3)
    _, log = _run(tmp_path, "session", ["simulation.duration=0.5"], [(10, {"target": [0.0, 0.01]})])
    first = {}
    with open(log, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages():
            if channel.message_encoding == "json":
                first.setdefault(channel.topic, json.loads(message.data))
    for key, config in panels.items():
        for path in config.get("paths", []) if key.startswith("Plot!") else []:
            topic, _, rest = path["value"].partition(".")
            value = first[topic]
            for part in re.findall(r"\w+|\[\d+\]", rest):
                value = value[int(part[1:-1])] if part.startswith("[") else value[part]
            assert isinstance(value, float), path["value"]


def test_a_flood_of_commands_is_dropped_past_what_waits_for_one_step():
    from telesurg.teleop import MAX_WAITING, LiveCommands

    commands = LiveCommands(hold=0.3)
    for _ in range(MAX_WAITING + 5):
        commands.offer(b'{"force": [0, 1]}')
    assert commands.dropped == 5 and "waiting" in commands.first_drop
    assert len(commands.take(0)) == MAX_WAITING and commands.take(1) == []


def test_a_person_drives_an_mjcf_master_in_3_d_and_works_the_clutch(tmp_path):
    """On a task-space run (MTM to PSM): an [x, y, z] target moves the handle sideways (y), and
    {"clutch": true} / {"clutch": false} press and release the pedal at the steps they apply (the
    slave holds its target meanwhile); the session replays byte for byte from its log."""
    task = ['controller.law="task_pf"', 'master.arm="mtm"', 'slave.arm="psm"', 'simulation.integrator="implicitfast"',
            'tissue.contact="unilateral"', "tissue.surface_offset=-1.0", "simulation.duration=1.5",
            "operator.stiffness=400.0", "operator.damping=10.0", "simulation.log_rate=1000",
            "channel.forward_delay=0.0", "channel.backward_delay=0.0"]
    commands = [(100, {"target": [0.0, 0.03, 0.0], "from": "command"}),
                (600, {"clutch": True, "from": "command"}), (700, {"target": [0.0, 0.0, 0.0], "from": "command"}),
                (1100, {"clutch": False, "from": "command"})]
    result, log = _run(tmp_path, "pedal", task, commands)
    fields = read_state_log(log)
    handle, target, clutch = fields["master.tip"], fields["task.target"], fields["task.clutch"]
    assert handle[590, 1] - handle[0, 1] > 0.02  # sideways: y, which a pair cannot reach
    assert target[590, 1] - target[0, 1] == pytest.approx(0.2 * (handle[590, 1] - handle[0, 1]), abs=1e-12)
    assert np.array_equal(np.flatnonzero(clutch), np.arange(600, 1100))
    assert np.ptp(target[600:1100], axis=0).max() == 0.0 and handle[1090, 1] - handle[0, 1] < 0.01
    assert result.summary()["task"]["clutch_count"] == 1
    # the replay of the logged session is the same run
    logged = logged_session(log)[1]
    _, again = _run(tmp_path, "again", task, logged)
    assert _state_bytes(again) == _state_bytes(log)


def test_an_x_y_z_command_to_planar2_is_dropped_and_counted(tmp_path):
    result, _ = _run(tmp_path, "planar", ["simulation.duration=0.2"],
                     [(10, {"target": [0.0, 0.01, 0.0], "from": "command"})])
    assert result.summary()["operator"]["dropped"] == 1


def test_a_person_works_the_clutch_of_a_task_space_run_over_websocket(tmp_path):
    """A live MTM-to-PSM session: a Publish panel's [x, y, z] target and the Clutch press/release buttons'
    messages reach the run; summary.json counts one press and three commands."""
    from websockets.sync.client import connect

    out = tmp_path / "console"
    proc = subprocess.Popen([sys.executable, "-m", "telesurg", "run", "dvrk-ring-path", "--live", "--port", "0",
                             "--realtime", "1", "--operator", "foxglove", "--set", "simulation.duration=4",
                             "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = read_line(proc, "live view: ", timeout=60)[0].split()[2]
        with connect(url, subprotocols=["foxglove.sdk.v1"], open_timeout=10, close_timeout=2) as ws:
            client = FoxgloveClient(ws)
            client.pump(lambda: client.info is not None and COMMAND_TOPIC in client.channels)
            client.wait_until_serving()
            client.subscribe(1, COMMAND_TOPIC)
            client.advertise(10, COMMAND_TOPIC, COMMAND_SCHEMA_NAME)
            time.sleep(0.2)
            client.publish(10, {"target": [0.0, 0.02, -0.01]})
            time.sleep(0.5)
            client.publish(10, {"clutch": True})
            time.sleep(0.5)
            client.publish(10, {"clutch": False})
            client.pump(lambda: len(client.echoed(1)) == 3)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    assert proc.returncode == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["operator"]["commands"] == 3 and summary["operator"]["dropped"] == 0
    assert summary["task"]["clutch_count"] == 1
    clutch = read_state_log(out)["task.clutch"]
    assert 0 < clutch.sum() < len(clutch)
