"""telesurg render: real offscreen OpenGL (EGL, else OSMesa) and real ffmpeg, no mocks.

GL tests skip, saying why, only where no offscreen GL backend can be created.
"""

import math
import os
import signal
import subprocess
import sys
import time

import imageio_ffmpeg
import mujoco
import numpy as np
import pytest

from telesurg.mcaplog import read_pose_log, read_state_log
from telesurg.offscreen import probe
from telesurg.render import (
    ARROW_DRAWN_FRACTION,
    FORCE_SCALE,
    OffscreenScene,
    Replay,
    VideoSettings,
    arrow_segment,
    ffmpeg_error_line,
    font_scale,
    frame_times,
    project,
    render_video,
    resample,
    tissue_heights,
    widened_fovy,
)
from telesurg.runner import simulate
from telesurg.scenario import load_scenario

FPS = 30.0
WIDTH, HEIGHT = 320, 240  # small: the tests check frames, not looks


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A 2 s run of the paper scenario (the arms move throughout)."""
    out = tmp_path_factory.mktemp("run")
    result = simulate(load_scenario(None, ["simulation.duration=2"]), out, progress=False)
    assert result.status == "ok", result.message
    return out


def _decode(path):
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    width, height = meta["size"]
    frames = np.stack([np.frombuffer(f, np.uint8).reshape(height, width, 3) for f in reader])
    return meta, frames


@pytest.fixture(scope="module")
def video(gl_backend, run_dir, tmp_path_factory):
    path = tmp_path_factory.mktemp("video") / "video.mp4"
    result = render_video(run_dir, path, VideoSettings(fps=FPS, width=WIDTH, height=HEIGHT), progress=False)
    meta, frames = _decode(path)
    return result, meta, frames


def test_a_two_second_render_has_fps_times_two_frames_and_decodes(video):
    result, meta, frames = video
    assert "h264" in meta["codec"]
    assert tuple(meta["size"]) == (WIDTH, HEIGHT)
    assert meta["fps"] == FPS
    assert abs(len(frames) - 2 * FPS) <= 1
    assert result.frames == len(frames)


def test_frames_are_not_blank(video):
    _, _, frames = video
    # A uniform frame has std 0; the scene spans backdrop, floor, arms and tissue.
    spread = frames.reshape(len(frames), -1).std(axis=1)
    assert spread.min() > 20.0, spread.min()


def _scene(run_dir, width=WIDTH, height=HEIGHT):
    poses, states = read_pose_log(run_dir), read_state_log(run_dir)
    model = mujoco.MjModel.from_xml_string(poses.model_xml())
    scenario = states.scenario()
    scene = OffscreenScene(model, width, height, None, attached=scenario.tissue.contact == "attached",
                           rest_height=float(poses.tissue_position[0, 2]))
    return scene, poses, states, scenario


def test_each_video_frame_shows_the_logged_arm_pose(video, run_dir):
    """A frame re-rendered from its logged inputs matches the video; with the arms frozen it does not."""
    _, _, frames = video
    scene, poses, states, scenario = _scene(run_dir)
    times = frame_times(poses.t[0], poses.t[-1], FPS, 1.0)
    replay = Replay(poses, states, scenario, times)
    qpos = resample(poses.t, poses.qpos, times)
    fm = resample(states.t, states["operator_force"], times)
    fs = -resample(states.t, states["tissue_force"], times)
    arms = slice(0, 4)  # master shoulder, elbow, slave shoulder, elbow
    moved = np.abs(qpos[:, arms] - qpos[0, arms]).max(axis=1)
    try:
        checked = 0
        for i in np.flatnonzero(moved > 0.2)[::8]:
            text = replay.overlay(i)
            heart = {"beat": float(replay.beats[i]), "pulse": float(replay.pulses[i])}
            logged = scene.frame(qpos[i], fm[i], fs[i], text, **heart).astype(int)
            frozen_q = qpos[i].copy()
            frozen_q[arms] = qpos[0, arms]  # the arms where they started; tissue, forces, text as logged
            frozen = scene.frame(frozen_q, fm[i], fs[i], text, **heart).astype(int)
            # Where the arm pose alone changes the picture, the video must look like the logged pose.
            where = np.abs(logged - frozen).max(axis=2) > 40
            assert where.sum() > 100, (i, where.sum())
            error_logged = np.abs(frames[i].astype(int) - logged)[where].mean()
            error_frozen = np.abs(frames[i].astype(int) - frozen)[where].mean()
            assert error_frozen > 4 * error_logged, (i, error_logged, error_frozen)
            checked += 1
    finally:
        scene.close()
    assert checked >= 3


def _arrow_pixels(scene, qpos, force_master, force_slave):
    """Pixels an arrow changes (vs no forces) and the drawn arrow geoms' (pos, size) in the scene."""
    text = ("", "")
    none = scene.frame(qpos, np.zeros(2), np.zeros(2), text).astype(int)
    drawn = scene.frame(qpos, force_master, force_slave, text).astype(int)
    arrows = [(np.array(g.pos), np.array(g.size), np.array(g.mat).reshape(3, 3))
              for g in scene.scene.geoms[:scene.scene.ngeom] if g.type == mujoco.mjtGeom.mjGEOM_ARROW]
    return np.abs(drawn - none).max(axis=2) > 40, arrows


def _pixel(scene, point):
    glcam = scene.view_camera()
    x, y = project(point, np.asarray(glcam.pos), np.asarray(glcam.forward), np.asarray(glcam.up),
                   glcam.frustum_near, glcam.frustum_bottom, glcam.frustum_top, scene.width / scene.height)
    return np.array([x * scene.width, (1 - y) * scene.height])  # column, row from the top left


@pytest.mark.parametrize("arm, force", [("master", (0.0, 30.0)), ("master", (-20.0, 20.0)),
                                        ("slave", (0.0, 6.0)), ("slave", (-3.4, -0.5))])
def test_force_arrows_are_drawn_force_scale_long_along_the_force(gl_backend, run_dir, arm, force):
    """The drawn arrow's far end is where FORCE_SCALE * F from its start projects to, in pixels."""
    scene, poses, _, _ = _scene(run_dir, 1280, 720)
    try:
        qpos = poses.qpos[0]
        force = np.array(force)
        forces = (force, np.zeros(2)) if arm == "master" else (np.zeros(2), force)
        mask, arrows = _arrow_pixels(scene, qpos, *forces)
        tip = scene.data.site_xpos[scene.model.site(f"{arm}/tip").id].copy()
        radius = scene.model.geom(f"{arm}/tip").size[0]
        start, end = arrow_segment(tip, radius, force, scene.model.geom(f"{arm}/link2").size[0])
    finally:
        scene.close()
    # The scene's arrow: from the ball's surface, parallel to F, drawn FORCE_SCALE m per N.
    assert len(arrows) == 1
    pos, size, mat = arrows[0]
    np.testing.assert_allclose(np.linalg.norm(start - tip), radius, rtol=1e-9)
    np.testing.assert_allclose(pos, start, atol=1e-6)
    assert size[2] * ARROW_DRAWN_FRACTION == pytest.approx(FORCE_SCALE * np.linalg.norm(force), rel=1e-6)
    direction = np.array([force[0], 0, force[1]]) / np.linalg.norm(force)
    np.testing.assert_allclose(mat[:, 2], direction, atol=1e-6)
    # The image: the changed pixels reach the projected end point and stop there.
    a, b = _pixel(scene, start), _pixel(scene, end)
    along = (b - a) / np.linalg.norm(b - a)
    rows, cols = np.nonzero(mask)
    reach = (np.stack([cols, rows], axis=1) - a) @ along
    assert mask.sum() > 20
    assert reach.max() == pytest.approx(np.linalg.norm(b - a), abs=2.5), (reach.max(), np.linalg.norm(b - a))


def test_the_render_is_deterministic(video, run_dir, tmp_path):
    result, _, _ = video
    again = render_video(run_dir, tmp_path / "again.mp4", VideoSettings(fps=FPS, width=WIDTH, height=HEIGHT),
                         progress=False)
    # x264 is deterministic for the same frames and options, so the files match byte for byte.
    assert again.path.read_bytes() == result.path.read_bytes()


def test_the_replay_puts_the_attached_model_where_the_log_says(run_dir):
    poses, states = read_pose_log(run_dir), read_state_log(run_dir)
    model = mujoco.MjModel.from_xml_string(poses.model_xml())
    data = mujoco.MjData(model)
    tissue, tip = model.body("tissue").id, model.site("slave/tip").id
    base = model.body("slave/link1").pos[[0, 2]]
    assert np.array_equal(poses.t, states.t)  # both at 100 Hz here
    # model.xml comes from mjSpec.to_xml, which writes 6 significant digits: the tissue's
    # scenario-dependent position (1.1677015... m) is off by up to 5e-6 m in the replay.
    for k in range(0, len(poses.t), 37):
        data.qpos[:] = poses.qpos[k]
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(data.xpos[tissue], poses.tissue_position[k], atol=5e-6)
        np.testing.assert_allclose(data.site_xpos[tip][[0, 2]] - base, states["slave.tip"][k], atol=5e-6)


def _telesurg(*args, cwd, env=None):
    return subprocess.run([sys.executable, "-m", "telesurg", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=120, env=None if env is None else {**os.environ, **env})


def _one_error_line(proc, status, *words):
    assert proc.returncode == status, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("telesurg: error: "), proc.stderr
    assert "Traceback" not in proc.stderr
    for word in words:
        assert word in lines[0]


def test_a_missing_log_is_refused_in_one_line(gl_backend, tmp_path):
    proc = _telesurg("render", str(tmp_path / "nowhere"), cwd=tmp_path)
    _one_error_line(proc, 2, "no such log file")


@pytest.mark.parametrize("damage", ["truncated", "garbage"])
def test_a_corrupt_log_is_refused_in_one_line(gl_backend, run_dir, tmp_path, damage):
    data = (run_dir / "run.mcap").read_bytes()
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(data[:2000] if damage == "truncated" else b"not an mcap file at all" * 50)
    proc = _telesurg("render", str(bad), cwd=tmp_path)
    _one_error_line(proc, 2, str(bad), "not a readable telesurg MCAP log")
    assert not (tmp_path / "video.mp4").exists()


def test_a_frame_rate_above_the_pose_rate_is_refused(gl_backend, run_dir, tmp_path):
    proc = _telesurg("render", str(run_dir), "--fps", "120", "--out", str(tmp_path / "v.mp4"), cwd=tmp_path)
    _one_error_line(proc, 2, "--fps 120", "100 Hz")
    assert not (tmp_path / "v.mp4").exists()


def test_run_video_writes_the_video_next_to_the_log(gl_backend, tmp_path):
    out = tmp_path / "run"
    proc = _telesurg("run", "--set", "simulation.duration=1", "--out", str(out), "--video", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    meta, frames = _decode(out / "video.mp4")
    assert abs(len(frames) - FPS) <= 1 and tuple(meta["size"]) == (1280, 720)
    assert (out / "run.mcap").is_file()


def test_an_out_that_is_a_directory_or_unwritable_is_refused_before_rendering(gl_backend, run_dir, tmp_path):
    folder = tmp_path / "folder"
    folder.mkdir()
    proc = _telesurg("render", str(run_dir), "--out", str(folder), cwd=tmp_path)
    _one_error_line(proc, 2, f"--out {folder}", "is a directory")
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    proc = _telesurg("render", str(run_dir), "--out", str(a_file / "video.mp4"), cwd=tmp_path)
    _one_error_line(proc, 2, "--out", "cannot write there")
    assert list(folder.iterdir()) == [] and a_file.read_text() == ""


def test_an_ffmpeg_failure_is_reported_as_its_last_error_line(gl_backend, run_dir, tmp_path):
    # The real ffmpeg, given an option it does not know: it prints several lines and exits 1.
    wrapper = tmp_path / "ffmpeg"
    wrapper.write_text(f"#!/bin/sh\nexec {imageio_ffmpeg.get_ffmpeg_exe()} -no_such_option \"$@\"\n")
    wrapper.chmod(0o755)
    out = tmp_path / "v.mp4"
    proc = _telesurg("render", str(run_dir), "--out", str(out), "--width", "320", "--height", "240",
                     cwd=tmp_path, env={"IMAGEIO_FFMPEG_EXE": str(wrapper)})
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "ffmpeg failed: Unrecognized option 'no_such_option'" in lines[0], proc.stderr
    assert not out.exists() and not (tmp_path / "v.mp4.partial").exists()


def _terminate_once_rendering(args, partial, cwd):
    proc = subprocess.Popen([sys.executable, "-m", "telesurg", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=cwd)
    deadline = time.monotonic() + 90
    while not partial.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)  # well into the frames
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=60)
    return proc.returncode, stderr


def test_sigterm_stops_a_render_like_ctrl_c(gl_backend, run_dir, tmp_path):
    out = tmp_path / "v.mp4"
    status, stderr = _terminate_once_rendering(
        ["render", str(run_dir), "--out", str(out), "--no-progress"], tmp_path / "v.mp4.partial", tmp_path)
    assert status == 143, stderr
    assert stderr.strip().splitlines() == ["telesurg: render interrupted by SIGTERM; no video was written"]
    assert list(tmp_path.iterdir()) == []


def test_sigterm_stops_the_render_of_run_video(gl_backend, tmp_path):
    out = tmp_path / "run"
    status, stderr = _terminate_once_rendering(
        ["run", "--set", "simulation.duration=3", "--out", str(out), "--video", "--no-progress"],
        out / "video.mp4.partial", tmp_path)
    assert status == 143, stderr
    assert stderr.strip().splitlines() == ["telesurg: render interrupted by SIGTERM; no video was written"]
    assert (out / "run.mcap").is_file()
    assert not (out / "video.mp4").exists() and not (out / "video.mp4.partial").exists()


@pytest.mark.parametrize("command", [["render", "RUN"],
                                     ["run", "--set", "simulation.duration=0.1", "--video"]])
def test_an_invalid_mujoco_gl_is_refused_in_one_line(run_dir, tmp_path, command):
    args = [str(run_dir) if a == "RUN" else a for a in command]
    proc = _telesurg(*args, "--out", str(tmp_path / "out"), cwd=tmp_path, env={"MUJOCO_GL": "bogus"})
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "MUJOCO_GL='bogus'" in lines[0], proc.stderr
    assert "egl, osmesa, glfw" in lines[0]
    assert not (tmp_path / "out").exists()


def test_a_mujoco_gl_that_cannot_make_a_context_is_refused_in_one_line(run_dir, tmp_path):
    failing = [b for b in ("osmesa", "glfw", "egl") if probe(b) is not None]
    if not failing:
        pytest.skip("every backend can make a context here")
    for command in (["render", str(run_dir)], ["run", "--set", "simulation.duration=0.1", "--video"]):
        proc = _telesurg(*command, "--out", str(tmp_path / "out"), cwd=tmp_path,
                         env={"MUJOCO_GL": failing[0], "DISPLAY": ""})
        assert proc.returncode == 1, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and f"MUJOCO_GL={failing[0]} cannot create" in lines[0], proc.stderr
        assert "Traceback" not in proc.stderr and not (tmp_path / "out").exists()


# --- pure maths, no GL ------------------------------------------------------------------------------


def test_frame_times_cover_the_log_at_speed_over_fps():
    t = frame_times(0.0, 1.99, 30.0, 1.0)
    assert len(t) == 60 and t[-1] <= 1.99
    np.testing.assert_allclose(np.diff(t), 1 / 30)
    assert len(frame_times(0.0, 1.99, 30.0, 2.0)) == 30  # twice as fast: half the frames
    assert len(frame_times(0.0, 0.0, 30.0, 1.0)) == 1


def test_resample_interpolates_linearly_and_holds_the_ends():
    t = np.array([0.0, 0.01, 0.02])
    values = np.array([[0.0, 1.0], [1.0, 3.0], [2.0, 5.0]])
    out = resample(t, values, np.array([-1.0, 0.0, 0.005, 0.015, 0.02, 9.0]))
    np.testing.assert_allclose(out, [[0, 1], [0, 1], [0.5, 2], [1.5, 4], [2, 5], [2, 5]], atol=1e-12)


def test_the_tissue_is_dented_to_the_contact_height_under_the_tip_and_keeps_its_rim():
    x, y = np.linspace(-0.24, 0.24, 97), np.linspace(-0.17, 0.17, 69)
    rest, thickness = 0.05, 0.14
    flat = tissue_heights(x, y, thickness, rest, rest, rest, 0.0, 0.055)
    dented = tissue_heights(x, y, thickness, rest, rest, rest - 0.03, 0.0, 0.055)
    centre = (len(y) // 2, len(x) // 2)
    assert flat[centre] == pytest.approx(rest) and dented[centre] == pytest.approx(rest - 0.03)
    far = (len(y) // 2, 2)  # near the rim, far from the tip
    assert dented[far] == pytest.approx(flat[far], abs=1e-4)
    assert np.all(dented <= flat + 1e-12)
    assert dented.min() >= rest - thickness - 0.01  # never below the stand


def test_narrow_frames_widen_the_field_of_view_to_keep_the_framing():
    assert widened_fovy(30.0, 16 / 9) == 30.0
    wide = widened_fovy(30.0, 4 / 3)
    assert math.tan(math.radians(wide) / 2) * 4 / 3 == pytest.approx(math.tan(math.radians(15)) * 16 / 9)


def test_arrows_start_on_the_tip_ball_and_are_force_scale_long():
    tip = np.array([0.7, 0.0, 0.1])
    start, end = map(np.asarray, arrow_segment(tip, 0.03, np.array([3.0, -4.0]), front=0.022))
    assert np.linalg.norm(start - tip) == pytest.approx(0.03)
    assert start[1] == pytest.approx(-0.022)  # on the cameras' side of the arm plane
    np.testing.assert_allclose(end - start, [0.03, 0.0, -0.04])  # 1 cm per N, parallel to F
    assert arrow_segment(tip, 0.03, np.array([0.1, 0.1])) is None  # under ARROW_MIN_LENGTH
    assert arrow_segment(tip, 0.03, np.array([np.nan, 1.0])) is None


def test_the_last_meaningful_ffmpeg_line_is_kept():
    stderr = ("[out#0/mp4 @ 0x55] Error opening output /x/v.mp4: Permission denied\n"
              "Error opening output file /x/v.mp4.\nError opening output files: Permission denied\n\n")
    assert ffmpeg_error_line(stderr) == "Error opening output file /x/v.mp4."
    assert ffmpeg_error_line("Conversion failed!\n") == "Conversion failed!"
    assert ffmpeg_error_line("") == ""


def test_portrait_frames_get_the_overlay_of_a_frame_as_wide():
    assert font_scale(1280, 720) == 150 and font_scale(640, 480) == 100 and font_scale(1920, 1080) == 200
    assert font_scale(480, 800) == 100
