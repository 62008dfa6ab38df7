"""Scenario: the TOML file a run is made from, parsed once into frozen configs.

Every key, its unit and its default is listed in the README; the defaults are
the paper's Section 5 values, so an empty scenario is the paper's experiment.
Parsing validates everything at the edge and raises :class:`ScenarioError`
with one line that names the key and says what is allowed.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, get_args, get_origin, get_type_hints

from telesurg.channel import DELAY_TOLERANCE
from telesurg.outputs import short as _short
from telesurg.outputs import short_text as _short_text

#: The derived 3D scene rate stays at or below 50 Hz: smooth, and cheap to log.
DEFAULT_SCENE_PERIOD = 1.0 / 50.0

Integrator = Literal["euler", "rk4", "implicitfast", "implicit"]
Contact = Literal["attached", "unilateral"]


class ScenarioError(ValueError):
    """Bad scenario input: the message names the key and what is allowed."""


def _name(text: str) -> str:
    """A section or key name for a message: as written if short and printable, else shortened repr."""
    return text if len(text) <= 60 and text.isprintable() else _short(text)


def _spec(default: Any, unit: str, *, gt: float | None = None, ge: float | None = None,
          le: float | None = None, length: int | None = None, doc: str = "") -> Any:
    """A config field with its unit, bounds and (for vectors) length."""
    meta = {"unit": unit, "gt": gt, "ge": ge, "le": le, "length": length, "doc": doc}
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class SimulationConfig:
    duration: float = _spec(20.0, "s", gt=0.0, le=1e6, doc="simulated time")
    timestep: float = _spec(0.001, "s", ge=1e-6, le=0.1, doc="physics step")
    integrator: Integrator = _spec("euler", "", doc="MuJoCo integrator")
    log_rate: float = _spec(100.0, "Hz", gt=0.0, doc="rate of /telesurg/state")
    pose_rate: float = _spec(0.0, "Hz", ge=0.0, doc="rate of /telesurg/pose (replay and video); 0: log_rate")
    scene_rate: float = _spec(
        0.0, "Hz", ge=0.0, doc="rate of the Foxglove 3D scene; 0: the fastest <= 50 Hz that divides log_rate")
    gravity: float = _spec(9.81, "m/s^2", ge=0.0, doc="gravity, pointing down")


@dataclass(frozen=True)
class ChannelConfig:
    forward_delay: float = _spec(0.1, "s", ge=0.0, le=1e4, doc="master to slave, T_f")
    backward_delay: float = _spec(0.1, "s", ge=0.0, le=1e4, doc="slave to master, T_b")


@dataclass(frozen=True)
class ControllerConfig:
    lambda_: float = _spec(10.0, "1/s", gt=0.0, doc="lambda in r = q' + lambda q")
    coupling_gain: float = _spec(3.0, "N m s/rad", ge=0.0, doc="K")
    adaptation_gain: float = _spec(0.1, "", ge=0.0, doc="Gamma = value * I")
    theta_hat0: tuple[float, float, float] = _spec(
        (0.4, 0.8, 1.0), "kg m^2", length=3, doc="initial estimate of theta")


@dataclass(frozen=True)
class ArmConfig:
    q0: tuple[float, float] = _spec((0.0, 0.0), "rad", length=2, doc="initial joint angles")
    dq0: tuple[float, float] = _spec((0.0, 0.0), "rad/s", length=2, doc="initial joint speeds")
    m1: float = _spec(2.3, "kg", gt=0.0, doc="point mass at link 1's tip")
    m2: float = _spec(4.6, "kg", gt=0.0, doc="point mass at link 2's tip")
    l1: float = _spec(0.5, "m", gt=0.0, le=5.0, doc="link 1 length")
    l2: float = _spec(0.5, "m", gt=0.0, le=5.0, doc="link 2 length")


@dataclass(frozen=True)
class OperatorConfig:
    stiffness: float = _spec(100.0, "N/m", ge=0.0, doc="K_h")
    damping: float = _spec(2.0, "N s/m", ge=0.0, doc="B_h")
    mass: float = _spec(0.01, "kg", ge=0.0, doc="M_h (0 removes the x'' term)")
    intent_amplitude: float = _spec(5.0, "N", doc="A in F_h* = A sin(omega t) d")
    intent_omega: float = _spec(0.1, "rad/s", ge=0.0, doc="omega of F_h*")
    intent_direction: tuple[float, float] = _spec(
        (1.0, 1.0), "", length=2, doc="d, multiplies each Cartesian component")


@dataclass(frozen=True)
class TissueConfig:
    contact: Contact = _spec("attached", "", doc="contact model, attached is the paper's")
    stiffness: float = _spec(100.76, "N/m", ge=0.0, doc="beta")
    damping: float = _spec(30.76, "N s/m", ge=0.0, doc="alpha")
    relaxation_time: float = _spec(0.06, "s", gt=0.0, doc="gamma")
    active_amplitude: float = _spec(0.1, "N", doc="A_a in a(t) = A_a sin(omega_a t)")
    active_omega: float = _spec(2.0, "rad/s", ge=0.0, doc="omega_a")
    surface_offset: float = _spec(
        0.0, "m", ge=-1.0, le=1.0, doc="unilateral: rest surface above the slave tip's start")
    surface_amplitude: float = _spec(0.005, "m", ge=0.0, le=0.5, doc="unilateral: heart motion amplitude")
    surface_omega: float = _spec(2.0, "rad/s", ge=0.0, doc="unilateral: heart motion frequency")


@dataclass(frozen=True)
class Scenario:
    simulation: SimulationConfig = SimulationConfig()
    channel: ChannelConfig = ChannelConfig()
    controller: ControllerConfig = ControllerConfig()
    master: ArmConfig = ArmConfig(q0=(0.3, 0.2))
    slave: ArmConfig = ArmConfig(q0=(-0.2, 0.5))
    operator: OperatorConfig = OperatorConfig()
    tissue: TissueConfig = TissueConfig()

    @property
    def steps(self) -> int:
        """Number of physics steps in the run."""
        return round(self.simulation.duration / self.simulation.timestep)

    @property
    def log_every(self) -> int:
        """Physics steps between two /telesurg/state messages."""
        return round(1.0 / (self.simulation.log_rate * self.simulation.timestep))

    @property
    def pose_every(self) -> int:
        """Physics steps between two /telesurg/pose messages (pose_rate 0: as /telesurg/state)."""
        rate = self.simulation.pose_rate
        return round(1.0 / (rate * self.simulation.timestep)) if rate else self.log_every

    @property
    def scene_every(self) -> int:
        """Physics steps between two 3D scene updates (telesurg.foxglove_scene).

        scene_rate 0: every n-th log step, n the smallest with a period >= 1/50 s.
        """
        rate = self.simulation.scene_rate
        if rate:
            return round(1.0 / (rate * self.simulation.timestep))
        log_period = self.log_every * self.simulation.timestep
        return self.log_every * max(1, math.ceil(DEFAULT_SCENE_PERIOD / log_period - 1e-9))

    def delay_steps(self, which: Literal["forward", "backward"]) -> int:
        return round(getattr(self.channel, f"{which}_delay") / self.simulation.timestep)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The resolved scenario as TOML-shaped data (keys as written in TOML)."""
        out: dict[str, dict[str, Any]] = {}
        for section in dataclasses.fields(self):
            cfg = getattr(self, section.name)
            out[section.name] = {
                _toml_key(f.name): _plain(getattr(cfg, f.name)) for f in dataclasses.fields(cfg)
            }
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))

    def to_toml(self) -> str:
        lines: list[str] = []
        for section, values in self.to_dict().items():
            lines.append(f"[{section}]")
            lines += [f"{k} = {json.dumps(v)}" for k, v in values.items()]
            lines.append("")
        return "\n".join(lines)


def _toml_key(name: str) -> str:
    return name.rstrip("_")


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def _describe_bounds(meta: Mapping[str, Any]) -> str:
    parts = []
    if meta["gt"] is not None:
        parts.append(f"> {meta['gt']:g}")
    if meta["ge"] is not None:
        parts.append(f">= {meta['ge']:g}")
    if meta["le"] is not None:
        parts.append(f"<= {meta['le']:g}")
    unit = f" {meta['unit']}" if meta["unit"] else ""
    return "a finite number" + (" " + " and ".join(parts) if parts else "") + unit


def _coerce_number(key: str, value: Any, meta: Mapping[str, Any], what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{key}: expected {what}, got {_short(value)}")
    try:
        v = float(value)
    except OverflowError:  # an integer past the float range
        v = math.inf
    ok = math.isfinite(v)
    ok = ok and (meta["gt"] is None or v > meta["gt"])
    ok = ok and (meta["ge"] is None or v >= meta["ge"])
    ok = ok and (meta["le"] is None or v <= meta["le"])
    if not ok:
        raise ScenarioError(f"{key} = {_short(value)}: must be {what}")
    return v


def _coerce(key: str, value: Any, hint: Any, meta: Mapping[str, Any]) -> Any:
    """Check one TOML value against its field's type and bounds."""
    if get_origin(hint) is Literal:
        allowed = get_args(hint)
        if value not in allowed:
            raise ScenarioError(
                f"{key} = {_short(value)}: allowed values are {', '.join(map(repr, allowed))}")
        return value
    if hint is float:
        return _coerce_number(key, value, meta, _describe_bounds(meta))
    if get_origin(hint) is tuple:
        n = meta["length"]
        what = f"a list of {n} finite numbers" + (f" ({meta['unit']})" if meta["unit"] else "")
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise ScenarioError(f"{key} = {_short(value)}: expected {what}")
        return tuple(_coerce_number(key, v, {**meta, "gt": None, "ge": None, "le": None}, what)
                     for v in value)
    raise TypeError(f"unsupported config type {hint!r} for {key}")  # a bug, not bad input


def _build_section(name: str, base: Any, values: Any) -> Any:
    if not isinstance(values, Mapping):
        raise ScenarioError(f"[{name}]: expected a table of keys, got {_short(values)}")
    hints = get_type_hints(type(base))
    by_key = {_toml_key(f.name): f for f in dataclasses.fields(base)}
    changes = {}
    for key, value in values.items():
        f = by_key.get(key)
        if f is None:
            raise ScenarioError(f"{name}.{_name(key)}: unknown key; allowed keys are {', '.join(by_key)}")
        changes[f.name] = _coerce(f"{name}.{key}", value, hints[f.name], f.metadata)
    return dataclasses.replace(base, **changes)


def _check_whole_steps(key: str, seconds: float, timestep: float) -> None:
    steps = seconds / timestep
    n = round(steps) if math.isfinite(steps) else 0  # a subnormal rate's period overflows to inf
    if not math.isfinite(steps) or abs(n * timestep - seconds) > DELAY_TOLERANCE:
        raise ScenarioError(
            f"{key} = {seconds!r}: must be a whole number of timesteps "
            f"({timestep!r} s) to within {DELAY_TOLERANCE:g} s")


def _check_consistency(s: Scenario) -> None:
    dt = s.simulation.timestep
    _check_whole_steps("simulation.duration", s.simulation.duration, dt)
    _check_whole_steps("channel.forward_delay", s.channel.forward_delay, dt)
    _check_whole_steps("channel.backward_delay", s.channel.backward_delay, dt)
    if s.steps < 1:
        raise ScenarioError(f"simulation.duration = {s.simulation.duration!r}: must be at least one "
                            f"timestep ({dt!r} s)")
    for key in ("log_rate", "pose_rate", "scene_rate"):
        rate = getattr(s.simulation, key)
        if key != "log_rate" and rate == 0.0:
            continue  # derived from log_rate
        if rate * dt > 1.0 + 1e-12:
            raise ScenarioError(f"simulation.{key} = {rate!r}: must be <= 1/timestep = {1 / dt:g} Hz")
        _check_whole_steps(f"simulation.{key} (as its period 1/{key})", 1.0 / rate, dt)


def scenario_from_dict(data: Mapping[str, Any]) -> Scenario:
    """Build and validate a scenario from TOML-shaped data (missing keys take defaults)."""
    base = Scenario()
    sections = {f.name: f for f in dataclasses.fields(base)}
    changes = {}
    for name, values in data.items():
        if name not in sections:
            raise ScenarioError(
                f"[{_name(name)}]: unknown section; allowed sections are {', '.join(sections)}")
        changes[name] = _build_section(name, getattr(base, name), values)
    scenario = dataclasses.replace(base, **changes)
    _check_consistency(scenario)
    return scenario


def parse_override(text: str) -> tuple[str, str, Any]:
    """Parse ``section.key=value``; value is TOML, or a bare string if it is not."""
    name, sep, raw = text.partition("=")
    section, dot, key = name.strip().partition(".")
    if not sep or not dot or not section or not key:
        raise ScenarioError(
            f"--set {_short(text)}: expected section.key=value, e.g. channel.forward_delay=0.5")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except (tomllib.TOMLDecodeError, ValueError, RecursionError):  # not TOML: a bare string
        value = raw.strip()
    return section, key.strip(), value


MAX_SCENARIO_BYTES = 1 << 20  # a scenario file is a few kB; anything past 1 MiB is not one
_MCAP_MAGIC = b"\x89MCAP"


def _read_scenario_text(p: Path) -> str:
    """The text of a scenario file; ScenarioError (one line) for anything that is not a readable one.

    Refuses what is not a regular file before opening it (a FIFO would block,
    /dev/zero never end), and an MCAP log with a hint to use --from. A UTF-8
    byte order mark is accepted and dropped.
    """
    import os
    import stat

    try:
        info = os.stat(p)
        if stat.S_ISDIR(info.st_mode):
            raise ScenarioError(f"{p}: is a directory, expected a .toml scenario file")
        if not stat.S_ISREG(info.st_mode):
            kind = ("a FIFO" if stat.S_ISFIFO(info.st_mode) else "a socket" if stat.S_ISSOCK(info.st_mode)
                    else "a device" if stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode)
                    else "not a regular file")
            raise ScenarioError(f"{p}: is {kind}, expected a .toml scenario file")
        if info.st_size > MAX_SCENARIO_BYTES:
            raise ScenarioError(f"{p}: {info.st_size:,} bytes, too large for a scenario file "
                                f"(at most {MAX_SCENARIO_BYTES:,})")
        with open(p, "rb") as f:
            raw = f.read(MAX_SCENARIO_BYTES + 1)
    except FileNotFoundError:
        raise ScenarioError(f"{p}: no such scenario file") from None
    except OSError as exc:  # ELOOP, EACCES, ENAMETOOLONG, EISDIR, ...
        raise ScenarioError(f"{p}: cannot read it ({exc.strerror or type(exc).__name__})") from None
    if raw.startswith(_MCAP_MAGIC):
        raise ScenarioError(f"{p}: is an MCAP log, not a scenario file; to use the scenario it was "
                            f"run with, give --from {p}")
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise ScenarioError(f"{p}: is UTF-16 text (it starts with a UTF-16 byte order mark); "
                            "save it as UTF-8")
    try:
        return raw.decode("utf-8-sig")  # drops a UTF-8 byte order mark
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{p}: not a UTF-8 text file (byte {exc.start} is not UTF-8)") from None


def load_scenario(path: str | Path | None = None, overrides: list[str] = ()) -> Scenario:
    """Read a scenario file (or the defaults when path is None) and apply overrides."""
    data: dict[str, Any] = {}
    if path is not None:
        p = Path(path)
        text = _read_scenario_text(p)
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ScenarioError(f"{p}: malformed TOML: {_short_text(str(exc), 200)}") from None
        except (ValueError, RecursionError) as exc:  # a 5000-digit integer, thousands of nested arrays
            reason = _short_text(str(exc) or type(exc).__name__, 200)
            raise ScenarioError(f"{p}: malformed TOML: {reason}") from None
    return scenario_from_dict(with_overrides(data, overrides))


def with_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """TOML-shaped data with each ``section.key=value`` override written in (in place)."""
    for text in overrides:
        section, key, value = parse_override(text)
        table = data.setdefault(section, {})
        if not isinstance(table, dict):
            raise ScenarioError(f"[{_name(section)}]: expected a table of keys, got {_short(table)}")
        table[key] = value
    return data


def reference_rows() -> list[tuple[str, str, str, str, str]]:
    """(section, key, default, unit, meaning) for every key: the README's table."""
    rows = []
    base = Scenario()
    for section in dataclasses.fields(base):
        cfg = getattr(base, section.name)
        hints = get_type_hints(type(cfg))
        for f in dataclasses.fields(cfg):
            default = json.dumps(_plain(getattr(cfg, f.name)))
            doc = f.metadata["doc"]
            if get_origin(hints[f.name]) is Literal:
                doc += ": " + ", ".join(f'"{a}"' for a in get_args(hints[f.name]))
            rows.append((section.name, _toml_key(f.name), default, f.metadata["unit"], doc))
    return rows


def reference_table() -> str:
    """The README's scenario reference, as a Markdown table."""
    lines = ["| key | default | unit | meaning |", "|---|---|---|---|"]
    for section, key, default, unit, doc in reference_rows():
        lines.append(f"| `{section}.{key}` | `{default}` | {unit} | {doc} |")
    return "\n".join(lines)
