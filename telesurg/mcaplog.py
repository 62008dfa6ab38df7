"""MCAP log of a run: /telesurg/state as JSON, plus scenario, versions and model.

Writing uses foxglove-sdk's MCAP writer (Rust: a message costs ~1 us, a
fifth of the pure-Python writer); reading uses the ``mcap`` package's
streaming reader and returns NumPy arrays. A log that cannot be read raises :class:`LogError` with
one line saying why.
"""

from __future__ import annotations

import json
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import foxglove
import numpy as np
import zstandard
from foxglove.mcap import MCAPCompression, MCAPWriteOptions
from mcap.exceptions import McapError
from mcap.records import Attachment, Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from telesurg.engine.rows import PoseEncoder, StateEncoder
from telesurg.layout import TASK_ROW_FIELDS, RowLayout, row_layout
from telesurg.provenance import provenance, scenario_hash
from telesurg.scenario import Scenario

STATE_TOPIC = "/telesurg/state"
STATE_SCHEMA_NAME = "telesurg.State"
POSE_TOPIC = "/telesurg/pose"
POSE_SCHEMA_NAME = "telesurg.Pose"
MODEL_ATTACHMENT = "model.xml"
#: The compiled model itself (mj_saveModel, zstd-compressed: 25 kB, its textures are most of the 1.4 MB):
#: exact, for this MuJoCo version only. model.xml is MuJoCo's MJCF writer's, which prints 6 significant
#: digits (an arm's DH offsets move by ~1e-7 m).
BINARY_ATTACHMENT = "model.mjb.zst"
FLUSH_INTERVAL = 0.5  # s of wall time: at most this much of a killed run's log is lost


def _vec(n: int, unit: str) -> dict[str, Any]:
    return {"type": "array", "items": {"type": "number"}, "minItems": n, "maxItems": n,
            "description": unit}


def _arm_schema(n: int, dim: int, theta: int, quaternion: bool) -> dict[str, Any]:
    tip = ("tip in the arm's plane relative to the shoulder, m" if dim == 2 else
           "tip site relative to the arm's mount, world axes, m")
    schema = {
        "type": "object",
        "properties": {
            "q": _vec(n, "joint angles, rad" if dim == 2 else
                      "joint positions in the arm file's order: rad for a hinge, m for a slide"),
            "dq": _vec(n, "joint speeds, rad/s" if dim == 2 else "joint speeds: rad/s for a hinge, m/s for a slide"),
            "tau": _vec(n, "joint torques, N m" if dim == 2 else "joint torques: N m for a hinge, N for a slide"),
            "theta_hat": _vec(theta, "parameter estimate used at t (adaptive law only)"),
            "tip": _vec(dim, tip),
        },
        "required": ["q", "dq", "tau", "tip"],
    }
    if quaternion:
        schema["properties"]["tip_quaternion"] = _vec(4, "tip orientation in the world, w x y z (MuJoCo order)")
        schema["required"].append("tip_quaternion")
    return schema


def state_schema(row: RowLayout) -> dict[str, Any]:
    """telesurg.State for a run's row: every array as long as the arms and the law make it."""
    (n_m, n_s), (dim_m, dim_s), (th_m, th_s), (quat_m, quat_s) = row.n, row.dim, row.theta, row.quaternion
    schema = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": STATE_SCHEMA_NAME,
        "type": "object",
        "properties": {
            "t": {"type": "number", "description": "sim time, s"},
            "master": _arm_schema(n_m, dim_m, th_m, quat_m),
            "slave": _arm_schema(n_s, dim_s, th_s, quat_s),
            "operator_force": _vec(dim_m, "F_h at the master tip, N"),
            "tissue_force": _vec(dim_s, "F_e, the slave tip on the tissue, N"),
            "sync_error": _vec(n_s, "q_master(s) - q_slave(t), s the send step of the sample the slave holds, rad"),
            "forward_age": {"type": "number", "description": "age of the master sample the slave holds, s"},
            "backward_age": {"type": "number", "description": "age of the slave sample the master holds, s"},
            "active_force": {"type": "number", "description": "the tissue's active force a(t), N"},
            "penetration": {"type": "number", "description": "unilateral contact: surface - tip along the normal, m"},
            "in_contact": {"type": "number", "description": "unilateral contact: 1 in contact, else 0"},
        },
        "required": ["t", "master", "slave", "operator_force", "tissue_force", "sync_error", "forward_age",
                     "backward_age", "active_force"],
    }
    if row.task:
        schema["properties"]["sync_error"] = _vec(3, "the slave tip's tracking error p* - p_s, world axes, m")
        schema["properties"]["task"] = TASK_SCHEMA
        schema["required"].append("task")
    groups: dict[str, dict[str, Any]] = {}
    for name, width in row.law_fields:  # the law's energy book and estimates (docs/MODELS.md section 9)
        group, _, key = name.partition(".")
        doc = law_field_doc(name)
        groups.setdefault(group, {})[key] = {"type": "number", "description": doc} if width == 1 else _vec(width, doc)
    for group, properties in groups.items():
        schema["properties"][group] = {"type": "object", "description": GROUP_DOCS.get(group, ""),
                                       "properties": properties}
        schema["required"].append(group)
    return schema


GROUP_DOCS = {"energy": "the energy book at each side's port (docs/MODELS.md 9.1)",
              "tank": "the energy tanks (docs/MODELS.md 9.3)",
              "mmt": "the slave's environment model and the master's rendering (docs/MODELS.md 9.5)"}


def law_field_doc(name: str) -> str:
    """The description of a law's logged field (telesurg.engine.components.law_fields)."""
    from telesurg.control import LAWS
    from telesurg.engine.components import BOOK_DOCS

    if name in BOOK_DOCS:
        return BOOK_DOCS[name]
    for law in LAWS.values():
        for field, _, _, _, doc in getattr(law, "log_fields", lambda n, dim: [])(1, 3):
            if field == name:
                return doc
    return ""


_TASK_FIELDS = {
    "target": "p*, the slave tip's target from the dVRK mapping, from the slave's mount, m",
    "target_quaternion": "R*, the target orientation, w x y z",
    "orientation_error": "the angle of R_s^T R*, rad",
    "feedback_force": "F_m, the force the master renders at its tip, master frame, N",
    "feedback_error": "F_m + k_f R^T F_e (F_e as the master holds it), N",
    "clutch": "the pedal at the master, 1 pressed",
    "held_clutch": "the pedal in the master sample the slave holds",
    "jaw_target": "q_jaw* = k_g x the held gripper angle, rad",
    "rcm_drift": "distance of the remote centre of motion from the instrument shaft, m",
    "operator_torque": "tau_h, the hand's torque on the handle, N m",
}
TASK_SCHEMA = {
    "type": "object",
    "description": "task-space teleoperation (docs/MODELS.md section 8)",
    "properties": {name: ({"type": "number", "description": doc} if width == 1 else _vec(width, doc))
                   for (name, width), doc in zip(TASK_ROW_FIELDS, _TASK_FIELDS.values())},
}


#: telesurg.State of the paper's arms and law (planar2 both sides, theta_hat of 3): what most logs carry.
STATE_SCHEMA = state_schema(row_layout((2, 2), (2, 2), (3, 3), (False, False), 5))

POSE_SCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": POSE_SCHEMA_NAME,
    "description": "What a replay needs: every joint of the model attached as model.xml",
    "type": "object",
    "properties": {
        "t": {"type": "number", "description": "sim time, s"},
        "qpos": {"type": "array", "items": {"type": "number"},
                 "description": "MjData.qpos of model.xml at t (rad for hinges, m for slides)"},
        "tissue_position": _vec(3, "tissue body position in the world, m"),
        "tissue_quaternion": _vec(4, "tissue body orientation in the world, w x y z (MuJoCo order)"),
    },
    "required": ["t", "qpos", "tissue_position", "tissue_quaternion"],
}


#: What a torn, truncated or corrupted MCAP file raises while it is streamed:
#: the mcap reader's own errors, short reads inside a record (struct.error),
#: the decompressors' (zstandard's ZstdError, lz4's RuntimeError), and a
#: corrupted record length that asks for more memory than there is.
READ_ERRORS = (McapError, ValueError, KeyError, TypeError, EOFError, OSError, struct.error,
               zstandard.ZstdError, RuntimeError, MemoryError, OverflowError)


class LogError(RuntimeError):
    """A log file that cannot be read as a telesurg run."""


def versions() -> dict[str, str]:
    """Package versions, platform and git commit (telesurg.provenance)."""
    return provenance()


class StateLogWriter:
    """Writes one run's MCAP file with foxglove-sdk. As a context manager, finishes it on exit.

    Each writer has its own foxglove Context, so runs in one process (tests,
    sweeps) never see each other's channels.
    """

    def __init__(self, path: str | Path, scenario: Scenario, mjcf: str, context: foxglove.Context | None,
                 encoder: StateEncoder, metadata: dict[str, dict[str, str]] | None = None,
                 binary: bytes | None = None) -> None:
        self.path = Path(path)
        self._encode = encoder.state
        self._encode_pose = PoseEncoder(encoder.row).pose
        self.context = context or foxglove.Context()
        # LZ4 costs a third of zstd's time per message, for files ~1.6x larger (docs/guide/outputs.md);
        # single-threaded compression keeps the second core free for the next run.
        options = MCAPWriteOptions(compression=MCAPCompression.Lz4, compression_threads=0)
        self._writer = foxglove.open_mcap(self.path, allow_overwrite=True, context=self.context,
                                          writer_options=options)
        self._state = foxglove.Channel(
            STATE_TOPIC, message_encoding="json", context=self.context,
            schema=foxglove.Schema(name=STATE_SCHEMA_NAME, encoding="jsonschema",
                                   data=json.dumps(state_schema(encoder.row)).encode()))
        self._pose = foxglove.Channel(
            POSE_TOPIC, message_encoding="json", context=self.context,
            schema=foxglove.Schema(name=POSE_SCHEMA_NAME, encoding="jsonschema",
                                   data=json.dumps(POSE_SCHEMA).encode()))
        self._log_every, self._pose_every = scenario.log_every, scenario.pose_every
        # The SDK's Rust log calls: its Python wrapper only dispatches on the
        # message's type (always bytes here) and costs as much again.
        self._log_state, self._log_pose = self._state.base.log, self._pose.base.log
        self._writer.write_metadata("scenario", {"toml": scenario.to_toml(), "json": scenario.to_json(),
                                                 "sha256": scenario_hash(scenario)})
        self._writer.write_metadata("versions", versions())
        for name, values in (metadata or {}).items():  # e.g. "operator" (telesurg.teleop), before any message
            self._writer.write_metadata(name, values)
        self._writer.attach(log_time=0, create_time=0, name=MODEL_ATTACHMENT,
                            media_type="application/xml", data=mjcf.encode())
        if binary is not None:
            self._writer.attach(log_time=0, create_time=0, name=BINARY_ATTACHMENT,
                                media_type="application/octet-stream", data=binary)
        self.messages = 0
        self._closed = False
        self.flush()  # header, metadata and model on disk before the first step: a killed run keeps them

    def write(self, row: list[float], final: bool = False) -> None:
        """Log what a sampled step's row owes: /telesurg/state and/or /telesurg/pose."""
        stamp = round(row[1] * 1e9)
        step = int(row[0])
        if final or step % self._log_every == 0:
            self._log_state(self._encode(row), stamp, None)
            self.messages += 1
        if final or step % self._pose_every == 0:
            self._log_pose(self._encode_pose(row), stamp, None)

    def flush(self) -> None:
        """End the current chunk and write it out: what a crash can no longer lose."""
        self._writer.flush()
        self._flushed_at = time.perf_counter()

    def flush_if_due(self) -> None:
        """:meth:`flush` if FLUSH_INTERVAL (0.5 s of wall time) has passed since the last flush."""
        if time.perf_counter() - self._flushed_at >= FLUSH_INTERVAL:
            self.flush()

    def close(self) -> None:
        """Close the channels and finish the file (its summary section and footer); idempotent."""
        if not self._closed:
            self._closed = True
            self._state.close()
            self._pose.close()
            self._writer.close()

    def __enter__(self) -> StateLogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class StateLog:
    """/telesurg/state of one run as arrays (time along axis 0)."""

    t: np.ndarray
    fields: dict[str, np.ndarray]  # "master.q", "slave.theta_hat", "sync_error", ...
    metadata: dict[str, dict[str, str]]
    attachments: dict[str, bytes]

    def __getitem__(self, key: str) -> np.ndarray:
        return self.fields[key]

    def scenario(self) -> Scenario:
        """The scenario the run was made with, rebuilt from the log's "scenario" metadata (its JSON).

        Returns
        -------
        telesurg.scenario.Scenario
            The scenario, validated again by this version. A user component it names
            (``"package.module:Class"``) is checked as an import path and never imported: a log is
            data, and reading it runs no code it names (docs/guide/running.md, "Logs are data").

        Raises
        ------
        telesurg.config.ConfigError
            This version refuses it.
        KeyError
            The log has no scenario metadata.
        """
        from telesurg.scenario import scenario_from_dict

        return scenario_from_dict(json.loads(self.metadata["scenario"]["json"]), import_components=False)


def scenario_of(log: StateLog, path: Path) -> Scenario:
    """The scenario a read log was run with; LogError (one line) when it cannot be rebuilt here."""
    from telesurg.outputs import short_text
    from telesurg.scenario import ScenarioError

    try:
        return log.scenario()
    except ScenarioError as exc:  # a value this version refuses (a component is never imported here)
        raise LogError(f"{path}: the scenario it was run with cannot be rebuilt here (a value this "
                       f"version refuses): {short_text(str(exc), 200)}") from None
    except (KeyError, ValueError, TypeError) as exc:
        raise LogError(f"{path}: no readable scenario metadata ({type(exc).__name__}: "
                       f"{short_text(str(exc), 200)})") from None


def resolve_log_path(run: str | Path) -> Path:
    """A run directory (its run.mcap) or an .mcap file."""
    p = Path(run)
    if p.is_dir():
        p = p / "run.mcap"
    if not p.is_file():
        raise LogError(f"{p}: no such log file")
    return p


def _flatten(msg: dict[str, Any], out: dict[str, list], prefix: str = "") -> None:
    for key, value in msg.items():
        if key == "t":
            continue
        name = prefix + key
        if isinstance(value, dict):
            _flatten(value, out, name + ".")
        else:
            out.setdefault(name, []).append(value)


def _read_topic(
    path: Path, topic: str, schema_name: str, on_message: Callable[[dict[str, Any]], None],
) -> tuple[dict[str, dict[str, str]], dict[str, bytes]]:
    """Stream a log's records; call ``on_message`` with each decoded JSON message on ``topic``.

    Returns the file's metadata and attachments. Records are streamed in file
    order, so a file that lost its summary (a killed run) still yields every
    message of its finished chunks; a truncated tail after at least one
    message is dropped silently. Raises LogError when nothing on ``topic``
    can be read.
    """
    count = 0
    metadata: dict[str, dict[str, str]] = {}
    attachments: dict[str, bytes] = {}
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    try:
        with open(path, "rb") as f:
            for record in StreamReader(f, validate_crcs=True).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Metadata):
                    metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Attachment):
                    attachments[record.name] = bytes(record.data)
                elif isinstance(record, Message):
                    channel = channels[record.channel_id]
                    if channel.topic != topic:
                        continue
                    schema = schemas.get(channel.schema_id)
                    if schema is None or schema.name != schema_name:
                        raise LogError(
                            f"{path}: {topic} has schema {getattr(schema, 'name', None)!r}, "
                            f"expected {schema_name!r}")
                    on_message(json.loads(record.data))
                    count += 1
    except LogError:
        raise
    except READ_ERRORS as exc:
        if not count:
            raise LogError(f"{path}: not a readable telesurg MCAP log "
                           f"({type(exc).__name__}: {exc})") from None
        # A truncated tail: keep every complete message before it.
    if not count:
        raise LogError(f"{path}: holds no {topic} messages")
    return metadata, attachments


def read_state_log(run: str | Path) -> StateLog:
    """Read /telesurg/state, metadata and attachments of a run's MCAP.

    Records are streamed in file order, so a file that lost its summary (a
    killed run) still yields every message of its finished chunks.
    """
    path = resolve_log_path(run)
    times: list[float] = []
    columns: dict[str, list] = {}

    def collect(msg: dict[str, Any]) -> None:
        row: dict[str, list] = {}
        _flatten(msg, row)
        times.append(float(msg["t"]))
        for key, value in row.items():
            columns.setdefault(key, []).append(value[0])

    metadata, attachments = _read_topic(path, STATE_TOPIC, STATE_SCHEMA_NAME, collect)
    missing = [k for k in _STATE_FIELDS if k not in columns]
    ragged = [k for k, v in columns.items() if len(v) != len(times)]
    if missing or ragged:
        raise LogError(f"{path}: malformed {STATE_TOPIC} messages (" + (
            f"no {', '.join(missing[:3])}" if missing else f"{ragged[0]} missing from some") + ")")
    try:
        fields = {k: np.asarray(v, dtype=float) for k, v in columns.items()}
    except (ValueError, TypeError) as exc:  # ragged vectors, strings where numbers belong
        raise LogError(f"{path}: malformed {STATE_TOPIC} messages ({str(exc)[:120]})") from None
    return StateLog(np.asarray(times), fields, metadata, attachments)


#: The fields every /telesurg/state message has had, as read_state_log flattens them ("master.q", ...);
#: later additions (forward_age, ...) are read when present, so older logs still read.
_STATE_FIELDS = tuple(
    f"{name}.{key}" if sub else name
    for name, spec in STATE_SCHEMA["properties"].items()
    if name in ("master", "slave", "operator_force", "tissue_force", "sync_error")
    for sub in [spec.get("type") == "object"]
    for key in (spec["required"] if sub else [None]))


@dataclass(frozen=True)
class PoseLog:
    """/telesurg/pose of one run as arrays (time along axis 0): what a replay needs."""

    t: np.ndarray  # (n,) s
    qpos: np.ndarray  # (n, nq) MjData.qpos of the attached model
    tissue_position: np.ndarray  # (n, 3) m, world
    tissue_quaternion: np.ndarray  # (n, 4) w, x, y, z
    metadata: dict[str, dict[str, str]]
    attachments: dict[str, bytes]

    def model_xml(self) -> str:
        """The compiled model the run used (attachment model.xml)."""
        if MODEL_ATTACHMENT not in self.attachments:
            raise LogError(f"log has no {MODEL_ATTACHMENT} attachment")
        return self.attachments[MODEL_ATTACHMENT].decode()

    def model(self):
        """The run's MjModel: the exact binary (model.mjb) when this MuJoCo wrote it, else model.xml's."""
        return logged_model(self.attachments, self.metadata)


def model_binary(model) -> bytes:
    """A compiled model as MuJoCo's binary (mj_saveModel into memory), zstd-compressed."""
    import mujoco

    buffer = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buffer)
    return zstandard.ZstdCompressor(level=9).compress(buffer.tobytes())


def logged_model(attachments: dict[str, bytes], metadata: dict[str, dict[str, str]]):
    """The MjModel a log was run with: model.mjb if its MuJoCo version is this one, else model.xml."""
    import tempfile

    import mujoco

    written_by = metadata.get("versions", {}).get("mujoco")
    if BINARY_ATTACHMENT in attachments and written_by == mujoco.__version__:
        with tempfile.NamedTemporaryFile(suffix=".mjb") as f:
            f.write(zstandard.ZstdDecompressor().decompress(attachments[BINARY_ATTACHMENT]))
            f.flush()
            return mujoco.MjModel.from_binary_path(f.name)
    if MODEL_ATTACHMENT not in attachments:
        raise LogError(f"log has no {MODEL_ATTACHMENT} attachment")
    return mujoco.MjModel.from_xml_string(attachments[MODEL_ATTACHMENT].decode())


def read_pose_log(run: str | Path) -> PoseLog:
    """Read /telesurg/pose, metadata and attachments of a run's MCAP (streamed like read_state_log)."""
    path = resolve_log_path(run)
    rows: list[tuple[float, list[float], list[float], list[float]]] = []

    def collect(msg: dict[str, Any]) -> None:
        rows.append((float(msg["t"]), msg["qpos"], msg["tissue_position"], msg["tissue_quaternion"]))

    metadata, attachments = _read_topic(path, POSE_TOPIC, POSE_SCHEMA_NAME, collect)
    try:
        t, qpos, position, quaternion = (np.asarray(column, dtype=float) for column in zip(*rows))
    except ValueError as exc:  # ragged rows
        raise LogError(f"{path}: malformed {POSE_TOPIC} messages ({exc})") from None
    return PoseLog(t, qpos, position, quaternion, metadata, attachments)
