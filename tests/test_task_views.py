"""A task-space run's views (MODELS.md 8): its Foxglove layout and its video, from a real 1 s run.

The layout is checked against the run's own messages (every plotted field and index is one the run
logs, every topic one it writes); the video with real offscreen GL and ffmpeg (skipped, saying why,
where no offscreen GL backend can be created).
"""

import re
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest
from mcap.reader import make_reader
from test_foxglove_layout import problems_of

from telesurg.foxglove_layouts import TASK_KIND, RunShape, for_log, layout
from telesurg.mcaplog import read_state_log
from telesurg.render import INSET_BORDER, INSET_MARGIN, INSET_SHARE, VideoSettings, frame_times, render_video
from telesurg.runner import simulate
from telesurg.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "dvrk-palpation.toml"
#: A plot's message path: topic, then a field (dots between names), then an optional [index].
PATH = re.compile(r"^(/[\w/]+)\.([\w.]+?)(?:\[(\d+)\])?$")


@pytest.fixture(scope="module")
def task_run(tmp_path_factory):
    """1 s of the dVRK palpation (mtm to psm, task_pf), its poses at 30 Hz for a 10 fps video."""
    out = tmp_path_factory.mktemp("task")
    result = simulate(load_scenario(SCENARIO, ["simulation.duration=1"]), out, progress=False)
    assert result.status == "ok", result.message
    return out


def _topics(run: Path) -> set[str]:
    with open(run / "run.mcap", "rb") as f:
        return {channel.topic for channel in make_reader(f).get_summary().channels.values()}


def test_a_task_run_gets_the_task_layout(task_run):
    value = for_log(task_run)
    panels = value["configById"]
    assert {"Plot!target_x", "Plot!target_y", "Plot!target_z", "Plot!tip_error", "Plot!orientation_error",
            "Plot!force_feedback", "Plot!clutch", "3D!scene"} <= set(panels)
    assert not any(key.startswith("Plot!fig4_joint") for key in panels)  # the arms' joints are not paired
    problems = problems_of(value)
    assert not problems, "\n".join(problems)


def test_a_task_shape_gets_the_task_layout_for_run_and_joint_errors_become_tip_errors():
    shape = RunShape((8, 7), 3, (0, 0), (0, 0), (1.5, (0.0, 0.0, 0.0)), task=True)
    assert layout("run", shape) == layout(TASK_KIND, shape)
    network = layout("network", shape)["configById"]["Plot!sync_error"]
    assert [p["value"] for p in network["paths"]] == [f"/telesurg/state.sync_error[{i}]" for i in range(3)]
    assert network["yAxisLabel"] == "m"


@pytest.mark.parametrize("kind", ["run", "network", "tissue", "sweep_run"])
def test_the_layouts_of_a_task_run_name_only_fields_and_topics_it_logs(task_run, kind):
    log = read_state_log(task_run)
    topics = _topics(task_run)
    value = for_log(task_run, kind)
    checked = 0
    for panel_id, config in value["configById"].items():
        for series in config.get("paths", ()):
            match = PATH.match(series["value"])
            assert match, f"{panel_id}: {series['value']!r} is not a topic.field[index] path"
            topic, field, index = match.groups()
            assert topic in topics, f"{panel_id}: no topic {topic}"
            if topic != "/telesurg/state":
                continue
            assert field in log.fields, f"{panel_id}: /telesurg/state has no field {field}"
            values = np.asarray(log.fields[field])
            if index is None:
                assert values.ndim == 1, f"{panel_id}: {field} is a vector, plotted whole"
            else:
                assert values.ndim == 2 and int(index) < values.shape[1], \
                    f"{panel_id}: {field}[{index}] is past the {values.shape[1:]} logged"
            checked += 1
        if "topicToRender" in config:
            assert config["topicToRender"] in topics
        for topic in config.get("topics", {}):
            assert topic in topics, f"{panel_id}: no topic {topic}"
    assert checked > 0


def test_the_task_layout_plots_the_target_against_the_tip_and_the_clutch(task_run):
    panels = for_log(task_run)["configById"]
    for i, axis in enumerate("xyz"):
        assert [p["value"] for p in panels[f"Plot!target_{axis}"]["paths"]] == [
            f"/telesurg/state.task.target[{i}]", f"/telesurg/state.slave.tip[{i}]"]
    assert [p["value"] for p in panels["Plot!tip_error"]["paths"]] == [
        f"/telesurg/state.sync_error[{i}]" for i in range(3)]
    assert {p["value"] for p in panels["Plot!clutch"]["paths"]} == {"/telesurg/state.task.clutch",
                                                                      "/telesurg/state.task.held_clutch"}
    forces = [p["value"] for p in panels["Plot!force_feedback"]["paths"]]
    assert forces == ([f"/telesurg/state.task.feedback_force[{i}]" for i in range(3)]
                      + [f"/telesurg/state.task.feedback_error[{i}]" for i in range(3)])


def test_a_task_run_renders_to_an_mp4_with_the_tip_view_and_the_master_inset(task_run, gl_backend, tmp_path):
    settings = VideoSettings(fps=10.0, width=640, height=360)  # smaller, the overlay hides the inset
    result = render_video(task_run, tmp_path / "video.mp4", settings, progress=False)
    log = read_state_log(task_run)
    assert result.frames == len(frame_times(log.t[0], log.t[-1], settings.fps, settings.speed))
    reader = imageio_ffmpeg.read_frames(str(result.path))
    meta = next(reader)
    assert tuple(meta["size"]) == (640, 360)
    frames = np.stack([np.frombuffer(f, np.uint8).reshape(360, 640, 3) for f in reader])
    assert len(frames) == result.frames
    assert frames.std() > 10  # a picture, not a blank frame
    # The master's inset, bottom left, framed by INSET_BORDER rows of near-white (at 360 p, 1 pixel each).
    inset_w = 2 * round(640 * INSET_SHARE / 2)
    border_row = frames[:, 360 - 1 - INSET_MARGIN - INSET_BORDER // 2, INSET_MARGIN + 1:INSET_MARGIN + inset_w]
    assert border_row.mean() > 200
    # The palpation moves the close view: frames differ over the second (the tip closes the gap).
    assert np.abs(frames[-1].astype(int) - frames[0].astype(int)).mean() > 0.5
