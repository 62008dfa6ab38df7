"""report and render describe each run as it was: a non-paper or custom law gets metrics, not verdicts; the
network and tissue-force figures; the hysteresis axis; the attached tissue beating in the video."""

import json
import math
import sys
import textwrap

import numpy as np
import pytest
from _cli import cli

from telesurg.figures import FIGURES, lost_packet_times, penetration
from telesurg.mcaplog import read_pose_log, read_state_log
from telesurg.report import log_metrics, report_run
from telesurg.runner import simulate
from telesurg.scenario import load_scenario
from telesurg.tissue import contact, kelvin_boltzmann


def _run(tmp_path_factory, name, overrides):
    out = tmp_path_factory.mktemp(name)
    result = simulate(load_scenario(None, overrides), out, progress=False, scene=False)
    assert result.status == "ok", result.message
    return out


@pytest.fixture(scope="module")
def pd_run(tmp_path_factory):
    return _run(tmp_path_factory, "pd", ["simulation.duration=2", "controller.law=pd", "channel.loss=bernoulli",
                                         "channel.loss_rate=0.05", "channel.jitter=uniform",
                                         "channel.jitter_scale=0.01", "metrics.force_limit=4"])


@pytest.fixture(scope="module")
def unilateral_run(tmp_path_factory):
    return _run(tmp_path_factory, "uni", ["simulation.duration=2", "tissue.contact=unilateral",
                                          "tissue.motion=cardiac", "tissue.surface_offset=0.01"])


def test_a_pd_run_gets_a_metrics_table_and_no_verdicts(pd_run, tmp_path):
    report = report_run(pd_run, tmp_path)
    text = report.markdown_path.read_text()
    assert report.claims == [] and "**agrees**" not in text and "**differs**" not in text
    assert "| control law | pd |" in text and "not the paper's adaptive law" in text
    assert "From summary.json beside the log" in text
    summary = json.loads((pd_run / "summary.json").read_text())
    peak = summary["tissue"]["peak_force"]
    assert f"| peak tissue force | {peak:.4g} N |" in text
    assert f"lost {summary['network']['forward']['lost']:,}" in text
    names = [p.stem for p in report.figures]
    assert "fig9_parameters" not in names  # no theta_hat to plot
    assert {"tissue_force", "network_ages", "tissue_hysteresis"} <= set(names)
    assert set(names) == (set(FIGURES) - {"fig9_parameters"}) | {"energy"}  # pd keeps an energy book


def test_without_its_summary_the_metrics_are_recomputed_from_the_log(pd_run, tmp_path):
    log_file = tmp_path / "run.mcap"
    log_file.write_bytes((pd_run / "run.mcap").read_bytes())
    text = report_run(log_file, tmp_path / "report").markdown_path.read_text()
    assert "recomputed from the log's samples" in text
    summary = json.loads((pd_run / "summary.json").read_text())
    m = log_metrics(read_state_log(log_file))
    # Over logged samples, as summary.json: equal; per-step sums: close.
    assert m["tissue"]["peak_force"] == pytest.approx(summary["tissue"]["peak_force"], rel=1e-12)
    assert m["sync_error"]["rms"] == pytest.approx(summary["sync_error"]["rms"], rel=1e-12)
    assert m["tissue"]["time_above_limit"] == pytest.approx(summary["tissue"]["time_above_limit"], abs=0.05)
    assert m["energy"]["operator_in"] == pytest.approx(summary["energy"]["operator_in"], rel=0.05, abs=0.05)
    assert m["network"]["forward"]["lost"] == summary["network"]["forward"]["lost"]
    assert m["controller"]["margin"] == pytest.approx(summary["controller"]["margin"], rel=0.2)


def test_a_summary_of_another_run_is_not_used(pd_run, tmp_path, unilateral_run):
    (tmp_path / "run.mcap").write_bytes((pd_run / "run.mcap").read_bytes())
    (tmp_path / "summary.json").write_bytes((unilateral_run / "summary.json").read_bytes())
    assert "recomputed from the log's samples" in report_run(tmp_path, tmp_path / "r").markdown_path.read_text()


def test_the_cli_says_which_law_ran(pd_run, tmp_path):
    status, out, _ = cli("report", pd_run, "--out", tmp_path)
    assert status == 0 and "note: law pd: a metrics table, no verdicts" in out


def test_lost_packets_are_the_channels_own(pd_run):
    log = read_state_log(pd_run)
    summary = json.loads((pd_run / "summary.json").read_text())
    for direction in ("forward", "backward"):
        lost = lost_packet_times(log, direction)
        assert lost.size == summary["network"][direction]["lost"] > 0
        # a lost packet leaves the held sample older at its would-be arrival: the ages jump there
        assert np.all(np.diff(lost) > 0)


def test_the_hysteresis_axis_says_deformation_attached_and_penetration_unilateral(pd_run, unilateral_run):
    attached = read_state_log(pd_run)
    depth, label = penetration(attached)
    assert label.startswith("deformation") and "penetration" not in label
    y = attached["slave.tip"][:, 1]
    assert np.array_equal(depth, y[0] - y)
    uni = read_state_log(unilateral_run)
    depth, label = penetration(uni)
    assert label.startswith("penetration") and np.array_equal(depth, uni["penetration"])


def test_a_unilateral_cardiac_report_says_so_and_draws_the_penetration(unilateral_run, tmp_path):
    report = report_run(unilateral_run, tmp_path)
    text = report.markdown_path.read_text()
    assert "unilateral contact, rest surface 10 mm above the tip's start" in text
    assert "cardiac: heart 1.2 Hz" in text and "| peak penetration | " in text
    assert "**" in text  # the adaptive law: the claims table (n/a, the run is short)
    assert (tmp_path / "tissue_force.png").stat().st_size > 10_000


CUSTOM_LAW = """
class Spring:
    def __init__(self, params, context):
        self.k = params.get("stiffness", 50.0)

    def message(self, q, dq, received):
        return (q[0], q[1])

    def torque(self, q, dq, received):
        return (self.k * (received[0] - q[0]) - 5 * dq[0], self.k * (received[1] - q[1]) - 5 * dq[1])
"""


def test_a_custom_law_is_named_by_its_import_path(tmp_path, monkeypatch):
    (tmp_path / "my_spring_law.py").write_text(textwrap.dedent(CUSTOM_LAW))
    monkeypatch.syspath_prepend(str(tmp_path))
    out = tmp_path / "run"
    scenario = load_scenario(None, ["simulation.duration=0.5", "simulation.engine=python",
                                    "controller.law=my_spring_law:Spring", "controller.custom.stiffness=40"])
    assert simulate(scenario, out, progress=False, scene=False).status == "ok"
    text = report_run(out, tmp_path / "report").markdown_path.read_text()
    assert "custom law my_spring_law:Spring (a user's component, not imported) with {stiffness = 40}" in text
    assert "**agrees**" not in text
    sys.modules.pop("my_spring_law", None)


def test_attached_height_adds_the_motion_waveform_and_leaves_the_state_alone(tmp_path):
    params = [float(contact.ATTACHED), 0.0, float(kelvin_boltzmann.CODE), 1.0] + [100.76, 30.76, 0.9, 0.1] + [0.0] * 8
    state = [0.0] * 32
    contact.tissue_force(params, 0, state, 0, 0.9, 0.05, 0.0, 0.0, 0.0, 0.004, 0.0)
    assert state[contact.HEIGHT] == 0.05 + 0.004
    runs = {}
    for amplitude in (0.0, 0.005):
        out = tmp_path / f"a{amplitude}"
        simulate(load_scenario(None, ["simulation.duration=1", f"tissue.surface_amplitude={amplitude}"]), out,
                 progress=False, scene=False)
        runs[amplitude] = out
    a, b = (read_state_log(runs[x]) for x in (0.0, 0.005))
    assert all(np.array_equal(a[k], b[k]) for k in a.fields)  # the paper's /telesurg/state unchanged
    pa, pb = read_pose_log(runs[0.0]), read_pose_log(runs[0.005])
    beat = pb.tissue_position[:, 2] - pa.tissue_position[:, 2]  # the tissue body beats by w_s(t)
    expected = 0.005 * np.sin(2.0 * pb.t)
    late = pb.t > 0.3  # after the servo's start-up
    assert np.max(np.abs(beat[late] - expected[late])) < 0.15 * 0.005


@pytest.fixture(scope="module")
def gl():
    from telesurg.offscreen import NoOffscreenGL, select_backend

    try:
        select_backend()
    except NoOffscreenGL as exc:
        pytest.skip(str(exc))


def _tissue_pixels(image):
    red = (image[:, :, 0] > 150) & (image[:, :, 1] < 150) & (image[:, :, 2] < 150)
    return image[red].astype(float)


def test_the_attached_tissue_visibly_beats_in_the_video(gl, tmp_path):
    from matplotlib.image import imread

    from telesurg.render import VideoSettings, render_still

    out = tmp_path / "run"
    simulate(load_scenario(None, ["simulation.duration=2.5"]), out, progress=False, scene=False)
    settings = VideoSettings(width=640, height=360)
    peak = imread(render_still(out, math.pi / 4, tmp_path / "peak.png", settings))  # a(t) = +A_a
    trough = imread(render_still(out, 3 * math.pi / 4, tmp_path / "trough.png", settings))  # a(t) = -A_a
    assert peak.shape == (360, 640, 3) or peak.shape == (360, 640, 4)
    bright, dark = _tissue_pixels(peak[:, :, :3] * 255), _tissue_pixels(trough[:, :, :3] * 255)
    assert bright.size and dark.size
    assert bright.mean() > dark.mean() + 10  # the surface flushes with a(t)


def test_a_unilateral_video_overlay_names_the_law_tissue_and_penetration(unilateral_run):
    from telesurg.render import Replay

    poses, states = read_pose_log(unilateral_run), read_state_log(unilateral_run)
    replay = Replay(poses, states, states.scenario(), np.array([0.0, 1.0]))
    labels, values = replay.overlay(1)
    assert "penetration" in labels and "law" in labels
    assert "kelvin-boltzmann, unilateral, cardiac 72 bpm" in values and "adaptive" in values
    assert not replay.attached
    # the drawn surface is the physics': rest (tip start + offset) + w_s(t)
    assert replay.rest_height == pytest.approx(poses.tissue_position[0, 2])
    log = read_state_log(unilateral_run)
    i = int(np.searchsorted(log.t, 1.0))
    tip = log["slave.tip"][i, 1] + 0.0  # arm plane: the mount is at height 0
    assert replay.rest_height + replay.beats[1] - tip == pytest.approx(log["penetration"][i], abs=1e-9)


def test_the_note_on_a_custom_law_names_it_once():
    from telesurg.report import not_judged_note

    note = not_judged_note(load_scenario(None, ['controller.law="user_components:MyLaw"',
                                                 'simulation.engine="python"']))
    assert note.startswith("This run used custom law user_components:MyLaw (a user's component, not imported), "
                           "not the paper's")
    assert "the pd law" in not_judged_note(load_scenario(None, ['controller.law="pd"']))
