"""Property-based fuzzing (Hypothesis) of every input a user hands telesurg.

(a) Any TOML document and any --set list gives a valid scenario or a ScenarioError of one line
    (through the Python API, fast), and exit status 2 with one line and no traceback through the
    real command line (a few, in child processes).
(b) Any byte string given as a log to check, report, render and run --from exits 1 or 2 with one
    line on stderr; a damaged copy of a real log may also be read (exit 0), never a traceback.
    In-process through telesurg.cli.main, so an exception that escapes fails the test; a few in
    child processes.

Derandomized with no example database: CI runs the same examples every time. The seed corpus
(@example) holds the inputs of issue 12's table.
"""

from __future__ import annotations

import json
import math
import os
import random
import string
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from _cli import cli, one_line
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from telesurg.runner import simulate
from telesurg.scenario import Scenario, ScenarioError, load_scenario, reference_rows

FUZZ = settings(derandomize=True, database=None, deadline=None, print_blob=False,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

DEFAULTS = {(section, key): None if default == "derived" else json.loads(default)
            for section, key, default, *_ in reference_rows()}
KEYS = list(DEFAULTS)
SECTIONS = sorted({section for section, _ in KEYS})

# --- (a) scenarios ----------------------------------------------------------------------------------------


def toml_string(text: str) -> str:
    """A TOML basic string (JSON's escapes are all TOML escapes)."""
    return json.dumps(text, ensure_ascii=False)


def toml_key(key: str) -> str:
    bare = key and all(c in string.ascii_letters + string.digits + "_-" for c in key)
    return key if bare else toml_string(key)


def toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) \
            else repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e3, max_value=1e3),
    st.sampled_from([0.0, 0.001, 0.1, 0.5, 1.0, 2.0, 20.0, 1e-300, 1e300, -0.0]),
    st.integers(min_value=-(10 ** 30), max_value=10 ** 30),
    st.integers(min_value=-5, max_value=200),
    st.sampled_from([10 ** 309, -(10 ** 309), 2 ** 63]),  # past the float range
)
WORDS = st.one_of(st.text(max_size=20), st.sampled_from(
    ["euler", "rk4", "implicit", "implicitfast", "attached", "unilateral", "", "x" * 300]))
LEAVES = st.one_of(NUMBERS, WORDS, st.booleans())
VALUES = st.recursive(LEAVES, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=3)), max_leaves=8)
#: Values shaped like the scenario's own: numbers, and lists of 2 or 3 numbers, more often than not.
LIKELY = st.one_of(NUMBERS, st.lists(NUMBERS, min_size=2, max_size=3), VALUES)
KEY_NAMES = st.one_of(st.sampled_from(KEYS), st.sampled_from(KEYS), st.sampled_from(KEYS),
                      st.tuples(st.sampled_from(SECTIONS), st.text(max_size=12)),
                      st.tuples(st.text(max_size=12), st.text(max_size=12)))


def _near(default):
    """Values a user might write for a key whose default is this: the default, scaled, as an int."""
    if default is None:  # derived from other keys
        return NUMBERS
    if isinstance(default, list):
        if not default:
            return st.lists(NUMBERS, max_size=3)
        return st.lists(st.one_of(st.sampled_from(default), NUMBERS), min_size=len(default),
                        max_size=len(default))
    if isinstance(default, dict):  # a free-form parameter table
        return VALUES
    if isinstance(default, bool):
        return st.booleans()
    if isinstance(default, str):
        return st.sampled_from(["euler", "rk4", "implicit", "implicitfast", "attached", "unilateral", "pd",
                                "wave", "passive_pd", "satellite", "fractional", "cardiac", "waypoints",
                                "python", "mod:Class", "no.such.module:Thing"])
    return st.one_of(st.just(default), st.sampled_from([0.5, 2.0, 10.0, 0.1]).map(lambda k: default * k),
                     st.just(int(default)))


def value_for(section: str, key: str):
    """Mostly a plausible value for a known key, else anything."""
    if (section, key) in DEFAULTS:
        return st.one_of(_near(DEFAULTS[section, key]), _near(DEFAULTS[section, key]), LIKELY)
    return LIKELY


@st.composite
def toml_documents(draw) -> bytes:
    """A TOML document: mostly the scenario's sections and keys with any values; sometimes broken."""
    tables: dict[str, dict[str, object]] = {}
    for section, key in draw(st.lists(KEY_NAMES, max_size=8)):
        tables.setdefault(section, {})[key] = draw(value_for(section, key))
    lines = []
    for section, values in tables.items():
        lines.append(f"[{toml_key(section)}]")
        lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in values.items()]
    text = "\n".join(lines) + "\n"
    damage = draw(st.sampled_from(["none"] * 6 + ["insert", "cut", "top-level", "raw"]))
    if damage == "insert":
        i = draw(st.integers(0, len(text)))
        text = text[:i] + draw(st.text(min_size=1, max_size=5)) + text[i:]
    elif damage == "cut":
        text = text[:draw(st.integers(0, len(text)))]
    elif damage == "top-level":
        text = f"{toml_key(draw(st.text(max_size=8)))} = {toml_value(draw(VALUES))}\n" + text
    elif damage == "raw":
        return draw(st.binary(max_size=200))
    return text.encode("utf-8", "surrogatepass")


@st.composite
def set_lists(draw) -> list[str]:
    items = []
    for _ in range(draw(st.integers(0, 5))):
        if draw(st.integers(0, 3)):
            section, key = draw(KEY_NAMES)
            value = draw(value_for(section, key))
            raw = toml_value(value) if draw(st.booleans()) else str(value)
            items.append(f"{section}.{key}={raw}")
        else:
            items.append(draw(st.text(max_size=30)))
    return items


def scenario_or_one_line_error(make) -> Scenario | None:
    """The property: make() returns a Scenario (that round-trips through TOML) or raises
    ScenarioError whose message is one short line; anything else fails."""
    try:
        scenario = make()
    except ScenarioError as exc:
        message = str(exc)
        assert message and len(message.splitlines()) == 1 and message == message.strip(), repr(message)
        assert len(message) <= 600, len(message)
        return None
    assert isinstance(scenario, Scenario)
    assert scenario.steps >= 1
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        f.write(scenario.to_toml())
    try:
        assert load_scenario(f.name) == scenario
    finally:
        os.unlink(f.name)
    return scenario


#: The table's scenario inputs, and other known traps: a BOM, a 200,000-character value, an integer
#: too long for int(), arrays nested past the recursion limit, an MCAP log, UTF-16, NUL bytes.
TOML_SEEDS = [
    b"\xef\xbb\xbf[channel]\nforward_delay = 0.2\n",
    b'[simulation]\nintegrator = "' + b"x" * 200_000 + b'"\n',
    b"[simulation]\nduration = " + b"9" * 5000 + b"\n",
    b"[channel]\nforward_delay = " + b"9" * 400 + b"\n",
    b"[simulation]\nduration = " + b"[" * 5000 + b"]" * 5000 + b"\n",
    b"\x89MCAP0\r\n\x01",
    "[channel]\nforward_delay = 0.2\n".encode("utf-16"),
    b"[simulation]\x00\nduration = 1\n",
    b"[" + b"s" * 100_000 + b"]\n",
    b"simulation = 3\n",
    b"[simulation]\nduration = 1e-10\n",
    b"[channel]\nforward_delay = 0.0015\n",
    b"",
]


@settings(FUZZ, max_examples=400)
@given(toml_documents())
@example(TOML_SEEDS[0])
@example(TOML_SEEDS[1])
@example(TOML_SEEDS[2])
@example(TOML_SEEDS[3])
@example(TOML_SEEDS[4])
@example(TOML_SEEDS[5])
@example(TOML_SEEDS[6])
@example(TOML_SEEDS[7])
@example(TOML_SEEDS[8])
@example(TOML_SEEDS[9])
def test_any_toml_document_gives_a_scenario_or_a_one_line_error(tmp_path_factory, document):
    path = tmp_path_factory.getbasetemp() / "fuzz.toml"
    path.write_bytes(document)
    scenario_or_one_line_error(lambda: load_scenario(path))


@settings(FUZZ, max_examples=400)
@given(set_lists())
@example(["simulation.integrator=" + "x" * 200_000])
@example(["channel.forward_delay=" + "9" * 5000])
@example(["channel.forward_delay=" + "[" * 3000])
@example(["simulation=1"])
@example(["=", ".=", "a.=1", ".b=2"])
@example(["master.q0=[1, 2, 3]", "slave.q0=[nan, 0]"])
@example(["simulation.log_rate=2.2250738585e-313"])  # found by this test: its period overflowed to inf
def test_any_set_list_gives_a_scenario_or_a_one_line_error(overrides):
    scenario_or_one_line_error(lambda: load_scenario(None, overrides))


@settings(FUZZ, max_examples=200)
@given(toml_documents(), set_lists())
def test_any_toml_document_with_any_set_list(tmp_path_factory, document, overrides):
    path = tmp_path_factory.getbasetemp() / "fuzz-set.toml"
    path.write_bytes(document)
    scenario_or_one_line_error(lambda: load_scenario(path, overrides))


def _child(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "telesurg", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("document", TOML_SEEDS, ids=lambda d: repr(d[:16]))
def test_seed_scenarios_through_the_real_command_line(tmp_path, document):
    path = tmp_path / "s.toml"
    path.write_bytes(document)
    proc = _child("scenario", str(path))
    if proc.returncode == 0:  # the BOM, the empty file: accepted
        assert proc.stderr == "" and load_scenario(path) is not None
        return
    assert proc.returncode == 2 and proc.stdout == ""
    one_line(proc.stderr, "error: ")


@settings(FUZZ, max_examples=6)
@given(toml_documents(), set_lists())
def test_random_scenarios_through_the_real_command_line(tmp_path_factory, document, overrides):
    out = Path(tempfile.mkdtemp(dir=tmp_path_factory.getbasetemp()))
    path = out / "s.toml"
    path.write_bytes(document)
    args = ["run", str(path), "--out", str(out / "o")]
    for item in overrides:
        args += ["--set", item]
    try:
        load_scenario(path, overrides)
    except ScenarioError:
        proc = _child(*args)
        assert proc.returncode == 2 and proc.stdout == ""
        one_line(proc.stderr, "error: ")
        assert not (out / "o").exists()
    else:  # a valid scenario would run in full: check it with `scenario` instead
        proc = _child("scenario", str(path), *[a for item in overrides for a in ("--set", item)])
        assert proc.returncode == 0 and proc.stderr == ""


# --- (b) logs ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def tiny_log(tmp_path_factory) -> bytes:
    """A real log, as small as a run makes one: 50 ms of the paper scenario with its 3D scene."""
    out = tmp_path_factory.mktemp("tiny")
    assert simulate(load_scenario(None, ["simulation.duration=0.05"]), out, progress=False).status == "ok"
    return (out / "run.mcap").read_bytes()


MAGIC = b"\x89MCAP0\r\n"
JUNK = st.one_of(st.binary(max_size=600), st.binary(max_size=300).map(lambda b: MAGIC + b),
                 st.binary(max_size=300).map(lambda b: MAGIC + b + MAGIC))
#: A damage to a real log: ("flip", seed, count), ("cut", fraction), ("splice", fraction, bytes).
DAMAGE = st.one_of(
    st.tuples(st.just("flip"), st.integers(0, 2 ** 32), st.integers(1, 300)),
    st.tuples(st.just("cut"), st.floats(0, 1)),
    st.tuples(st.just("splice"), st.floats(0, 1), st.binary(min_size=1, max_size=64)),
)
#: The table's log inputs: a complete file with 200 flipped bytes, a killed writer's torn tail,
#: and plain junk.
LOG_SEEDS = [("flip", 12, 200), ("cut", 0.97), ("cut", 0.0), ("splice", 0.5, b"\xff" * 16),
             b"", b"not an mcap file" * 20, MAGIC, MAGIC + b"\x06" + b"\xff" * 8]


def damaged(log: bytes, damage) -> bytes:
    if damage[0] == "flip":
        data = bytearray(log)
        rng = random.Random(damage[1])
        for _ in range(damage[2]):
            i = rng.randrange(len(data))
            data[i] ^= 1 << rng.randrange(8)
        return bytes(data)
    if damage[0] == "cut":
        return log[:int(len(log) * damage[1])]
    i = int(len(log) * damage[1])
    return log[:i] + damage[2] + log[i + len(damage[2]):]


def as_log(tiny_log: bytes, given_input) -> tuple[bytes, bool]:
    """(file contents, whether it is plain junk, which can never be read as a log)."""
    if isinstance(given_input, bytes):
        return given_input, True
    return damaged(tiny_log, given_input), False


INPUTS = st.one_of(JUNK, DAMAGE)
LOG_COMMANDS = {
    "check": lambda log, out: ["check", log],
    "report": lambda log, out: ["report", log, "--out", out / "report"],
    "render": lambda log, out: ["render", log, "--out", out / "v.mp4", "--width", "64", "--height", "48",
                                "--fps", "10", "--no-progress"],
    "run --from": lambda log, out: ["run", "--from", log, "--out", out / "rerun", "--no-progress"],
}


def command_on(tiny_log: bytes, command: str, given_input) -> None:
    """The property (b): exit 1 or 2 with one line for junk; 0 too for a damaged real log."""
    data, junk = as_log(tiny_log, given_input)
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder)
        log = out / "in.mcap"
        log.write_bytes(data)
        status, _, stderr = cli(*LOG_COMMANDS[command](log, out))
        assert status in ((1, 2) if junk else (0, 1, 2)), (status, stderr)
        if status != 0:
            one_line(stderr)
        else:
            assert len(stderr.splitlines()) <= 1, stderr  # an OSMesa fallback notice at most
        assert not list(out.glob("**/*.partial"))


@pytest.fixture(scope="module")
def gl(tmp_path_factory):
    """render needs an offscreen GL backend before it reads a log: set one for the module, or skip."""
    from telesurg.offscreen import probe

    backend = os.environ.get("MUJOCO_GL") or next((b for b in ("egl", "osmesa") if probe(b) is None), None)
    if backend is None or probe(backend) is not None:
        pytest.skip("no offscreen OpenGL backend")
    saved = os.environ.get("MUJOCO_GL")
    os.environ["MUJOCO_GL"] = backend
    yield backend
    if saved is None:
        os.environ.pop("MUJOCO_GL", None)
    else:
        os.environ["MUJOCO_GL"] = saved


def _with_seeds(test):
    for seed in LOG_SEEDS:
        test = example(seed)(test)
    return test


@settings(FUZZ, max_examples=250)
@given(INPUTS)
@_with_seeds
def test_check_on_any_bytes(tiny_log, given_input):
    command_on(tiny_log, "check", given_input)


@settings(FUZZ, max_examples=150)
@given(JUNK)
@_with_seeds
def test_report_on_any_bytes(tiny_log, given_input):
    command_on(tiny_log, "report", given_input)


@settings(FUZZ, max_examples=8)  # each readable one draws 8 figures, about a second
@given(DAMAGE)
def test_report_on_damaged_logs(tiny_log, given_input):
    command_on(tiny_log, "report", given_input)


@settings(FUZZ, max_examples=150)
@given(JUNK)
@_with_seeds
def test_render_on_any_bytes(gl, tiny_log, given_input):
    command_on(tiny_log, "render", given_input)


@settings(FUZZ, max_examples=15)
@given(DAMAGE)
def test_render_on_damaged_logs(gl, tiny_log, given_input):
    command_on(tiny_log, "render", given_input)


@settings(FUZZ, max_examples=150)
@given(JUNK)
@_with_seeds
def test_run_from_any_bytes(tiny_log, given_input):
    command_on(tiny_log, "run --from", given_input)


@settings(FUZZ, max_examples=30)
@given(DAMAGE)
def test_run_from_damaged_logs(tiny_log, given_input):
    command_on(tiny_log, "run --from", given_input)


@pytest.mark.parametrize("command", list(LOG_COMMANDS))
@pytest.mark.parametrize("given_input", [b"not an mcap file" * 20, ("flip", 12, 200)],
                         ids=["junk", "flipped"])
def test_bad_logs_through_the_real_command_line(tiny_log, tmp_path, command, given_input):
    data, junk = as_log(tiny_log, given_input)
    log = tmp_path / "in.mcap"
    log.write_bytes(data)
    args = [str(a) for a in LOG_COMMANDS[command](log, tmp_path)]
    proc = _child(*args, timeout=120)
    assert proc.returncode in (1, 2), proc.stderr
    one_line(proc.stderr)
