"""telesurg render: real offscreen OpenGL (EGL, else OSMesa) and real ffmpeg, no mocks.

GL tests skip, saying why, only where no offscreen GL backend can be created.
"""

import math
import os
import subprocess
import sys

import imageio_ffmpeg
import mujoco
import numpy as np
import pytest

from telesurg.mcaplog import read_pose_log, read_state_log
from telesurg.offscreen import probe
from telesurg.render import (
    VideoSettings,
    frame_times,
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
def gl_backend():
    """The MUJOCO_GL this machine can render with; skip the GL tests where there is none."""
    preset = os.environ.get("MUJOCO_GL")
    if preset:
        reason = probe(preset)
        if reason is not None:
            pytest.skip(f"MUJOCO_GL={preset} cannot create an offscreen context: {reason}")
        yield preset
        return
    reasons = {}
    for backend in ("egl", "osmesa"):
        reasons[backend] = probe(backend)
        if reasons[backend] is None:
            os.environ["MUJOCO_GL"] = backend
            try:
                yield backend
            finally:
                del os.environ["MUJOCO_GL"]
            return
    pytest.skip(f"no offscreen OpenGL backend: EGL: {reasons['egl']}; OSMesa: {reasons['osmesa']}")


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


def test_consecutive_frames_differ_while_the_arms_move(video, run_dir):
    _, _, frames = video
    poses = read_pose_log(run_dir)
    q = resample(poses.t, poses.qpos, frame_times(poses.t[0], poses.t[-1], FPS, 1.0))[:, :4]
    moving = np.abs(np.diff(q, axis=0)).max(axis=1) > 1e-3  # rad between frames
    assert moving.sum() >= 30
    # The middle band of the frame holds the arms and none of the overlays, whose
    # changing text would make every frame differ on its own.
    band = frames[:, int(0.35 * HEIGHT):int(0.65 * HEIGHT)].astype(int)
    change = np.abs(np.diff(band, axis=0)).mean(axis=(1, 2, 3))
    assert np.all(change[moving] > 0.0), np.flatnonzero(change[moving] == 0)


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


def _telesurg(*args, cwd):
    return subprocess.run([sys.executable, "-m", "telesurg", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=120)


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
