"""MCAP log of a run: /telesurg/state as JSON, plus scenario, versions and model.

Writing uses the ``mcap`` package's writer; reading uses its reader and
returns NumPy arrays. A log that cannot be read raises :class:`LogError` with
one line saying why.
"""

from __future__ import annotations

import json
import platform
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

import mujoco
import numpy as np
from mcap.exceptions import McapError
from mcap.records import Attachment, Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from telesurg import __version__
from telesurg.loop import Sample
from telesurg.scenario import Scenario

STATE_TOPIC = "/telesurg/state"
STATE_SCHEMA_NAME = "telesurg.State"
MODEL_ATTACHMENT = "model.xml"


def _vec(n: int, unit: str) -> dict[str, Any]:
    return {"type": "array", "items": {"type": "number"}, "minItems": n, "maxItems": n,
            "description": unit}


_ARM_SCHEMA = {
    "type": "object",
    "properties": {
        "q": _vec(2, "joint angles, rad"),
        "dq": _vec(2, "joint speeds, rad/s"),
        "tau": _vec(2, "joint torques, N m"),
        "theta_hat": _vec(3, "parameter estimate used at t"),
        "tip": _vec(2, "tip in the arm's plane relative to the shoulder, m"),
    },
    "required": ["q", "dq", "tau", "theta_hat", "tip"],
}

STATE_SCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": STATE_SCHEMA_NAME,
    "type": "object",
    "properties": {
        "t": {"type": "number", "description": "sim time, s"},
        "master": _ARM_SCHEMA,
        "slave": _ARM_SCHEMA,
        "operator_force": _vec(2, "F_h at the master tip, N"),
        "tissue_force": _vec(2, "F_e, the slave tip on the tissue, N"),
        "sync_error": _vec(2, "q_master(t - forward_delay) - q_slave(t), rad"),
    },
    "required": ["t", "master", "slave", "operator_force", "tissue_force", "sync_error"],
}


class LogError(RuntimeError):
    """A log file that cannot be read as a telesurg run."""


def versions() -> dict[str, str]:
    return {
        "telesurg": __version__,
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }


def sample_message(s: Sample) -> dict[str, Any]:
    return {
        "t": s.t,
        "master": {"q": s.q_master, "dq": s.dq_master, "tau": s.tau_master,
                   "theta_hat": s.theta_hat_master, "tip": s.tip_master},
        "slave": {"q": s.q_slave, "dq": s.dq_slave, "tau": s.tau_slave,
                  "theta_hat": s.theta_hat_slave, "tip": s.tip_slave},
        "operator_force": s.operator_force,
        "tissue_force": s.tissue_force,
        "sync_error": s.sync_error,
    }


_ARM_JSON = '{"q":[%r,%r],"dq":[%r,%r],"tau":[%r,%r],"theta_hat":[%r,%r,%r],"tip":[%r,%r]}'
_STATE_JSON = ('{"t":%r,"master":' + _ARM_JSON + ',"slave":' + _ARM_JSON +
               ',"operator_force":[%r,%r],"tissue_force":[%r,%r],"sync_error":[%r,%r]}')


def encode_sample(s: Sample) -> bytes:
    """The JSON of :func:`sample_message`, formatted directly (4x faster than json.dumps).

    repr() of a finite float is valid JSON and round-trips exactly; non-finite
    samples are never logged.
    """
    return (_STATE_JSON % (
        s.t, *s.q_master, *s.dq_master, *s.tau_master, *s.theta_hat_master, *s.tip_master,
        *s.q_slave, *s.dq_slave, *s.tau_slave, *s.theta_hat_slave, *s.tip_slave,
        *s.operator_force, *s.tissue_force, *s.sync_error)).encode()


class StateLogWriter:
    """Writes one run's MCAP file. Use as a context manager: the file is finished on exit."""

    def __init__(self, path: str | Path, scenario: Scenario, mjcf: str) -> None:
        self.path = Path(path)
        self._file: BinaryIO = open(self.path, "wb")
        self._writer = Writer(self._file, compression=CompressionType.ZSTD)
        w = self._writer
        w.start(profile="", library=f"telesurg {__version__}")
        schema = w.register_schema(STATE_SCHEMA_NAME, "jsonschema",
                                   json.dumps(STATE_SCHEMA).encode())
        self._state = w.register_channel(STATE_TOPIC, "json", schema)
        w.add_metadata("scenario", {"toml": scenario.to_toml(), "json": scenario.to_json()})
        w.add_metadata("versions", versions())
        w.add_attachment(0, 0, MODEL_ATTACHMENT, "application/xml", mjcf.encode())
        self.messages = 0
        self._closed = False

    def write(self, sample: Sample) -> None:
        stamp = round(sample.t * 1e9)
        data = encode_sample(sample)
        self._writer.add_message(self._state, stamp, data, stamp, sequence=self.messages)
        self.messages += 1

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            try:
                self._writer.finish()
            finally:
                self._file.close()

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
        from telesurg.scenario import scenario_from_dict

        return scenario_from_dict(json.loads(self.metadata["scenario"]["json"]))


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


def read_state_log(run: str | Path) -> StateLog:
    """Read /telesurg/state, metadata and attachments of a run's MCAP.

    Records are streamed in file order, so a file that lost its summary (a
    killed run) still yields every message of its finished chunks.
    """
    path = resolve_log_path(run)
    times: list[float] = []
    columns: dict[str, list] = {}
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
                    if channel.topic != STATE_TOPIC:
                        continue
                    schema = schemas.get(channel.schema_id)
                    if schema is None or schema.name != STATE_SCHEMA_NAME:
                        raise LogError(
                            f"{path}: {STATE_TOPIC} has schema {getattr(schema, 'name', None)!r}, "
                            f"expected {STATE_SCHEMA_NAME!r}")
                    msg = json.loads(record.data)
                    row: dict[str, list] = {}
                    _flatten(msg, row)
                    times.append(float(msg["t"]))
                    for key, value in row.items():
                        columns.setdefault(key, []).append(value[0])
    except LogError:
        raise
    except (McapError, ValueError, KeyError, TypeError, EOFError, OSError) as exc:
        if not times:
            raise LogError(f"{path}: not a readable telesurg MCAP log "
                           f"({type(exc).__name__}: {exc})") from None
        # A truncated tail: keep every complete message before it.
    if not times:
        raise LogError(f"{path}: holds no {STATE_TOPIC} messages")
    fields = {k: np.asarray(v, dtype=float) for k, v in columns.items()}
    return StateLog(np.asarray(times), fields, metadata, attachments)
