import os

import mujoco
import pytest

from telesurg.model import build_plant
from telesurg.offscreen import probe
from telesurg.scenario import Scenario, load_scenario


@pytest.fixture(scope="session", autouse=True)
def native_engine_compiled():
    """Compile (or load) the native callback once, so child processes and timed tests find it cached."""
    from telesurg.engine.native import callback

    callback()


@pytest.fixture(autouse=True)
def no_control_callback_leaks():
    """mjcb_control is process-global: every test must leave it uninstalled."""
    assert mujoco.get_mjcb_control() is None
    yield
    installed = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(None)
    assert installed is None, "a test left mjcb_control installed"


@pytest.fixture(scope="session")
def paper() -> Scenario:
    return Scenario()


@pytest.fixture(scope="session")
def odd_arms() -> Scenario:
    """A plant unlike the paper's on both sides, to catch constants baked into the code."""
    return load_scenario(None, [
        "master.m1=1.7", "master.m2=3.1", "master.l1=0.45", "master.l2=0.6",
        "slave.m1=2.9", "slave.m2=1.3", "slave.l1=0.55", "slave.l2=0.35",
        "simulation.gravity=9.5",
    ])


@pytest.fixture(scope="session")
def odd_plant(odd_arms):
    return build_plant(odd_arms)


@pytest.fixture(scope="module")
def gl_backend():
    """The MUJOCO_GL this machine can render with (tests/test_render.py, test_task_views.py); skip the GL
    tests where there is none."""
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
