"""A person at the master: commands from Foxglove, over the live WebSocket, set the operator's intent.

``telesurg run --live --realtime --operator foxglove`` serves the run as
``--live`` does and also accepts client publishing (Foxglove WebSocket
capability ``clientPublish``, JSON) on :data:`COMMAND_TOPIC`. A command sets
the intent F* of the operator's impedance, whose equations stay in one place
(:func:`telesurg.operator.impedance_force`)::

    F_h = F* - (K_h (x - x_home) + B_h x' + M_h x''),   F* = K_h (x_target - x_home) + F_cmd

x_target starts at x_home and F_cmd at zero, so with no command the hand
holds the master where it started. Commands (JSON objects; a vector is
(horizontal, vertical) in the master's plane, or on an MJCF master also
(x, y, z) in world axes):

- Foxglove's Teleop panel, ``geometry_msgs/Twist``: ``linear.x`` (horizontal)
  and ``linear.z`` (vertical) in m/s move x_target for :data:`VELOCITY_HOLD`
  wall seconds (the panel repeats the message while a button is held);
  ``linear.y`` moves it sideways on an MJCF master (then the velocity is
  [x, y, z]); ``angular`` must be 0 (the handle's orientation is the hand's own);
- a Publish panel: ``{"target": [dx, dy]}`` (m from x_home),
  ``{"force": [fx, fy]}`` (N, F_cmd, held until changed) or
  ``{"velocity": [vx, vy], "hold": s}`` (m/s for hold sim seconds), any of them
  together; ``{"clutch": true}`` presses the console's pedal and
  ``{"clutch": false}`` releases it (task-space laws, MODELS.md 8: the pedal is
  pressed while this or ``teleop.clutch`` says so). Keys ``t``, ``step`` and
  ``from`` (what the logged commands carry) are ignored.

A command takes effect at the next physics step and is logged there on
:data:`COMMAND_TOPIC` with that step and its sim time, as it was applied (a
Twist as the velocity and hold it became), so ``telesurg run --from RUN.mcap``
replays the session with no person: the same commands at the same steps, the
same /telesurg/state byte for byte. A command that is not one of the above, or
is out of range (:data:`MAX_TARGET`, :data:`MAX_FORCE`, :data:`MAX_SPEED`,
:data:`MAX_HOLD`), is dropped and counted; the first drop is one event on
/telesurg/events, the count is in summary.json. Nothing a client sends stops
the run.

The operator is a Python component (the native engine compiles only the
built-in intents), so such a run is on the python engine.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections import deque
from pathlib import Path
from typing import Any

import orjson
from foxglove.websocket import ServerListener

from telesurg import operator as operator_kernels
from telesurg.operator import HOME_X, impedance_force

COMMAND_TOPIC = "/telesurg/operator_cmd"
COMMAND_SCHEMA_NAME = "telesurg.OperatorCommand"
OPERATOR_TOPIC = "/telesurg/operator"
OPERATOR_SCHEMA_NAME = "telesurg.Operator"
#: MCAP metadata record naming a session's command source (``telesurg run --from`` looks for it).
METADATA_NAME = "operator"

MAX_TARGET = 0.3  # m, |x_target - x_home| per component
MAX_FORCE = 50.0  # N, |F_cmd| per component
MAX_SPEED = 0.5  # m/s, per component
MAX_HOLD = 10.0  # s of sim time a velocity command may last
VELOCITY_HOLD = 0.3  # s of wall time a Teleop (Twist) velocity lasts
MAX_MESSAGE = 4096  # bytes
MAX_WAITING = 1000  # commands received and not yet applied: more are dropped (a flood)
IGNORED_KEYS = frozenset({"t", "step", "from"})
COMMAND_KEYS = ("target", "force", "velocity", "clutch")
VECTORS = ("target", "force", "velocity")


class CommandError(ValueError):
    """A command that is dropped; the message says why, in a few words."""


class TeleopError(ValueError):
    """A session that cannot run as asked (the CLI's exit 2)."""


def _vec(what: str) -> dict:
    return {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 3, "description": what}


COMMAND_SCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": COMMAND_SCHEMA_NAME,
    "description": "A command to the operator at the master; logged with the step it took effect at",
    "type": "object",
    "properties": {
        "t": {"type": "number", "description": "logged: sim time it took effect, s (ignored when sent)"},
        "step": {"type": "integer", "description": "logged: physics step it took effect at (ignored when sent)"},
        "target": _vec(f"x_target - x_home, m, |each| <= {MAX_TARGET:g}"),
        "force": _vec(f"F_cmd added to the intent, N, |each| <= {MAX_FORCE:g}"),
        "velocity": _vec(f"x_target moves at this, m/s, |each| <= {MAX_SPEED:g}"),
        "hold": {"type": "number", "description": f"how long the velocity lasts, s of sim time, <= {MAX_HOLD:g}"},
        "clutch": {"type": "boolean", "description": "the console's pedal: true pressed (task-space laws)"},
        "from": {"type": "string", "description": "logged: 'twist' (Teleop panel) or 'command'"},
    },
}

OPERATOR_SCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": OPERATOR_SCHEMA_NAME,
    "description": "The commanded operator's intent, at the rate of /telesurg/state",
    "type": "object",
    "properties": {
        "t": {"type": "number", "description": "sim time, s"},
        "target": _vec("x_target in the master's plane from its shoulder (as master.tip), m"),
        "velocity": _vec("x_target's velocity now, m/s"),
        "force": _vec("F_cmd, N"),
        "intent": _vec("F* = K_h (x_target - x_home) + F_cmd, N"),
    },
    "required": ["t", "target", "velocity", "force", "intent"],
}


# -- commands ---------------------------------------------------------------------------------

def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise CommandError(f"{name} is not a number")
    try:
        v = float(value)
    except OverflowError:
        raise CommandError(f"{name} is out of range") from None
    if not math.isfinite(v):
        raise CommandError(f"{name} is not finite")
    return v


def _pair(name: str, value: Any, limit: float, unit: str) -> list[float]:
    if not isinstance(value, list) or len(value) not in (2, 3):
        raise CommandError(f"{name} is not [horizontal, vertical] or [x, y, z]")
    pair = [_number(f"{name}[{i}]", v) for i, v in enumerate(value)]
    for i, v in enumerate(pair):
        if abs(v) > limit:
            raise CommandError(f"{name}[{i}] = {v:g}: more than {limit:g} {unit}")
    return pair


def _twist(message: dict, hold: float) -> dict:
    parts = {}
    for part in ("linear", "angular"):
        value = message.get(part, {})
        if not isinstance(value, dict) or set(value) - {"x", "y", "z"}:
            raise CommandError(f"{part} is not an object of x, y, z")
        parts[part] = {axis: _number(f"{part}.{axis}", value.get(axis, 0.0)) for axis in "xyz"}
    for name, value in ((f"angular.{a}", parts["angular"][a]) for a in "xyz"):
        if value != 0.0:
            raise CommandError(f"{name} = {value:g}: the hand's commands move the tip, use linear.x, y and z")
    linear = parts["linear"]
    velocity = [linear["x"], linear["z"]] if linear["y"] == 0.0 else [linear["x"], linear["y"], linear["z"]]
    for name, v in zip(("linear.x", "linear.z") if len(velocity) == 2 else ("linear.x", "linear.y", "linear.z"),
                       velocity):
        if abs(v) > MAX_SPEED:
            raise CommandError(f"{name} = {v:g}: more than {MAX_SPEED:g} m/s")
    return {"velocity": velocity, "hold": hold, "from": "twist"}


def command_from(message: Any, hold: float | None) -> dict:
    """The command a decoded message asks for, as it is applied and logged; CommandError if dropped.

    ``hold``: sim seconds a Twist's velocity (or a velocity without ``hold``) lasts; None when
    every velocity must carry its own (a logged command).
    """
    if not isinstance(message, dict):
        raise CommandError("not a JSON object")
    keys = set(message) - IGNORED_KEYS
    if keys and keys <= {"linear", "angular"}:
        if hold is None:
            raise CommandError("a Twist where a logged command belongs")
        return _twist(message, hold)
    unknown = sorted(keys - {*COMMAND_KEYS, "hold"})
    if unknown:
        raise CommandError(f"unknown key {unknown[0]!r} (target, force, velocity, hold, clutch; or a Twist)"[:120])
    if not keys & set(COMMAND_KEYS):
        raise CommandError("none of target, force, velocity, clutch")
    command: dict[str, Any] = {}
    limits = {"target": (MAX_TARGET, "m"), "force": (MAX_FORCE, "N"), "velocity": (MAX_SPEED, "m/s")}
    for name in VECTORS:
        if name in message:
            command[name] = _pair(name, message[name], *limits[name])
    if "clutch" in message:
        if not isinstance(message["clutch"], bool):
            raise CommandError("clutch is not true or false")
        command["clutch"] = message["clutch"]
    if "hold" in message:
        if "velocity" not in command:
            raise CommandError("hold without a velocity")
        h = _number("hold", message["hold"])
        if not 0.0 <= h <= MAX_HOLD:
            raise CommandError(f"hold = {h:g}: not within 0..{MAX_HOLD:g} s")
        command["hold"] = h
    elif "velocity" in command:
        if hold is None:
            raise CommandError("a logged velocity without its hold")
        command["hold"] = hold
    command["from"] = "twist" if message.get("from") == "twist" else "command"
    return command


def parse_command(data: bytes, hold: float) -> dict:
    """A message's bytes as a command (see :func:`command_from`); CommandError if dropped."""
    if len(data) > MAX_MESSAGE:
        raise CommandError(f"{len(data)} bytes, more than {MAX_MESSAGE}")
    try:
        message = orjson.loads(data)
    except orjson.JSONDecodeError:
        raise CommandError("not JSON") from None
    return command_from(message, hold)


class _Drops:
    """A command source's count of dropped commands and the first one's reason (summary.json)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.dropped = 0
        self.first_drop: str | None = None

    def drop(self, reason: str) -> None:
        with self._lock:
            self.dropped += 1
            if self.first_drop is None:
                self.first_drop = reason


class LiveCommands(_Drops):
    """Commands arriving from the WebSocket server's thread, taken by the simulation's at each step."""

    def __init__(self, hold: float) -> None:
        super().__init__()
        self.hold = hold  # sim seconds a Twist's velocity lasts
        self._inbox: deque[dict] = deque()
        self._notes: deque[str] = deque()

    def offer(self, data: bytes) -> None:
        """Parse and queue one message (any thread); a bad one is dropped and counted."""
        try:
            command = parse_command(data, self.hold)
        except CommandError as exc:
            self.drop(str(exc))
            return
        if len(self._inbox) >= MAX_WAITING:
            self.drop(f"more than {MAX_WAITING} commands waiting for the next step")
            return
        self._inbox.append(command)

    def note(self, text: str) -> None:
        """An event for the simulation's thread to log at the current sim time."""
        self._notes.append(text)

    def take(self, step: int) -> list[dict]:
        """Every command received since the last step, in order (the inbox emptied); ``step`` is not used."""
        inbox = self._inbox
        return [inbox.popleft() for _ in range(len(inbox))] if inbox else []

    def notes(self) -> list[str]:
        """The events noted since the last call, for the simulation's thread to log."""
        notes = self._notes
        return [notes.popleft() for _ in range(len(notes))] if notes else []


class LoggedCommands(_Drops):
    """The commands of a logged session, each at the step it took effect at."""

    def __init__(self, commands: list[tuple[int, dict]]) -> None:
        super().__init__()
        self.count = len(commands)
        self._by_step: dict[int, list[dict]] = {}
        for step, command in commands:
            self._by_step.setdefault(step, []).append(command)

    def take(self, step: int) -> list[dict]:
        """The logged commands that took effect at ``step``, in their order."""
        return self._by_step.pop(step, []) if self._by_step else []

    def notes(self) -> list[str]:
        """No events: a replay notes none of its own (an empty list)."""
        return []


# -- the operator -----------------------------------------------------------------------------

class CommandedOperator:
    """The built-in operator's impedance with its intent from commands (a python-engine operator).

    Called once per physics step k by the loop (``force(t_k, tip, tip_velocity)``):
    first it applies the commands due at k (target, then velocity, then force,
    each logged with k), then moves x_target by a running velocity, then
    returns :func:`telesurg.operator.impedance_force` of F*.
    """

    def __init__(self, scenario, source, channels: dict | None = None) -> None:
        from telesurg.arms.binding import bind

        dt = scenario.simulation.timestep
        self.dim = bind(scenario, "master").dim  # commands are (horizontal, vertical): x and z of an MJCF arm
        packed = operator_kernels.pack(scenario.operator, dt, self.dim)
        self.params, self.state = list(packed.params), list(packed.state)
        self.kh = scenario.operator.stiffness
        self.dt = dt
        self.log_every = scenario.log_every
        self.source = source
        self.channels = channels or {}
        self.event = None  # (t, text, warning) -> None, set by the session
        self.target = [0.0] * self.dim  # x_target - x_home, in the master tip's task space
        self.velocity = [0.0] * self.dim
        self.moving_until = -1  # the first step x_target no longer moves
        self.force_command = [0.0] * self.dim
        self.clutch = False  # the console's pedal as commanded (the loop hands it to a task-space law)
        self.applied = 0
        self._drop_reported = False

    def force(self, t: float, tip, tip_velocity):
        """F_h(k) (N) at the master tip ``tip`` (m), velocity ``tip_velocity`` (m/s), at time t (s).

        Applies the commands due at step k, moves the target by a held velocity, then the built-in
        impedance (telesurg.operator.impedance_force) with the intent K_h (x_target - x_home) plus the
        commanded force; logs the intent on /telesurg/operator at the log rate.
        """
        k = round(t / self.dt)
        commands = self.source.take(k)
        if commands:
            for command in commands:
                self._apply(k, t, command)
        if k < self.moving_until:
            dt = self.dt
            for i in range(self.dim):
                self.target[i] = min(MAX_TARGET, max(-MAX_TARGET, self.target[i] + self.velocity[i] * dt))
        intent = [self.kh * self.target[i] + self.force_command[i] for i in range(self.dim)]
        out = [0.0] * self.dim
        impedance_force(self.params, 0, self.state, 0, list(tip), 0, list(tip_velocity), 0, intent, 0, out, 0)
        if k % self.log_every == 0 and OPERATOR_TOPIC in self.channels:
            moving = k < self.moving_until
            self.channels[OPERATOR_TOPIC].log(orjson.dumps({
                "t": t, "target": [self.state[HOME_X + i] + self.target[i] for i in range(self.dim)],
                "velocity": self.velocity if moving else [0.0] * self.dim, "force": self.force_command,
                "intent": intent}), log_time=round(t * 1e9))
        if self.event is not None:
            self._report(t)
        return tuple(out)

    def _apply(self, k: int, t: float, command: dict) -> None:
        if self.dim == 2 and any(len(command.get(name, ())) == 3 for name in VECTORS):
            self.source.drop("an [x, y, z] vector for planar2, which moves in its plane")
            return
        spatial = lambda values: operator_kernels.spatial(values, self.dim)  # noqa: E731
        if "target" in command:
            self.target = spatial(command["target"])
            self.moving_until = -1
        if "velocity" in command:
            self.velocity = spatial(command["velocity"])
            self.moving_until = k + round(command["hold"] / self.dt)
        if "force" in command:
            self.force_command = spatial(command["force"])
        if "clutch" in command:
            self.clutch = command["clutch"]
        self.applied += 1
        channel = self.channels.get(COMMAND_TOPIC)
        if channel is not None:
            channel.log(orjson.dumps({"t": t, "step": k, **command}), log_time=round(t * 1e9))

    def _report(self, t: float) -> None:
        for text in self.source.notes():
            self.event(t, text, False)
        if not self._drop_reported and self.source.first_drop is not None:
            self._drop_reported = True
            self.event(t, f"operator command dropped: {self.source.first_drop} (later drops are counted in "
                          "summary.json, not logged)", True)


# -- the server side --------------------------------------------------------------------------

class CommandListener(ServerListener):
    """foxglove-sdk ServerListener: client channels on COMMAND_TOPIC feed a LiveCommands.

    The server calls every method of the protocol (subscribe, unsubscribe, ...): those
    not written here are ServerListener's own no-ops.
    """

    def __init__(self, commands: LiveCommands) -> None:
        self.commands = commands
        self._channels: dict[tuple[int, int], tuple[str, str, str]] = {}

    def on_client_advertise(self, client, channel) -> None:
        """Remember a client's channel; note one on COMMAND_TOPIC as an event."""
        try:
            self._channels[(client.id, channel.id)] = (channel.topic, channel.encoding, channel.schema_name)
            if channel.topic == COMMAND_TOPIC:
                self.commands.note(f"operator: client {client.id} publishes {COMMAND_TOPIC} "
                                   f"({channel.schema_name or 'no schema'}, {channel.encoding})")
        except Exception as exc:  # noqa: BLE001 -- nothing a client does may reach the run
            self.commands.drop(f"advertise failed: {type(exc).__name__}")

    def on_client_unadvertise(self, client, client_channel_id: int) -> None:
        """Forget a client's channel."""
        self._channels.pop((client.id, client_channel_id), None)

    def on_message_data(self, client, client_channel_id: int, data: bytes) -> None:
        """Offer a client's JSON message on COMMAND_TOPIC to the commands; drop (and count) anything else."""
        try:
            topic, encoding, _ = self._channels.get((client.id, client_channel_id), (None, None, None))
            if topic is None:
                self.commands.drop(f"channel {client_channel_id} was not advertised")
            elif topic != COMMAND_TOPIC:
                self.commands.drop(f"published on {topic[:60]}, not {COMMAND_TOPIC}")
            elif encoding != "json":
                self.commands.drop(f"encoding {encoding[:20]!r}, not json")
            else:
                self.commands.offer(bytes(data))
        except Exception as exc:  # noqa: BLE001
            self.commands.drop(f"could not be read: {type(exc).__name__}")


class OperatorSession:
    """What a run needs to be driven by commands, live or replayed (telesurg.runner.simulate's ``operator``).

    Build one with :func:`live_session` or :func:`replay_session`.
    """

    def __init__(self, scenario, source, *, live: bool, notice: str, metadata: dict[str, str]) -> None:
        self.scenario = scenario
        self.source = source
        self.live = live
        self.notice = notice
        self._metadata = metadata
        self.component = CommandedOperator(scenario, source)
        self._channels: list = []

    def server_options(self) -> dict:
        """Extra foxglove.start_server arguments: client publishing in JSON, and our listener."""
        if not self.live:
            return {}
        from foxglove.websocket import Capability

        return {"capabilities": [Capability.ClientPublish], "supported_encodings": ["json"],
                "server_listener": CommandListener(self.source)}

    def metadata(self) -> dict[str, dict[str, str]]:
        """The session's MCAP metadata record, under METADATA_NAME (its source and settings)."""
        return {METADATA_NAME: dict(self._metadata)}

    def start(self, context, scene=None) -> None:
        """Open the command and intent channels on the run's context; events go to ``scene`` if any."""
        import foxglove

        channels = {}
        for topic, name, schema in ((COMMAND_TOPIC, COMMAND_SCHEMA_NAME, COMMAND_SCHEMA),
                                    (OPERATOR_TOPIC, OPERATOR_SCHEMA_NAME, OPERATOR_SCHEMA)):
            channels[topic] = foxglove.Channel(topic, message_encoding="json", context=context,
                                               schema=foxglove.Schema(name=name, encoding="jsonschema",
                                                                      data=orjson.dumps(schema)))
        self._channels = list(channels.values())
        self.component.channels = channels
        if scene is not None:
            from foxglove.messages import LogLevel

            def event(t: float, text: str, warning: bool) -> None:
                scene.event(t, text, LogLevel.Warning if warning else LogLevel.Info)

            self.component.event = event
            scene.announce(self.notice)

    def close(self) -> None:
        """Close the command and intent channels."""
        for channel in self._channels:
            channel.close()
        self._channels = []

    def summary(self) -> dict:
        """summary.json's "operator": the session's source, the commands applied and dropped, the first dropped."""
        out = {"source": self._metadata["source"], "commands": self.component.applied,
               "dropped": self.source.dropped}
        if self.source.first_drop is not None:
            out["first_dropped"] = self.source.first_drop
        return out


# -- making sessions --------------------------------------------------------------------------

def _on_python(scenario):
    if scenario.operator.model != "impedance":
        raise TeleopError(f"operator.model = {scenario.operator.model!r}: commands drive the built-in "
                          "impedance operator; leave operator.model at \"impedance\"")
    if scenario.simulation.engine == "python":
        return scenario
    return dataclasses.replace(scenario, simulation=dataclasses.replace(scenario.simulation, engine="python"))


def live_session(scenario, realtime: float) -> tuple[Any, OperatorSession]:
    """(the scenario on the python engine, a session taking commands over the live server)."""
    scenario = _on_python(scenario)
    notice = (f"operator: a person at the master, commands on {COMMAND_TOPIC} from Foxglove's Teleop or Publish "
              "panel through the operator's impedance; on the python engine, which runs the live operator")
    return scenario, OperatorSession(scenario, LiveCommands(VELOCITY_HOLD * realtime), live=True, notice=notice,
                                     metadata={"source": "foxglove", "topic": COMMAND_TOPIC})


def replay_session(scenario, commands: list[tuple[int, dict]], log: Path) -> tuple[Any, OperatorSession]:
    """(the scenario, a session applying a logged session's commands at their steps)."""
    if scenario.simulation.engine != "python":
        raise TeleopError(f"{log} is a session driven by commands, which replay on the python engine: "
                          "drop --set simulation.engine")
    scenario = _on_python(scenario)  # commands after the last step (a shorter --set duration) never apply
    notice = (f"operator: replaying {len(commands)} commands from {log} at the steps they took effect, "
              "on the python engine")
    return scenario, OperatorSession(scenario, LoggedCommands(commands), live=False, notice=notice,
                                     metadata={"source": "replay", "topic": COMMAND_TOPIC})


def logged_session(path: str | Path) -> tuple[dict[str, str] | None, list[tuple[int, dict]]]:
    """(the log's ``operator`` metadata or None, its commands as (step, command)), streamed.

    Raises TeleopError for a session whose commands cannot be replayed as logged.
    """
    from mcap.records import Channel, Message, Metadata
    from mcap.stream_reader import StreamReader

    from telesurg.mcaplog import READ_ERRORS

    path = Path(path)
    found: dict[str, str] | None = None
    channels: dict[int, str] = {}
    commands: list[tuple[int, dict]] = []
    try:
        with open(path, "rb") as f:
            for record in StreamReader(f, validate_crcs=True).records:
                if isinstance(record, Metadata) and record.name == METADATA_NAME:
                    found = dict(record.metadata)
                elif isinstance(record, Channel):
                    channels[record.id] = record.topic
                elif isinstance(record, Message):
                    if found is None:
                        return None, []  # metadata precedes every message: not a session
                    if channels.get(record.channel_id) == COMMAND_TOPIC:
                        commands.append(_logged_command(path, record.data))
    except READ_ERRORS:
        pass  # a torn tail (a killed session): replay the commands before it
    if found is None:
        return None, []
    steps = [step for step, _ in commands]
    if steps != sorted(steps):
        raise TeleopError(f"{path}: {COMMAND_TOPIC} steps are not in order")
    return found, commands


def _logged_command(path: Path, data: bytes) -> tuple[int, dict]:
    try:
        message = orjson.loads(data)
        step = message["step"]
        if isinstance(step, bool) or not isinstance(step, int) or step < 0:
            raise CommandError("step is not a step")
        return step, command_from(message, None)
    except (orjson.JSONDecodeError, KeyError, TypeError, CommandError) as exc:
        raise TeleopError(f"{path}: a {COMMAND_TOPIC} message that cannot be replayed ({exc})") from None


def session_for(scenario, choice: str | None, log: str | Path | None, realtime: float | None):
    """(the scenario to run, an OperatorSession or None) for ``telesurg run``'s --operator and --from.

    ``--operator foxglove``: a live session. No --operator and a --from log made by a
    session: the replay of its commands. Otherwise the scenario's own operator.
    """
    if choice == "foxglove":
        return live_session(scenario, realtime or 1.0)
    if choice is None and log is not None:
        found, commands = logged_session(log)
        if found is not None:
            return replay_session(scenario, commands, Path(log))
    return scenario, None
