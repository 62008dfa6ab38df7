"""Figures, claims and Theorem 2's bound, from logs alone."""

import json
import math
import struct
import subprocess
import sys

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from telesurg.dynamics import mass_matrix, theta_from_masses
from telesurg.figures import DPI, FIGURE_SIZE, FIGURES
from telesurg.mcaplog import STATE_TOPIC, read_state_log
from telesurg.report import report_run, run_claims, state_norm_of
from telesurg.runner import simulate
from telesurg.scenario import load_scenario
from telesurg.theory import block_eigenvalues, k_min, quadratic_form_bounds, theorem2_bound


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("short")
    simulate(load_scenario(None, ["simulation.duration=8"]), out, progress=False)
    return out


def png_size(path):
    header = path.read_bytes()[:24]
    assert header[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", header[16:24])


def test_figures_are_drawn_at_the_expected_size(short_run, tmp_path):
    report = report_run(short_run, tmp_path)
    assert [p.stem for p in report.figures] == list(FIGURES)
    for path in report.figures:
        assert path.stat().st_size > 10_000  # a drawn figure, not an empty canvas
        assert png_size(path) == (round(FIGURE_SIZE[0] * DPI), round(FIGURE_SIZE[1] * DPI))


@pytest.mark.parametrize("fmt,magic", [("svg", b"<?xml"), ("pdf", b"%PDF")])
def test_vector_formats(short_run, tmp_path, fmt, magic):
    report = report_run(short_run, tmp_path, fmt)
    assert all(p.suffix == f".{fmt}" and p.read_bytes().startswith(magic) for p in report.figures)


def test_report_has_a_row_per_claim(short_run, tmp_path):
    text = report_run(short_run, tmp_path).markdown_path.read_text()
    for key in ("Joint tracking", "converges towards zero", "Velocities track", "f_h1 and f_c1",
                "Parameter estimates"):
        assert sum(key in line and line.startswith("|") for line in text.splitlines()) == 1
    assert text.count("**agrees**") + text.count("**differs**") == 5


def rewrite_log(src, dst, change):
    """Copy a run's MCAP, passing each /telesurg/state message through ``change``."""
    with open(src, "rb") as f, open(dst, "wb") as g:
        reader = make_reader(f)
        out = Writer(g)
        out.start()
        summary = reader.get_summary()
        schema_ids, channel_ids = {}, {}
        for sid, schema in summary.schemas.items():
            schema_ids[sid] = out.register_schema(schema.name, schema.encoding, schema.data)
        for cid, channel in summary.channels.items():
            channel_ids[cid] = out.register_channel(channel.topic, channel.message_encoding,
                                                    schema_ids[channel.schema_id])
        for m in reader.iter_metadata():
            out.add_metadata(m.name, m.metadata)
        for a in reader.iter_attachments():
            out.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)
        for _schema, channel, message in reader.iter_messages():
            data = message.data
            if channel.topic == STATE_TOPIC:
                data = json.dumps(change(json.loads(data))).encode()
            out.add_message(channel_ids[channel.id], message.log_time, data, message.publish_time)
        out.finish()


def test_report_numbers_come_from_the_log(short_run, tmp_path):
    before = {c.claim: c.measured for c in run_claims(read_state_log(short_run))}

    def perfect_after_one_second(msg):
        if msg["t"] >= 1.0:
            msg["sync_error"] = [0.0, 0.0]
            msg["tissue_force"][0] = msg["operator_force"][0]
        return msg

    edited = tmp_path / "edited.mcap"
    rewrite_log(short_run / "run.mcap", edited, perfect_after_one_second)
    claims = {c.claim: c for c in run_claims(read_state_log(edited))}
    tracking = next(c for k, c in claims.items() if k.startswith("Joint tracking"))
    assert tracking.measured.startswith("1 s") and tracking.agrees
    forces = next(c for k, c in claims.items() if "f_h1" in k)
    assert "relative gap 0.00" in forces.measured and forces.agrees
    assert tracking.measured != before[tracking.claim]


# --- Theorem 2's bound -------------------------------------------------------------


def test_block_eigenvalues_hand_worked():
    # mu = 1, lambda = 1, beta = 0.5: [[2, 1], [1, 1]] has eigenvalues (3 -+ sqrt 5) / 2.
    low, high = block_eigenvalues(1.0, 1.0, 0.5)
    assert low == pytest.approx((3 - math.sqrt(5)) / 2, rel=1e-14)
    assert high == pytest.approx((3 + math.sqrt(5)) / 2, rel=1e-14)
    # mu = 2, lambda = 3, beta = 0: [[18, 6], [6, 2]] is singular, eigenvalues 0 and 20.
    low, high = block_eigenvalues(2.0, 3.0, 0.0)
    assert low == 0.0 and high == pytest.approx(20.0, rel=1e-14)


def test_k_min_formula():
    assert k_min(3.0, 10.0, 2.0, 30.76) == 4.0  # 2 beta_m
    assert k_min(0.5, 0.5, 10.0, 10.0) == 2 * 0.5 * 0.25  # 2 K lambda^2 when lambda < 1


def test_v1_is_sandwiched_by_c1_and_c2_on_random_states(paper):
    """p_min |X|^2 <= V1(X) <= p_max |X|^2, V1 evaluated from its definition."""
    c = paper.controller
    lam, k = c.lambda_, c.coupling_gain
    bound = theorem2_bound(paper)
    theta = theta_from_masses(2.3, 4.6, 0.5, 0.5)
    rng = np.random.default_rng(11)
    for _ in range(300):
        qm, qs, dqm, dqs = (rng.normal(size=2) * s for s in (1.0, 1.0, 5.0, 5.0))
        em, es = qm - qs, qs - qm  # no delay
        rm, rs = dqm + lam * qm, dqs + lam * qs
        v1 = (rm @ mass_matrix(qm, theta) @ rm + rs @ mass_matrix(qs, theta) @ rs
              + 2 * bound.beta_m * lam * qm @ qm + 2 * bound.beta_s * lam * qs @ qs
              + k * lam * (em @ em + es @ es))
        x2 = sum(v @ v for v in (qm, qs, dqm, dqs, em, es))
        assert bound.p_min * x2 * (1 - 1e-12) <= v1 <= bound.p_max * x2 * (1 + 1e-12)


def test_bound_is_the_composition_it_claims(paper):
    b = theorem2_bound(paper)
    assert b.radius == pytest.approx(2 * b.alpha_1 / (b.k_min * b.omega), rel=1e-15)
    assert b.bound == pytest.approx(math.sqrt(b.p_max / b.p_min) * b.radius, rel=1e-15)
    assert b.sigma_max == pytest.approx(math.sqrt(1.25), rel=1e-6)  # |J| at q2 = 0, l1 = l2 = 0.5
    lo, hi = quadratic_form_bounds(0.5, 2.0, 10.0, 2.0)
    assert lo == block_eigenvalues(0.5, 10.0, 2.0)[0] and hi == block_eigenvalues(2.0, 10.0, 2.0)[1]
    with pytest.raises(ValueError, match="omega"):
        theorem2_bound(paper, omega=1.0)


def test_state_norm_follows_its_definition(short_run):
    log = read_state_log(short_run)
    norm = state_norm_of(log)
    k = 300
    n = 10  # 0.1 s at 100 Hz
    parts = [log["master.q"][k], log["slave.q"][k], log["master.dq"][k], log["slave.dq"][k],
             log["slave.q"][k - n] - log["master.q"][k], log["master.q"][k - n] - log["slave.q"][k]]
    assert norm[k] == pytest.approx(np.linalg.norm(np.concatenate(parts)), rel=1e-12)


# --- bad logs ------------------------------------------------------------------------


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "telesurg", *args], capture_output=True, text=True,
                          timeout=120)


def test_report_refuses_unreadable_logs_in_one_line(short_run, tmp_path):
    cut = tmp_path / "cut.mcap"
    cut.write_bytes((short_run / "run.mcap").read_bytes()[:300])
    other = tmp_path / "other.mcap"
    with open(other, "wb") as f:
        w = Writer(f)
        w.start()
        cid = w.register_channel(STATE_TOPIC, "json", w.register_schema("other.Thing", "jsonschema", b"{}"))
        w.add_message(cid, 0, b"{}", 0)
        w.finish()
    for path, message in ((cut, "not a readable telesurg MCAP log"), (other, "expected 'telesurg.State'"),
                          (tmp_path / "missing", "no such log file")):
        proc = run_cli("report", str(path), "--out", str(tmp_path / "o"))
        assert proc.returncode == 2
        assert message in proc.stderr and "Traceback" not in proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1


def test_reproduce_writes_every_figure_and_a_verdict_per_claim(tmp_path):
    proc = run_cli("reproduce", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    for name in (*FIGURES, "theorem1_delay_sweep"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000
    text = (tmp_path / "report.md").read_text()
    rows = [line for line in text.splitlines() if line.startswith("| ") and "**" in line]
    assert len(rows) == 7
    assert all(("**agrees**" in r) != ("**differs**" in r) for r in rows)
    assert "| 2 | ok |" in text  # the 2 s delay row of Theorem 1's sweep
    # The committed reproduction and the README's table are this command's output.
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    assert (root / "docs" / "reproduction" / "report.md").read_text() == text
    table = text[text.index("| claim | measured"):text.index("\n\n", text.index("| claim | measured"))]
    assert table in (root / "README.md").read_text()
