"""Choose MuJoCo's offscreen OpenGL backend before mujoco is imported: EGL, else OSMesa.

mujoco binds its GL backend from ``MUJOCO_GL`` when it is imported, and
PyOpenGL binds its platform once per process, so a failed EGL attempt cannot
be retried as OSMesa in the same process. Each backend is therefore probed in
a short-lived child process, and this module imports neither mujoco nor
OpenGL itself.
"""

from __future__ import annotations

import os
import subprocess
import sys

PROBE_TIMEOUT = 60.0  # s; a probe only imports mujoco and makes a 16 x 16 context

_PROBE = "from mujoco.{0} import GLContext\nc = GLContext(16, 16)\nc.make_current()\nc.free()\n"


class NoOffscreenGL(RuntimeError):
    """Neither EGL nor OSMesa can create an offscreen OpenGL context here."""


def probe(backend: str) -> str | None:
    """None if an offscreen ``backend`` ("egl" or "osmesa") context can be made here, else why not."""
    env = {**os.environ, "MUJOCO_GL": backend}
    try:
        proc = subprocess.run([sys.executable, "-c", _PROBE.format(backend)], env=env,
                              capture_output=True, text=True, timeout=PROBE_TIMEOUT)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"{type(exc).__name__}: {exc}"
    if proc.returncode == 0:
        return None
    lines = [line.strip() for line in proc.stderr.splitlines() if line.strip()]
    return lines[-1] if lines else f"probe exited with status {proc.returncode}"


def select_backend() -> str | None:
    """Set ``MUJOCO_GL`` to egl, or to osmesa where EGL fails, unless the user set it.

    Returns a one-line notice when it fell back to OSMesa, else None. Raises
    :class:`NoOffscreenGL` when neither backend works. Call it before mujoco
    is imported.
    """
    if os.environ.get("MUJOCO_GL"):
        return None
    egl = probe("egl")
    if egl is None:
        os.environ["MUJOCO_GL"] = "egl"
        return None
    osmesa = probe("osmesa")
    if osmesa is None:
        os.environ["MUJOCO_GL"] = "osmesa"
        return f"EGL is not available ({egl}); rendering with OSMesa instead (slower)"
    raise NoOffscreenGL(f"no offscreen OpenGL backend: EGL failed ({egl}); OSMesa failed ({osmesa})")
