"""Choose MuJoCo's offscreen OpenGL backend before mujoco is imported: EGL, else OSMesa.

mujoco binds its GL backend from ``MUJOCO_GL`` when it is imported, and
PyOpenGL binds its platform once per process, so a failed EGL attempt cannot
be retried as OSMesa in the same process. Each backend is therefore probed in
a short-lived child process, and this module imports neither mujoco nor
OpenGL itself. A ``MUJOCO_GL`` the user set is checked the same way: it must
be one of ALLOWED and make a context in a child process, else the command
stops with one line saying so.
"""

from __future__ import annotations

import os
import subprocess
import sys

ALLOWED = ("egl", "osmesa", "glfw")  # MUJOCO_GL values telesurg renders with
PROBE_TIMEOUT = 60.0  # s; a probe only imports mujoco and makes a 16 x 16 context

# The probe does what a render does first: a context made current, then MuJoCo's renderer context on
# it. Warnings are errors: GLFW reports a failed init (no display) as warnings and carries on.
_PROBE = """\
import os, sys, warnings
warnings.simplefilter("error")
try:
    import mujoco
    from mujoco.{0} import GLContext
    c = GLContext(16, 16)
    c.make_current()
    model = mujoco.MjModel.from_xml_string("<mujoco/>")
    mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100).free()
    c.free()
except BaseException as exc:
    reason = " ".join(f"{{type(exc).__name__}}: {{exc}}".split())
    sys.stderr.write(f"{1}{{reason}}\\n")
    sys.stderr.flush()
    os._exit(1)  # no teardown: a half-made context's __del__ would only add noise
"""
_REASON = "telesurg-probe-failed: "
_probed: dict[tuple, str | None] = {}  # (backend, environment) -> probe(): the answer cannot change


class NoOffscreenGL(RuntimeError):
    """No usable offscreen OpenGL context: neither EGL nor OSMesa, or not the MUJOCO_GL the user set."""


def probe(backend: str) -> str | None:
    """None if a ``backend`` (one of ALLOWED) context can be made here, else why not (one line).

    Each answer is kept for the process (per backend and environment): a second render in the same
    process does not pay for a second child.
    """
    env = {**os.environ, "MUJOCO_GL": backend}
    key = (backend, tuple(sorted(env.items())))
    if key not in _probed:
        _probed[key] = _probe(backend, env)
    return _probed[key]


def _probe(backend: str, env: dict[str, str]) -> str | None:
    try:
        proc = subprocess.run([sys.executable, "-c", _PROBE.format(backend, _REASON)], env=env,
                              capture_output=True, text=True, timeout=PROBE_TIMEOUT)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"{type(exc).__name__}: {exc}"
    if proc.returncode == 0:
        return None
    lines = [line.strip() for line in proc.stderr.splitlines() if line.strip()]
    told = [line[len(_REASON):] for line in lines if line.startswith(_REASON)]
    return told[-1] if told else lines[-1] if lines else f"probe exited with status {proc.returncode}"


def select_backend() -> str | None:
    """Set ``MUJOCO_GL`` to egl, or to osmesa where EGL fails, unless the user set it.

    Returns a one-line notice when it fell back to OSMesa, else None. Raises
    :class:`NoOffscreenGL` when neither backend works, or when the user's
    ``MUJOCO_GL`` is not one of ALLOWED or cannot make a context. Call it
    before mujoco is imported.
    """
    preset = os.environ.get("MUJOCO_GL")
    if preset:
        backend = preset.strip().lower()
        if backend not in ALLOWED:
            raise NoOffscreenGL(f"MUJOCO_GL={preset!r} is not a backend telesurg can render with; "
                                f"allowed: {', '.join(ALLOWED)} (or unset it: egl, else osmesa)")
        reason = probe(backend)
        if reason is not None:
            raise NoOffscreenGL(f"MUJOCO_GL={preset} cannot create an OpenGL context here: {reason} "
                                f"(try another of {', '.join(ALLOWED)}, or unset it)")
        os.environ["MUJOCO_GL"] = backend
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
