"""`telesurg report` on a task-space run (MODELS.md 8): two different arms (MTM master, 8 joints; PSM
slave, 7), coupled at their tips. The report gives the task metrics, not the joint sync error, and draws
the tip's tracking and the force feedback, with the clutch's pressed interval shaded."""

import json
from pathlib import Path

import pytest
from _cli import telesurg

from telesurg.figures import TASK_FIGURES, clutch_intervals, figure_names
from telesurg.mcaplog import read_state_log
from telesurg.report import task_metrics

ROOT = Path(__file__).resolve().parent.parent
CLUTCH = (0.6, 0.9)  # s: the pedal pressed once, inside the 1.5 s run


@pytest.fixture(scope="module")
def task_run(tmp_path_factory):
    """A 1.5 s task_pf run of dvrk-palpation, then its report, both through the command line."""
    out = tmp_path_factory.mktemp("task") / "run"
    run = telesurg("run", ROOT / "scenarios" / "dvrk-palpation.toml", "--set", "simulation.duration=1.5",
                   "--set", f"teleop.clutch=[[{CLUTCH[0]}, {CLUTCH[1]}]]", "--out", out, timeout=600)
    assert run.returncode == 0, run.stderr
    report = telesurg("report", out, timeout=300)
    assert report.returncode == 0, report.stderr
    assert "Traceback" not in report.stderr
    return out


def test_the_report_gives_the_task_metrics_not_the_joint_sync_error(task_run):
    text = (task_run / "report" / "report.md").read_text()
    summary = json.loads((task_run / "summary.json").read_text())["task"]
    rows = {line.split("|")[1].strip(): line.split("|")[2].strip()
            for line in text.splitlines() if line.startswith("| ") and line.count("|") >= 3}
    assert rows["tip tracking error, RMS"] == f"{summary['tracking_rms_mm']:.4g} mm"
    assert rows["tip tracking error, peak"] == f"{summary['tracking_peak_mm']:.4g} mm"
    assert rows["orientation error, RMS"].endswith(" deg") and rows["orientation error, peak"].endswith(" deg")
    assert rows["force-feedback error, RMS"].endswith(" N")
    assert rows["clutch presses"] == "1" == str(summary["clutch_count"])
    assert rows["RCM drift, peak"].endswith(" mm")
    assert "master mtm (8 joints), slave psm (7 joints)" in rows["arms"]
    for joint_row in ("RMS sync error", "final sync error", "settling time"):
        assert joint_row not in rows
    assert "State norm" not in text and "Tip tracking: peak abs(e_p)" in text


def test_the_task_figures_are_drawn_and_the_joint_errors_are_not(task_run):
    out = task_run / "report"
    log = read_state_log(task_run)
    names = figure_names(log)
    assert [n for n in names if n in TASK_FIGURES] == list(TASK_FIGURES)
    for name in ("fig4_positions", "fig6_velocities", *TASK_FIGURES, "fig8_forces", "tip_paths",
                 "tissue_force", "network_ages"):
        path = out / f"{name}.png"
        assert path.is_file() and path.stat().st_size > 10_000, name
    for name in ("fig5_position_error", "fig7_velocity_error", "fig9_parameters"):
        assert not (out / f"{name}.png").exists(), name
    text = (out / "report.md").read_text()
    assert "(task_tracking.png)" in text and "(task_feedback.png)" in text


def test_the_clutch_interval_is_read_from_the_log(task_run):
    log = read_state_log(task_run)
    (t0, t1), = clutch_intervals(log)
    period = 1.0 / log.scenario().simulation.log_rate
    assert abs(t0 - CLUTCH[0]) <= period + 1e-9 and abs(t1 - CLUTCH[1]) <= period + 1e-9


def test_without_its_summary_the_task_metrics_are_recomputed_alike(task_run):
    summary = json.loads((task_run / "summary.json").read_text())["task"]
    recomputed = task_metrics(read_state_log(task_run))
    assert set(recomputed) == set(summary)
    for key, value in summary.items():
        assert recomputed[key] == pytest.approx(value, rel=1e-6, abs=1e-9), key
