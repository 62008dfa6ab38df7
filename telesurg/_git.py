"""The git state of a checkout: standalone (no telesurg imports), so setup.py can load it at build time."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

GIT_TIMEOUT = 5.0  # s, per git call
BUILD_GIT_FILE = "_build_git.json"  # written into the package by setup.py at install


def git_state(checkout: str | Path) -> dict[str, str]:
    """{"git_commit", "git_dirty"} when checkout is the top of a git work tree, else {}."""
    checkout = Path(checkout).resolve()

    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(checkout), *args], capture_output=True, text=True,
                              timeout=GIT_TIMEOUT, check=True).stdout.strip()

    try:
        if Path(git("rev-parse", "--show-toplevel")).resolve() != checkout:
            return {}  # installed into some other repository's tree
        commit = git("rev-parse", "HEAD")
        dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.SubprocessError):
        return {}
    return {"git_commit": commit, "git_dirty": str(dirty).lower()}


def stamp_build(package_dir: str | Path, checkout: str | Path) -> dict[str, str]:
    """Write the checkout's git state into a built package as BUILD_GIT_FILE (setup.py, at install),
    or remove an earlier build's when there is none (no git, not a checkout): never a stale commit."""
    target = Path(package_dir) / BUILD_GIT_FILE
    state = git_state(checkout)
    if state:
        target.write_text(json.dumps(state))
    else:
        target.unlink(missing_ok=True)
    return state
