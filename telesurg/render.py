"""Offscreen video of a logged run: ``telesurg render RUN`` and ``telesurg run --video``.

The log's /telesurg/pose is sampled at the video's frame times (sim time =
frame / fps * speed, linear between logged samples) and written into the
model attached to the log as model.xml, never the MJCF on disk, so a video
always shows the model the run used. Forces and the sync error come from
/telesurg/state the same way. Frames are rendered offscreen (``MUJOCO_GL``,
egl by default; :mod:`telesurg.offscreen` picks it before mujoco is imported)
and encoded to H.264 MP4 by imageio-ffmpeg's ffmpeg.

What a frame shows: both arms, labelled; the tissue on its stand, its surface
beating and dented under the slave tip (the ``tissue`` height field, written
every frame); the external force on each tip as an arrow (F_h on the master,
-F_e on the slave, FORCE_SCALE m per N, coloured as telesurg.force_arrows says,
like the Foxglove scene); an overlay with sim time, delays and
``|sync_error|``.

A task-space run (MODELS.md 8: the master console and the instrument are
different machines, coupled at their tips) is shown from two cameras unless
--camera names one: the slave's tip at the tissue, close, filling the frame
(the palpation, a few mm, would be a few pixels in the whole scene), and the
master in an inset (:class:`TaskViews`); its overlay has the tip's tracking
error in mm, the orientation error, the force the master renders and the
clutch.

Layout: I/O on top (render_video, the encoder), MuJoCo glue below
(OffscreenScene), pure maths at the bottom.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import imageio_ffmpeg
import mujoco
import numpy as np

from telesurg import describe
from telesurg.force_arrows import (  # noqa: F401  (FORCE_SCALE, ARROW_MIN_LENGTH: part of this module's API)
    ARROW_MIN_LENGTH,
    FORCE_SCALE,
    OPERATOR_FORCE_COLOUR,
    TISSUE_FORCE_COLOUR,
    arrow_segment,
    tip_forces,
)
from telesurg.mcaplog import LogError, read_pose_log, read_state_log, resolve_log_path, scenario_of
from telesurg.outputs import OutputError, atomic_path, check_output_file, partial_path

DEFAULT_CAMERA = "video"  # the MJCF camera used unless --camera says otherwise
FREE_CAMERA = "free"  # MuJoCo's free camera, framed by the MJCF's <statistic> and <global>
FRAMING_ASPECT = 16 / 9  # cameras are framed for this; narrower frames widen fovy to keep the width
#: MuJoCo (4.0.1) draws an mjGEOM_ARROW of size[2] = ``|to - from|`` (mjv_connector) only half that long:
#: shaft to size[2] / 3, head to size[2] / 2. Connectors are stretched by its inverse.
ARROW_DRAWN_FRACTION = 0.5
ARROW_WIDTH = 0.01  # m, shaft radius of a long arrow; short ones are thinner (ARROW_MIN_LENGTH..)
MAX_FPS = 240.0
MAX_SPEED = 100.0
MAX_SIZE = 4096  # pixels, either side
#: The container is MP4, whatever the name: an --out with another extension is refused.
VIDEO_SUFFIXES = (".mp4",)
#: x264 settings: "veryfast" keeps encoding off the critical path on 2 cores; crf 20 is
#: visually lossless for flat-shaded scenes.
X264_OPTIONS = ("-preset", "veryfast", "-crf", "20", "-movflags", "+faststart", "-f", "mp4")

LABEL_COLOUR = (0.12, 0.13, 0.16)
TRAY_COLOUR = (0.74, 0.76, 0.79, 1.0)
TRAY_HALF_THICKNESS = 0.012  # m
COLUMN_HALF_WIDTH = 0.06  # m, like the arms' pedestals
TISSUE_THICKNESS = 0.14  # m, drawn tissue from its stand to the surface under the tip at t = 0
DENT_RADIUS = 0.055  # m, standard deviation of the drawn dent around the slave tip
PLANAR_HALF_WIDTH = 0.24  # m, models/scene.xml's tissue height field: the sizes above are for it
#: The tissue surface's colour flushes with a(t): this much brighter at its peak, darker at its trough.
PULSE_GAIN = 0.22
#: A task-space run's views (TaskViews): the close camera's distance from the slave's tip in half-widths
#: of the tissue (TIP_VIEW_DISTANCE_NO_TISSUE m without one), its elevation (deg), and the master's inset:
#: its share of the frame's width and height, its margin from the frame's edges and its border (pixels
#: at 720 p), and how much of the inset the master's geoms fill.
TIP_VIEW_HALF_WIDTHS = 4.0
TIP_VIEW_DISTANCE_NO_TISSUE = 0.3
TIP_VIEW_ELEVATION = -28.0
INSET_ELEVATION = -12.0
INSET_SHARE = 0.34
INSET_MARGIN = 12
INSET_BORDER = 3
INSET_FILL = 0.92
#: The close view's arrows are at most this thick (m, shaft radius): ARROW_WIDTH would hide the instrument.
#: The slave's is drawn this far (m) beyond the instrument's shaft towards the camera, not inside it.
TIP_VIEW_ARROW_WIDTH = 0.002
TIP_VIEW_ARROW_CLEARANCE = 0.003
INSET_BORDER_COLOUR = (0.95, 0.95, 0.97)


class RenderError(RuntimeError):
    """Rendering or encoding failed (no GL context, ffmpeg died, ...)."""


class RenderSettingsError(ValueError):
    """A video option the log or the renderer cannot honour; the message names the option."""


@dataclass(frozen=True)
class VideoSettings:
    """A video's options; :meth:`check` refuses values out of range.

    ``fps`` (frames per second), ``width`` and ``height`` (pixels, even), ``camera`` (an MJCF
    camera's name, "free", or None for DEFAULT_CAMERA) and ``speed`` (sim seconds per video second).
    """

    fps: float = 30.0  # video frames per second
    width: int = 1280  # pixels
    height: int = 720
    camera: str | None = None  # MJCF camera name, "free", or None for DEFAULT_CAMERA
    speed: float = 1.0  # sim seconds per video second

    def check(self) -> None:
        """Raise RenderSettingsError naming the first option out of range."""
        if not (math.isfinite(self.fps) and 0 < self.fps <= MAX_FPS):
            raise RenderSettingsError(f"--fps {self.fps:g}: must be a number > 0 and <= {MAX_FPS:g}")
        if not (math.isfinite(self.speed) and 0 < self.speed <= MAX_SPEED):
            raise RenderSettingsError(f"--speed {self.speed:g}: must be a number > 0 and <= {MAX_SPEED:g}")
        for name, value in (("width", self.width), ("height", self.height)):
            if not (16 <= value <= MAX_SIZE and value % 2 == 0):
                raise RenderSettingsError(
                    f"--{name} {value}: must be an even number of pixels from 16 to {MAX_SIZE} (H.264)")


@dataclass(frozen=True)
class RenderResult:
    """A rendered video: its file, its frames, the wall time it took (s) and the MUJOCO_GL backend used."""

    path: Path
    frames: int
    wall_seconds: float
    backend: str  # MUJOCO_GL used

    @property
    def frames_per_second(self) -> float:
        """Frames rendered per wall second (inf when no wall time passed)."""
        return self.frames / self.wall_seconds if self.wall_seconds > 0 else math.inf


def default_video_path(run: str | Path) -> Path:
    """video.mp4 next to the run's run.mcap."""
    return resolve_log_path(run).parent / "video.mp4"


def render_video(
    run: str | Path,
    out: str | Path | None = None,
    settings: VideoSettings = VideoSettings(),
    progress: bool | None = None,
) -> RenderResult:
    """Render a run directory's (or .mcap file's) log to an H.264 MP4; see the module doc.

    Raises LogError for a missing or unreadable log, RenderSettingsError for
    options the log cannot serve (e.g. a pose rate below fps / speed),
    RenderError when rendering or encoding fails. The video is written to a
    temporary file first, so ``out`` is either complete or untouched.
    """
    settings.check()
    path, poses, states, scenario, model = _load_replay(run)
    check_pose_rate(poses.t, settings.fps, settings.speed, path)

    times = frame_times(poses.t[0], poses.t[-1], settings.fps, settings.speed)
    replay = Replay(poses, states, scenario, times, settings.speed)

    out_path = Path(out) if out is not None else path.parent / "video.mp4"
    partial = partial_path(out_path)
    backend = os.environ.get("MUJOCO_GL", "egl").lower()
    start = time.perf_counter()
    _claim_output(out_path, partial)
    try:  # from the claim on, a signal anywhere leaves no partial file behind
        scene = replay.scene(model, settings.width, settings.height, settings.camera)
        bar = _progress(len(times), progress)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    try:
        with _Encoder(partial, settings.width, settings.height, settings.fps) as encoder:
            for i in range(len(times)):
                encoder.write(replay.frame(scene, i))
                if bar is not None:
                    bar.update()
        os.replace(partial, out_path)
    finally:
        partial.unlink(missing_ok=True)  # first: a signal during the closes below must not leave it
        scene.close()
        if bar is not None:
            bar.close()
    return RenderResult(out_path, len(times), time.perf_counter() - start, backend)


def _load_replay(run: str | Path):
    """(path, poses, states, scenario, model) of a run's log; LogError when it cannot be replayed."""
    path = resolve_log_path(run)
    poses = read_pose_log(path)
    states = read_state_log(path)
    scenario = scenario_of(states, path)
    try:
        model = poses.model()
    except ValueError as exc:
        raise LogError(f"{path}: model.xml does not compile ({exc})".replace("\n", " ")) from None
    if poses.qpos.shape[1] != model.nq:
        raise LogError(f"{path}: /telesurg/pose holds {poses.qpos.shape[1]} joint positions, "
                       f"model.xml has nq = {model.nq}")

    return path, poses, states, scenario, model


class Replay:
    """What each frame shows, resampled from the log at the frames' sim times (module doc)."""

    def __init__(self, poses, states, scenario, times: np.ndarray, speed: float = 1.0) -> None:
        self.times, self.speed = times, speed
        self.qpos = resample(poses.t, poses.qpos, times)
        # The force on each tip (F_h, -F_e), as the Foxglove scene draws it: telesurg.force_arrows.
        self.forces_master, self.forces_slave = tip_forces(resample(states.t, states["operator_force"], times),
                                                           resample(states.t, states["tissue_force"], times))
        self.sync = np.linalg.norm(resample(states.t, states["sync_error"], times), axis=1)
        self.delays = (scenario.channel.forward_delay, scenario.channel.backward_delay)
        from telesurg.arms.binding import bind

        self.sync_unit = "rad, m" if any(bind(scenario, "slave").file.slides) else "rad"  # |e| over joints
        # a(t)'s peak over the whole run, so a still pulses as the video does at that time.
        heart = heart_motion(scenario, np.concatenate([times, states.t]))
        n = len(times)
        self.beats = None if heart is None else heart[1][:n]
        self.pulses = None if heart is None else pulse_fractions(heart[0])[:n]
        unilateral = scenario.tissue.contact == "unilateral"
        self.depth = (resample(states.t, states["penetration"], times)[:, 0]
                      if unilateral and "penetration" in states.fields else None)
        self.rows = [("law", describe.short_law(scenario)), ("tissue", describe.short_tissue(scenario))]
        self.attached = scenario.tissue.contact == "attached"
        self.rest_height = float(poses.tissue_position[0, 2])
        # A task-space run (MODELS.md 8): sync_error is the tip's error p* - p_s (m); two views.
        self.task = scenario.task_space
        self.home_qpos = np.asarray(poses.qpos[0], dtype=float)
        self.arm_names = (scenario.master.arm, scenario.slave.arm)
        if self.task:
            self.task_rows = task_overlay_rows(
                resample(states.t, states["task.orientation_error"], times)[:, 0],
                np.linalg.norm(resample(states.t, states["task.feedback_force"], times), axis=1),
                resample(states.t, states["task.clutch"], times)[:, 0])

    def overlay(self, i: int) -> tuple[str, str]:
        """Frame i's overlay: the left (labels) and right (values) columns, as :func:`overlay_text` makes them."""
        depth = [("penetration", f"{self.depth[i] * 1e3:.2f} mm")] if self.depth is not None else []
        if self.task:
            return overlay_text(float(self.times[i]), self.delays, float(self.sync[i]) * 1e3, self.speed,
                                self.task_rows[i] + self.rows + depth, "mm", sync_label="|tip error|",
                                sync_digits=3)
        return overlay_text(float(self.times[i]), self.delays, float(self.sync[i]), self.speed,
                            self.rows + depth, self.sync_unit)

    def scene(self, model: mujoco.MjModel, width: int, height: int, camera: str | None) -> OffscreenScene:
        """The offscreen scene the frames are drawn in (a task-space run's two views when no camera is named)."""
        views = TaskViews.of(model, self.home_qpos, width, height, self.arm_names) \
            if self.task and camera is None else None
        return OffscreenScene(model, width, height, camera, attached=self.attached, rest_height=self.rest_height,
                              views=views)

    def frame(self, scene: OffscreenScene, i: int) -> np.ndarray:
        """Frame i drawn in ``scene``: (height, width, 3) uint8, overwritten by the next frame."""
        return scene.frame(self.qpos[i], self.forces_master[i], self.forces_slave[i], self.overlay(i),
                           beat=None if self.beats is None else float(self.beats[i]),
                           pulse=None if self.pulses is None else float(self.pulses[i]))


def render_still(run: str | Path, t: float, out: str | Path, settings: VideoSettings = VideoSettings()) -> Path:
    """One frame of the video at sim time t (clipped to the log), as a PNG: for a look without a video."""
    import matplotlib.image

    settings.check()
    _, poses, states, scenario, model = _load_replay(run)
    replay = Replay(poses, states, scenario, np.array([min(max(t, poses.t[0]), poses.t[-1])]))
    scene = replay.scene(model, settings.width, settings.height, settings.camera)
    try:
        frame = replay.frame(scene, 0).copy()
    finally:
        scene.close()
    out = Path(out)
    with atomic_path(out) as partial:
        matplotlib.image.imsave(partial, frame, format="png")
    return out


def _claim_output(out: Path, partial: Path) -> None:
    """Refuse an ``out`` that cannot be written (a directory, not .mp4, no permission) before anything
    renders (telesurg.outputs' checks, raised as RenderSettingsError).

    Creates the parent directories and an empty ``partial`` file, which the encoder then overwrites.
    """
    try:
        check_output_file(out, "--out", VIDEO_SUFFIXES)
        out.parent.mkdir(parents=True, exist_ok=True)
        partial.open("wb").close()
    except OutputError as exc:
        raise RenderSettingsError(str(exc)) from None
    except FileExistsError:  # mkdir met a file where a folder should be
        raise RenderSettingsError(f"--out {out}: cannot write there (a parent is not a directory)") from None
    except OSError as exc:
        raise RenderSettingsError(f"--out {out}: cannot write there ({exc.strerror or exc})") from None


def check_pose_rate(t: np.ndarray, fps: float, speed: float, path: Path) -> None:
    """Refuse a video whose frames are closer in sim time than the logged poses."""
    if len(t) < 2:
        return
    interval = float(np.median(np.diff(t)))
    needed = required_pose_rate(fps, speed)
    if interval * needed > 1.0 + 1e-6:
        raise RenderSettingsError(
            f"--fps {fps:g} at --speed {speed:g} needs /telesurg/pose at >= {needed:g} Hz, "
            f"{path} has {1.0 / interval:g} Hz (lower --fps, raise --speed, or rerun with "
            f"--set simulation.pose_rate={math.ceil(needed):d})")


def overlay_text(t: float, delays: tuple[float, float], sync_norm: float, speed: float,
                 extra: list[tuple[str, str]] = (), sync_unit: str = "rad", sync_label: str = "|sync error|",
                 sync_digits: int = 4) -> tuple[str, str]:
    """Left and right columns of the top-left overlay; ``extra`` (label, value) rows go below
    (the video's: the control law, the tissue, and the penetration in unilateral contact).
    ``sync_unit``: "rad", or "rad, m" for an arm with a slide joint (the norm then mixes both);
    a task-space run's is its tip error, ``"|tip error|"`` in "mm"."""
    rate = "" if speed == 1.0 else f"   ({speed:g}x)"
    labels = ["sim time", "delay T_f / T_b", sync_label, *(label for label, _ in extra)]
    values = [f"{t:6.2f} s{rate}", f"{delays[0] * 1e3:g} / {delays[1] * 1e3:g} ms",
              f"{sync_norm:.{sync_digits}f} {sync_unit}", *(value for _, value in extra)]
    return "\n".join(labels), "\n".join(values)


def task_overlay_rows(orientation: np.ndarray, feedback: np.ndarray, clutch: np.ndarray) -> list[list]:
    """A task-space run's overlay rows per frame: the orientation error (rad, shown in deg), ``|F_m|`` the
    master renders (N) and the clutch (pressed where > 0.5)."""
    return [[("orientation error", f"{math.degrees(float(o)):.2f} deg"), ("|F_m| rendered", f"{float(f):.2f} N"),
             ("clutch", "pressed" if c > 0.5 else "released")] for o, f, c in zip(orientation, feedback, clutch)]


def heart_motion(scenario, times: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """(a(t) in N, w_s(t) in m) at ``times``, from the scenario's motion kernel (MODELS.md 4): the
    active force and the heart surface's displacement, what the video's tissue dome pulses with and
    rises and falls by in either contact mode. None for a tissue of the user's own (its surface is
    then read from the logged tissue body)."""
    from telesurg import motion
    from telesurg.scenario import is_import_path

    if is_import_path(scenario.tissue.model):
        return None
    chosen = motion.MOTIONS[scenario.tissue.motion]
    params = chosen.pack(scenario.tissue)
    values = np.array([motion.motion(chosen.CODE, params, 0, float(t))[:2] for t in times]).reshape(-1, 2)
    return values[:, 0], values[:, 1]


def surface_beat(scenario, times: np.ndarray) -> np.ndarray | None:
    """w_s(t) (m) at ``times`` (:func:`heart_motion`), None for a tissue of the user's own."""
    motion = heart_motion(scenario, times)
    return None if motion is None else motion[1]


def pulse_fractions(active: np.ndarray) -> np.ndarray:
    """a(t) over its largest magnitude, in [-1, 1] (zeros when a is zero throughout)."""
    peak = float(np.max(np.abs(active))) if len(active) else 0.0
    return np.asarray(active, dtype=float) / peak if peak > 0 else np.zeros(len(active))


def pulse_colour(rgba, fraction: float) -> tuple[float, float, float, float]:
    """The tissue surface's colour at a(t) = fraction of its peak: PULSE_GAIN brighter at the peak,
    as much darker at the trough (the flush of a beating heart)."""
    gain = 1.0 + PULSE_GAIN * max(-1.0, min(1.0, fraction))
    r, g, b, a = (float(v) for v in rgba)
    return (min(1.0, r * gain), min(1.0, g * gain), min(1.0, b * gain), a)


def _progress(total: int, enabled: bool | None):
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="frame", desc="rendering", dynamic_ncols=True, leave=False)


class _Encoder:
    """RGB frames into imageio-ffmpeg's ffmpeg (libx264), as a context manager.

    ffmpeg runs in its own session (a Ctrl-C reaches only telesurg, which stops it) with its
    stderr in a temporary file, so a failure is reported as its last meaningful line.
    """

    def __init__(self, path: Path, width: int, height: int, fps: float) -> None:
        from fractions import Fraction

        rate = Fraction(fps).limit_denominator()
        command = [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-f", "rawvideo", "-vcodec", "rawvideo",
                   "-s", f"{width}x{height}", "-pix_fmt", "rgb24", "-r", str(rate), "-i", "-", "-an",
                   "-vcodec", "libx264", "-pix_fmt", "yuv420p", "-v", "error", *X264_OPTIONS, str(path)]
        self._log = tempfile.TemporaryFile()
        self._process = None
        # SIGINT and SIGTERM wait while ffmpeg starts: a signal inside Popen could leave it running,
        # out of reach, to write the partial file after telesurg removed it. One that came meanwhile
        # stops ffmpeg before it is let through (its handler may raise before __exit__ can).
        stops = {signal.SIGINT, signal.SIGTERM}
        held = signal.pthread_sigmask(signal.SIG_BLOCK, stops)
        try:
            self._process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                             stderr=self._log, start_new_session=True)
        except OSError as exc:
            self._log.close()
            raise RenderError(f"cannot start ffmpeg: {exc}") from None
        finally:
            if self._process is not None and stops & signal.sigpending():
                self._process.kill()
                self._process.wait()
            signal.pthread_sigmask(signal.SIG_SETMASK, held)

    def write(self, frame: np.ndarray) -> None:
        try:
            self._process.stdin.write(frame.data)
        except OSError:  # BrokenPipeError: ffmpeg has exited
            self._process.stdin = None
            self._process.wait()
            raise RenderError(f"ffmpeg failed: {self._error()}") from None

    def _error(self) -> str:
        self._log.seek(0)
        text = self._log.read().decode(errors="replace")
        return ffmpeg_error_line(text) or f"exit status {self._process.returncode}"

    def __enter__(self) -> _Encoder:
        return self

    def __exit__(self, exc_type, *exc: object) -> None:
        process = self._process
        try:
            if exc_type is not None:  # an error or an interrupt: the file is abandoned
                process.kill()
                process.wait()
                return
            try:
                if process.stdin is not None:
                    process.stdin.close()
            except OSError:
                pass
            if process.wait() != 0:
                raise RenderError(f"ffmpeg failed: {self._error()}")
        finally:
            if process.stdin is not None:
                try:
                    process.stdin.close()
                except OSError:
                    pass
            self._log.close()


# --- MuJoCo glue -------------------------------------------------------------------------------------


def _gl_context(width: int, height: int):
    """An offscreen GL context of the MUJOCO_GL backend, chosen here rather than at mujoco's import."""
    backend = os.environ.get("MUJOCO_GL", "egl").lower()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # GLFW reports a failed init as warnings, then carries on
            context = _make_context(backend, width, height)
    except Exception as exc:  # ImportError, RuntimeError, OpenGL errors, GLFWError: all mean "no context"
        raise RenderError(f"cannot create an offscreen OpenGL context with MUJOCO_GL={backend}: "
                          f"{type(exc).__name__}: {exc}".replace("\n", " ")) from None
    return context


def _make_context(backend: str, width: int, height: int):
    if backend == "egl":
        from mujoco.egl import GLContext
    elif backend == "osmesa":
        from mujoco.osmesa import GLContext
    else:
        GLContext = mujoco.GLContext
    context = GLContext(width, height)
    context.make_current()
    return context


class OffscreenScene:
    """One log's model, rendered offscreen: joint positions and tip forces in, RGB frames out."""

    def __init__(self, model: mujoco.MjModel, width: int, height: int, camera: str | None,
                 attached: bool, rest_height: float, views: TaskViews | None = None) -> None:
        self.model, self.width, self.height = model, width, height
        self.data = mujoco.MjData(model)
        self.views = views  # a task-space run's: the slave's tip close, the master in an inset
        self.camera = views.tip if views is not None else _camera(model, camera, width / height)
        self._main_camera = None  # the main view's mjvGLCamera, when the inset is drawn after it
        self.attached = attached
        self.rest_height = rest_height  # m, tissue surface under the slave tip at t = 0
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        self._gl = _gl_context(width, height)
        self.context = mujoco.MjrContext(model, font_scale(width, height))
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self.context)
        self.scene = mujoco.MjvScene(model, maxgeom=model.ngeom + 32)
        # Frames narrower than FRAMING_ASPECT widen the field of view past the backdrop's top corner
        # (black without the skybox), so they keep the skybox.
        if (_optional_id(model, mujoco.mjtObj.mjOBJ_GEOM, "backdrop") is not None
                and width / height >= FRAMING_ASPECT - 1e-9 and views is None):
            self.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0  # hidden by the backdrop; 10-20% of a frame
        self.option = mujoco.MjvOption()
        self.option.sitegroup[:] = 0  # sites are for the code, not the audience
        self._perturb = mujoco.MjvPerturb()
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._pixels = np.empty((height, width, 3), dtype=np.uint8)
        self._frame = np.empty_like(self._pixels)
        self._tips = [_optional_id(model, mujoco.mjtObj.mjOBJ_SITE, f"{s}/tip") for s in ("master", "slave")]
        tip_geoms = [_optional_id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{s}/tip") for s in ("master", "slave")]
        # Arrows start on the tip ball's surface, so even a small force shows outside the ball, and
        # on its camera side (-y) by the link's radius, so one along the link is drawn in front of it.
        self._tip_radii = [float(model.geom_size[g][0]) if g is not None else 0.0 for g in tip_geoms]
        links = [_optional_id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{s}/link2") for s in ("master", "slave")]
        self._link_radii = [float(model.geom_size[g][0]) if g is not None else 0.0 for g in links]
        # labels float above each arm: planar2's over its shoulder; an MJCF arm's over its highest body
        self._shoulders = [_optional_id(model, mujoco.mjtObj.mjOBJ_BODY, f"{s}/link1")
                           if _optional_id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{s}/link2") is not None else None
                           for s in ("master", "slave")]
        self._arm_bodies = [[b for b in range(model.nbody) if model.body(b).name.startswith(f"{s}/")]
                            for s in ("master", "slave")]
        tip_geom = _optional_id(model, mujoco.mjtObj.mjOBJ_GEOM, "slave/tip")
        self._tip_radius = float(model.geom_size[tip_geom][0]) if tip_geom is not None else 0.0
        self._surface = _TissueSurface.find(model)
        if self._surface is not None:
            # The height field replaces the static ellipsoid in the video.
            self.option.geomgroup[int(model.geom_group[self._surface.geom])] = 1
            ellipsoid = _optional_id(model, mujoco.mjtObj.mjOBJ_GEOM, "tissue")
            if ellipsoid is not None:
                model.geom_group[ellipsoid] = mujoco.mjNGROUP - 1
                self.option.geomgroup[mujoco.mjNGROUP - 1] = 0
        floor = _optional_id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        self._floor_height = float(model.geom_pos[floor][2]) if floor is not None else None
        self._stand_top = rest_height
        material = int(model.geom_matid[self._surface.geom]) if self._surface is not None else -1
        self._surface_material = material if material >= 0 else None
        self._surface_rgba = tuple(model.mat_rgba[material]) if material >= 0 else None
        pedestal = _optional_id(model, mujoco.mjtObj.mjOBJ_MATERIAL, "pedestal")
        self._column_colour = tuple(model.mat_rgba[pedestal]) if pedestal is not None else TRAY_COLOUR

    def frame(self, qpos: np.ndarray, force_master: np.ndarray, force_slave: np.ndarray,
              overlay: tuple[str, str], beat: float | None = None, pulse: float | None = None) -> np.ndarray:
        """Render one frame: (height, width, 3) uint8, top row first (overwritten by the next call).

        ``beat`` is the heart surface's displacement w_s(t) (m, :func:`heart_motion`): the dome's
        top is drawn at rest_height + beat. None: at the logged tissue body's height (unilateral)
        or at rest (attached). ``pulse`` is a(t) over its peak (:func:`pulse_fractions`): the
        surface's colour flushes with it (:func:`pulse_colour`); None keeps the material's colour.
        """
        m, d = self.model, self.data
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_camlight(m, d)
        if self._surface is not None:
            self._shape_tissue(beat)
            if self._surface_material is not None:
                m.mat_rgba[self._surface_material] = (self._surface_rgba if pulse is None
                                                      else pulse_colour(self._surface_rgba, pulse))
        if self.views is None:
            self._render_view(self.camera, self._rect, force_master, force_slave)
        else:
            self._render_view(self.camera, self._rect, force_master, force_slave, TIP_VIEW_ARROW_WIDTH,
                              self.views.arrow_offset)
            self._main_camera = self.view_camera()
            border = self.views.border
            mujoco.mjr_rectangle(mujoco.MjrRect(self.views.inset.left - border, self.views.inset.bottom - border,
                                                self.views.inset.width + 2 * border,
                                                self.views.inset.height + 2 * border),
                                 *INSET_BORDER_COLOUR, 1.0)
            self._render_view(self.views.master, self.views.inset, force_master, force_slave)
        self._draw_text(overlay)
        mujoco.mjr_readPixels(self._pixels, None, self._rect, self.context)
        np.copyto(self._frame, self._pixels[::-1])  # OpenGL's rows start at the bottom
        return self._frame

    def _render_view(self, camera: mujoco.MjvCamera, rect: mujoco.MjrRect, force_master: np.ndarray,
                     force_slave: np.ndarray, arrow_cap: float = ARROW_WIDTH, slave_offset=None) -> None:
        """The scene from ``camera`` into ``rect``: the model, the tissue's stand and the tip forces
        (arrows at most ``arrow_cap`` m thick; the slave's moved by ``slave_offset`` m, if given)."""
        m, d = self.model, self.data
        mujoco.mjv_updateScene(m, d, self.option, self._perturb, camera, mujoco.mjtCatBit.mjCAT_ALL, self.scene)
        if self._surface is not None and self._floor_height is not None:
            self._add_stand()
        for side, site, radius, front, force, colour in zip(
                (0, 1), self._tips, self._tip_radii, self._link_radii, (force_master, force_slave),
                (OPERATOR_FORCE_COLOUR, TISSUE_FORCE_COLOUR)):
            if site is not None:
                segment = arrow_segment(d.site_xpos[site], radius, force, front)
                if segment is not None and side == 1 and slave_offset is not None:
                    segment = tuple(np.add(end, slave_offset) for end in segment)
                self._add_arrow(segment, colour, arrow_cap)
        mujoco.mjr_render(rect, self.scene, self.context)

    def view_camera(self) -> mujoco.MjvGLCamera:
        """The camera the last frame's main view was seen from: mjr_render's mono view, the mean of the
        two eyes. (scene.camera[0] alone is the left eye, ``model.vis.global_.ipd / 2`` to the side.)
        """
        if self.views is not None and self._main_camera is not None:
            return self._main_camera
        return mujoco.mjv_averageCamera(self.scene.camera[0], self.scene.camera[1])

    def close(self) -> None:
        """Free the scene's MuJoCo render context and its GL context."""
        self.context.free()
        self._gl.free()

    def _shape_tissue(self, beat: float | None) -> None:
        """Write the tissue surface for this frame: beating with the heart motion, and under the tip
        dented (or, attached, pulled up) to the tip."""
        s, m, d = self._surface, self.model, self.data
        body = d.xpos[m.geom_bodyid[s.geom]]
        lowered = self._tip_radius  # draw the surface under the tip ball, not through its centre
        self._stand_top = self.rest_height - lowered - TISSUE_THICKNESS * s.scale
        # The height field's frame sits just under the stand's top whatever the tissue body does,
        # so its side walls stay hidden in the stand; the heights below are world heights anyway.
        d.geom_xpos[s.geom][2] = self._stand_top - 0.5 * TRAY_HALF_THICKNESS * s.scale
        tip = d.site_xpos[self._tips[1]] if self._tips[1] is not None else body
        if beat is not None:  # the heart surface, as the physics has it (MODELS.md 3-4)
            level = self.rest_height + beat
        else:  # a tissue of the user's own: its logged body height (unilateral), else at rest
            level = self.rest_height if self.attached else body[2]
        # Attached, the surface under the tip is at the tip, whichever way it moves; unilateral, the
        # tip dents the surface only while pressing in.
        contact = tip[2] if self.attached else min(level, tip[2])
        heights = tissue_heights(s.x, s.y, TISSUE_THICKNESS * s.scale, self.rest_height - lowered, level - lowered,
                                 contact - lowered, tip[0] - d.geom_xpos[s.geom][0], DENT_RADIUS * s.scale)
        elevation = (heights - d.geom_xpos[s.geom][2]) / s.elevation_range
        m.hfield_data[s.address:s.address + heights.size] = np.clip(elevation, 0.0, 1.0).ravel()
        mujoco.mjr_uploadHField(m, self.context, s.hfield)

    def _add_stand(self) -> None:
        """The tissue's stand: a box from the floor to the drawn tissue's base, under its rest pose."""
        s, d = self._surface, self.data
        centre = d.geom_xpos[s.geom]
        top, bottom = self._stand_top, self._floor_height
        k = s.scale
        tray_bottom = top - 2 * TRAY_HALF_THICKNESS * k
        if tray_bottom <= bottom:
            return
        for half, middle, colour in (
                ((s.half_size[0] + 0.02 * k, s.half_size[1] + 0.02 * k, TRAY_HALF_THICKNESS * k),
                 top - TRAY_HALF_THICKNESS * k, TRAY_COLOUR),
                ((COLUMN_HALF_WIDTH * k, COLUMN_HALF_WIDTH * k, (tray_bottom - bottom) / 2),
                 (tray_bottom + bottom) / 2, self._column_colour)):
            geom = self._new_geom()
            if geom is None:
                return
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_BOX, np.array(half),
                                np.array([centre[0], centre[1], middle]), np.eye(3).ravel(),
                                np.array(colour, dtype=np.float32))

    def _add_arrow(self, segment, colour: tuple, cap: float = ARROW_WIDTH) -> None:
        if segment is None:
            return
        geom = self._new_geom()
        if geom is None:
            return
        start, end = np.asarray(segment[0]), np.asarray(segment[1])
        length = float(np.linalg.norm(end - start))
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), np.zeros(9),
                            np.array(colour, dtype=np.float32))
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, min(arrow_width(length), cap), start,
                             start + (end - start) / ARROW_DRAWN_FRACTION)
        geom.emission = 0.25

    def _new_geom(self):
        scene = self.scene
        if scene.ngeom >= scene.maxgeom:
            return None
        scene.ngeom += 1
        return scene.geoms[scene.ngeom - 1]

    def _draw_text(self, overlay: tuple[str, str]) -> None:
        if self.views is not None:
            self._draw_task_text(overlay)
            return
        con, rect = self.context, self._rect
        glcam = self.view_camera()
        # The top-left overlay's extent (a fraction of the frame from the left, and its bottom edge from
        # the bottom), from its font: mjr_overlay spaces lines by about 1.25 character heights.
        labels, values = overlay[0].split("\n"), overlay[1].split("\n")
        def text_width(lines):
            return max(sum(con.charWidth[ord(c)] for c in line) for line in lines)
        box_right = (text_width(labels) + text_width(values) + 3 * con.charWidth[ord("m")]) / self.width
        box_bottom = 1.0 - 1.25 * len(labels) * con.charHeight / self.height
        for body, bodies, label in zip(self._shoulders, self._arm_bodies, ("master", "slave")):
            if body is not None:
                anchor = self.data.xpos[body] + np.array([0.5, 0.0, 0.3])
            elif bodies:
                heights = self.data.xpos[bodies]
                top = heights[np.argmax(heights[:, 2])]
                anchor = np.array([top[0], top[1], top[2] + 0.08])
            else:
                continue
            where = project(anchor, np.asarray(glcam.pos), np.asarray(glcam.forward), np.asarray(glcam.up),
                            glcam.frustum_near, glcam.frustum_bottom, glcam.frustum_top,
                            self.width / self.height)
            if where is None:
                continue
            text_width = sum(con.charWidthBig[ord(c)] for c in label) / self.width
            x, y = where[0] - text_width / 2, where[1]
            if x < box_right:  # under the top-left overlay: just below it instead
                y = min(y, box_bottom - con.charHeightBig / self.height)
            mujoco.mjr_text(mujoco.mjtFont.mjFONT_BIG, label, con, x, y, *LABEL_COLOUR)
        # mjr_text places text in the viewport of the last call: labels before the overlays.
        mujoco.mjr_overlay(mujoco.mjtFont.mjFONT_NORMAL, mujoco.mjtGridPos.mjGRID_TOPLEFT, rect,
                           overlay[0], overlay[1], con)
        mujoco.mjr_overlay(mujoco.mjtFont.mjFONT_NORMAL, mujoco.mjtGridPos.mjGRID_BOTTOMRIGHT, rect,
                           "arrows: force on each tip\ngreen: operator F_h\nblue: tissue -F_e",
                           f"{0.1 / FORCE_SCALE:g} N = 10 cm\n\n", con)


    def _draw_task_text(self, overlay: tuple[str, str]) -> None:
        """A task-space run's text: the overlay and the legend as a joint-space run's, each view named."""
        con, rect, views = self.context, self._rect, self.views
        big = self.width >= 960  # narrower, the big font's label would run into the top-left overlay
        mujoco.mjr_overlay(mujoco.mjtFont.mjFONT_BIG if big else mujoco.mjtFont.mjFONT_NORMAL,
                           mujoco.mjtGridPos.mjGRID_TOPRIGHT, rect, views.tip_label, "", con)
        mujoco.mjr_overlay(mujoco.mjtFont.mjFONT_NORMAL, mujoco.mjtGridPos.mjGRID_TOPLEFT, views.inset,
                           views.master_label, "", con)
        mujoco.mjr_overlay(mujoco.mjtFont.mjFONT_NORMAL, mujoco.mjtGridPos.mjGRID_TOPLEFT, rect,
                           overlay[0], overlay[1], con)
        mujoco.mjr_overlay(mujoco.mjtFont.mjFONT_NORMAL, mujoco.mjtGridPos.mjGRID_BOTTOMRIGHT, rect,
                           "arrows: force on each tip\ngreen: operator F_h\nblue: tissue -F_e",
                           f"{0.1 / FORCE_SCALE:g} N = 10 cm\n\n", con)


@dataclass(frozen=True)
class TaskViews:
    """A task-space run's two cameras (free cameras, fixed over the video): ``tip`` looks at the
    slave's tip and the tissue under it at the start, from TIP_VIEW_HALF_WIDTHS half-widths of the
    tissue away, filling the frame; ``master`` frames the master's geoms, drawn in ``inset`` (the
    frame's bottom left). Both look the way the model's ``video`` camera does (its azimuth), or
    along +y without one."""

    tip: mujoco.MjvCamera
    master: mujoco.MjvCamera
    inset: mujoco.MjrRect
    border: int
    tip_label: str
    master_label: str
    arrow_offset: np.ndarray  # m: the slave's arrow, beside the instrument's shaft on the camera's side

    @classmethod
    def of(cls, model: mujoco.MjModel, qpos: np.ndarray, width: int, height: int,
           arms: tuple[str, str] = ("", "")) -> TaskViews:
        """The two views for ``model`` at ``qpos`` (the run's start) in a frame of ``width`` x ``height`` pixels."""
        data = mujoco.MjData(model)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        azimuth = _video_azimuth(model, data)
        fovy = float(model.vis.global_.fovy)
        surface = _TissueSurface.find(model)
        tip_site = _optional_id(model, mujoco.mjtObj.mjOBJ_SITE, "slave/tip")
        tip = np.array(data.site_xpos[tip_site]) if tip_site is not None else np.array(model.stat.center)
        if surface is not None:
            distance = TIP_VIEW_HALF_WIDTHS * surface.half_size[0]
            lookat = tip - np.array([0.0, 0.0, 0.12 * surface.half_size[0]])  # the tip a little above centre
        else:
            distance, lookat = TIP_VIEW_DISTANCE_NO_TISSUE, tip
        tip_camera = free_camera(lookat, distance, azimuth, TIP_VIEW_ELEVATION)
        shaft = _optional_id(model, mujoco.mjtObj.mjOBJ_GEOM, "slave/shaft")
        clearance = (float(model.geom_size[shaft][0]) if shaft is not None else 0.0) \
            + TIP_VIEW_ARROW_WIDTH + TIP_VIEW_ARROW_CLEARANCE
        towards = -np.array([math.cos(math.radians(azimuth)), math.sin(math.radians(azimuth)), 0.0])

        inset_w = 2 * round(width * INSET_SHARE / 2)
        inset_h = 2 * round(height * INSET_SHARE / 2)
        pixels = max(1, round(height / 720))
        margin, border = INSET_MARGIN * pixels, INSET_BORDER * pixels
        inset = mujoco.MjrRect(margin + border, margin + border, inset_w, inset_h)
        points = _side_points(model, data, "master")
        if len(points) == 0:
            points = np.array([model.stat.center])
        centre, distance = framing(points, azimuth, INSET_ELEVATION, fovy, inset_w / inset_h, INSET_FILL)
        master_camera = free_camera(centre, distance, azimuth, INSET_ELEVATION)
        master_arm, slave_arm = (f" ({name})" if name else "" for name in arms)
        return cls(tip_camera, master_camera, inset, border, f"slave{slave_arm}: the tip at the tissue",
                   f"master{master_arm}", clearance * towards)


def free_camera(lookat, distance: float, azimuth: float, elevation: float) -> mujoco.MjvCamera:
    """A MuJoCo free camera looking at ``lookat`` (m) from ``distance`` (m), at ``azimuth`` and ``elevation`` (deg)."""
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:] = lookat
    camera.distance, camera.azimuth, camera.elevation = float(distance), float(azimuth), float(elevation)
    return camera


def _video_azimuth(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """The azimuth (deg, MuJoCo's free camera's) the model's DEFAULT_CAMERA looks along; 90 (+y) without one."""
    cam = _optional_id(model, mujoco.mjtObj.mjOBJ_CAMERA, DEFAULT_CAMERA)
    if cam is None:
        return 90.0
    forward = -np.asarray(data.cam_xmat[cam]).reshape(3, 3)[:, 2]
    if math.hypot(forward[0], forward[1]) < 1e-6:
        return 90.0
    return math.degrees(math.atan2(forward[1], forward[0]))


def _side_points(model: mujoco.MjModel, data: mujoco.MjData, side: str) -> np.ndarray:
    """World points bounding one arm's visible geoms: the corners of each geom's bounding box."""
    bodies = {b for b in range(model.nbody) if model.body(b).name.startswith(f"{side}/")}
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    points = []
    for g in range(model.ngeom):
        if model.geom_bodyid[g] in bodies and model.geom_rgba[g][3] > 0:
            box = model.geom_aabb[g]  # centre (3) and half sizes (3), in the geom's frame
            local = box[:3] + corners * box[3:]
            points.append(data.geom_xpos[g] + local @ np.asarray(data.geom_xmat[g]).reshape(3, 3).T)
    return np.concatenate(points) if points else np.empty((0, 3))


def framing(points: np.ndarray, azimuth: float, elevation: float, fovy: float, aspect: float,
            fill: float) -> tuple[np.ndarray, float]:
    """(lookat, distance) of a free camera at ``azimuth`` and ``elevation`` (deg) whose view of
    ``points`` fills ``fill`` of its height or width, whichever binds (an orthographic estimate)."""
    a, e = math.radians(azimuth), math.radians(elevation)
    forward = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    low, high = points.min(axis=0), points.max(axis=0)
    centre = (low + high) / 2
    across = np.ptp(points @ right)
    tall = np.ptp(points @ up)
    deep = np.ptp(points @ forward)
    half = math.tan(math.radians(fovy) / 2)
    distance = max(tall / (2 * half * fill), across / (2 * half * aspect * fill)) + deep / 2
    return centre, distance


@dataclass(frozen=True)
class _TissueSurface:
    """The ``tissue`` height field of the scene and its grid, if the model has one."""

    hfield: int
    geom: int
    address: int  # into model.hfield_data
    x: np.ndarray  # (ncol,) m, grid in the geom frame
    y: np.ndarray  # (nrow,)
    half_size: tuple[float, float]
    elevation_range: float  # m, elevation 1 above the geom frame

    @property
    def scale(self) -> float:
        """The drawn tissue's size against planar2's (models/scene.xml's height field, 0.24 m half-width):
        thicknesses and the dent scale with it, so a small arm's tissue looks as planar2's does."""
        return self.half_size[0] / PLANAR_HALF_WIDTH

    @classmethod
    def find(cls, model: mujoco.MjModel) -> _TissueSurface | None:
        hfield = _optional_id(model, mujoco.mjtObj.mjOBJ_HFIELD, "tissue")
        geom = _optional_id(model, mujoco.mjtObj.mjOBJ_GEOM, "tissue/surface")
        if hfield is None or geom is None or model.geom_dataid[geom] != hfield:
            return None
        size = model.hfield_size[hfield]
        return cls(hfield, geom, int(model.hfield_adr[hfield]),
                   np.linspace(-size[0], size[0], int(model.hfield_ncol[hfield])),
                   np.linspace(-size[1], size[1], int(model.hfield_nrow[hfield])),
                   (float(size[0]), float(size[1])), float(size[2]))


def _optional_id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int | None:
    i = mujoco.mj_name2id(model, kind, name)
    return None if i < 0 else i


def _camera(model: mujoco.MjModel, name: str | None, aspect: float) -> mujoco.MjvCamera:
    """The named MJCF camera (DEFAULT_CAMERA if None, else the free camera), framed for ``aspect``."""
    names = [model.camera(i).name for i in range(model.ncam)]
    if name is None:
        name = DEFAULT_CAMERA if DEFAULT_CAMERA in names else FREE_CAMERA
    camera = mujoco.MjvCamera()
    if name == FREE_CAMERA:
        mujoco.mjv_defaultFreeCamera(model, camera)
        model.vis.global_.fovy = widened_fovy(model.vis.global_.fovy, aspect)
        return camera
    if name not in names:
        allowed = ", ".join(repr(n) for n in [*names, FREE_CAMERA])
        raise RenderSettingsError(f"--camera {name!r}: not a camera of the logged model; allowed: {allowed}")
    camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
    camera.fixedcamid = names.index(name)
    model.cam_fovy[camera.fixedcamid] = widened_fovy(model.cam_fovy[camera.fixedcamid], aspect)
    return camera


# --- pure maths --------------------------------------------------------------------------------------


#: ffmpeg's closing lines that repeat, rather than say, what went wrong.
_FFMPEG_GENERIC = ("conversion failed", "exiting normally", "error splitting the argument list",
                   "error opening output files")


def ffmpeg_error_line(stderr: str) -> str:
    """The last line of ffmpeg's stderr that says what went wrong ('' if none), on one line."""
    lines = [line.strip() for line in stderr.splitlines() if line.strip()]
    for line in reversed(lines):
        if not line.lower().startswith(_FFMPEG_GENERIC):
            return line
    return lines[-1] if lines else ""


def required_pose_rate(fps: float, speed: float) -> float:
    """Pose samples per sim second a video needs: one per frame, frames speed / fps sim seconds apart."""
    return fps / speed


def frame_times(start: float, end: float, fps: float, speed: float) -> np.ndarray:
    """Sim time of every frame: start + i speed / fps, for each that is <= end."""
    step = speed / fps
    count = int(math.floor((end - start) / step + 1e-9)) + 1
    return start + step * np.arange(count)


def resample(t: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """values (n, k) sampled at times t (n,), linearly interpolated at ``at`` (held beyond the ends)."""
    values = np.asarray(values, dtype=float).reshape(len(t), -1)
    if len(t) == 1:
        return np.repeat(values, len(at), axis=0)
    i = np.clip(np.searchsorted(t, at, side="right") - 1, 0, len(t) - 2)
    w = np.clip((at - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0)[:, None]
    return values[i] * (1.0 - w) + values[i + 1] * w


def tissue_heights(x: np.ndarray, y: np.ndarray, thickness: float, rest: float, level: float,
                   contact: float, tip_x: float, dent_radius: float) -> np.ndarray:
    """World heights (len(y), len(x)) of the drawn tissue over a grid centred on the tissue.

    The tissue is an elliptical dome over the grid's rectangle, rising from
    its base (rest - thickness, where the stand is) to ``level`` at the centre;
    outside the ellipse it sinks to 1 cm below the base, hidden in the stand.
    The dome's profile is linear in the ellipse's level set near the rim
    (RIM_BLEND), so the drawn surface meets the stand along the ellipse rather
    than along the grid's cells. The rim stays on the base, so a beat (``level``
    != ``rest``) swells the dome.
    Under the tip the surface is displaced to ``contact`` by a Gaussian bump of
    standard deviation ``dent_radius``, tapered to zero at the rim; it never
    sinks below 1 cm above the base.
    """
    half_x, half_y = abs(x[-1]), abs(y[-1])
    xx, yy = np.meshgrid(x, y)
    level_set = 1.0 - (xx / half_x) ** 2 - (yy / half_y) ** 2  # 1 at the centre, 0 on the rim
    inside = np.clip(level_set, 0.0, None)
    profile = _dome_profile(level_set)
    base = rest - thickness
    heights = base + profile * (level - base)
    taper_at_tip = max(1.0 - (tip_x / half_x) ** 2, 1e-3)
    under_tip = base + float(_dome_profile(np.array(taper_at_tip))) * (level - base)
    bump = np.exp(-((xx - tip_x) ** 2 + yy ** 2) / (2.0 * dent_radius ** 2)) * inside / taper_at_tip
    heights += (contact - under_tip) * bump
    # Pressed flat, never through the stand; outside the rim, no lower than 1 cm under the base.
    floor = np.where(level_set > 0.0, base + 0.01 * profile, base - 0.01)
    return np.maximum(heights, floor)


RIM_BLEND = 0.15  # level set of the ellipse under which the dome's profile is linear (about 2 grid cells)


def _dome_profile(level_set: np.ndarray) -> np.ndarray:
    """sqrt(level_set) (an ellipsoid's cap), linear below RIM_BLEND and through the rim (< 0 outside)."""
    return np.where(level_set >= RIM_BLEND, np.sqrt(np.maximum(level_set, RIM_BLEND)),
                    level_set / math.sqrt(RIM_BLEND))


def arrow_width(length: float) -> float:
    """Shaft radius (m) of an arrow ``length`` m long: ARROW_WIDTH, thinner for short arrows."""
    return min(ARROW_WIDTH, 0.25 * length)


def font_scale(width: int, height: int) -> int:
    """MuJoCo font scale (percent): text about 1/30 of the height of a 16:9 frame as wide as this one.

    Portrait and narrow frames are scaled by their width, so the overlay fits across them.
    """
    size = min(height, width * 9 / 16)
    return 100 if size <= 540 else 150 if size <= 800 else 200


def widened_fovy(fovy: float, aspect: float, framing_aspect: float = FRAMING_ASPECT) -> float:
    """Vertical field of view (deg) that keeps a camera's horizontal extent in a narrower frame."""
    if aspect >= framing_aspect:
        return float(fovy)
    half = math.radians(fovy) / 2
    return math.degrees(2 * math.atan(math.tan(half) * framing_aspect / aspect))


def project(point: np.ndarray, eye: np.ndarray, forward: np.ndarray, up: np.ndarray, near: float,
            bottom: float, top: float, aspect: float) -> tuple[float, float] | None:
    """Viewport coordinates (0..1, origin bottom left) of a world point seen by a perspective camera.

    The camera is MuJoCo's mjvGLCamera (frustum at the near plane, centred
    horizontally, half-width aspect * half-height); None behind the camera.
    """
    offset = point - eye
    depth = float(offset @ forward)
    if depth <= 0:
        return None
    right = np.cross(forward, up)
    half_height = (top - bottom) / 2
    x = float(offset @ right) * near / depth
    y = float(offset @ up) * near / depth
    return 0.5 + x / (2 * aspect * half_height), (y - bottom) / (top - bottom)
