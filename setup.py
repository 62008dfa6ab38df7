"""Build hook: compile the native engine's callback into the package, as a C extension would be.

numba compiles the native mjcb_control in ~7 s of CPU; doing it here, once per
install, means the first run after install only loads it (README "Engines").
The cache is keyed by the MuJoCo, numba and telesurg versions and the kernels'
sources; if the installed versions differ from the build's, the first run
compiles it instead. Set TELESURG_NO_PRECOMPILE=1 to skip this step.
"""

import importlib.util
import os
import subprocess
import sys

from setuptools import setup
from setuptools.command.build_py import build_py

COMPILE = """
import sys
sys.path.insert(0, sys.argv[1])
from telesurg.engine import native
native.compile_into(native.packaged_cache_dir())
print("telesurg: native engine compiled into", native.packaged_cache_dir())
"""


def stamp_git_state(build_lib: str) -> None:
    """Record the checkout's commit in the built package: installed, it no longer sits in the checkout."""
    here = os.path.dirname(os.path.abspath(__file__))
    spec = importlib.util.spec_from_file_location("_telesurg_git", os.path.join(here, "telesurg", "_git.py"))
    git = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(git)  # alone: importing telesurg would need its run-time dependencies
    git.stamp_build(os.path.join(build_lib, "telesurg"), here)


class BuildWithNativeEngine(build_py):
    def run(self):
        super().run()
        if self.editable_mode:  # the package is the checkout: provenance asks git at run time
            return
        try:
            stamp_git_state(os.path.abspath(self.build_lib))
        except Exception as exc:  # provenance fails soft, as at run time
            print(f"telesurg: the git commit was not recorded ({exc})", file=sys.stderr)
        if os.environ.get("TELESURG_NO_PRECOMPILE"):
            return
        try:
            subprocess.run([sys.executable, "-c", COMPILE, os.path.abspath(self.build_lib)], check=True)
        except (subprocess.CalledProcessError, OSError) as exc:  # the run compiles it instead
            print(f"telesurg: the native engine was not precompiled ({exc})", file=sys.stderr)


setup(cmdclass={"build_py": BuildWithNativeEngine})
