"""Render the documentation site's two videos, as committed under docs/_static/videos/.

    MUJOCO_GL=egl python scripts/docs_media.py

Runs the paper's scenario and the beating-heart palpation, then renders each with `telesurg render` at
854 x 480 and 25 frames per second (the paper's 20 s at 2x speed, the palpation's 12 s in real time),
small enough to commit (about 200 kB each). About 2 minutes on 2 cores.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VIDEOS = ROOT / "docs" / "_static" / "videos"
SCENES = {  # video name -> (scenario, speed)
    "paper": ("paper", "2"),
    "beating-heart-palpation": ("beating-heart-palpation", "1"),
}


def main() -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    VIDEOS.mkdir(parents=True, exist_ok=True)
    telesurg = [sys.executable, "-m", "telesurg"]
    with tempfile.TemporaryDirectory() as tmp:
        for name, (scenario, speed) in SCENES.items():
            run = Path(tmp) / name
            subprocess.run([*telesurg, "run", scenario, "--out", str(run)], check=True, stdout=subprocess.DEVNULL)
            subprocess.run([*telesurg, "render", str(run), "--out", str(VIDEOS / f"{name}.mp4"), "--width", "854",
                            "--height", "480", "--fps", "25", "--speed", speed, "--no-progress"], check=True)
            print(f"wrote {VIDEOS / f'{name}.mp4'} ({(VIDEOS / f'{name}.mp4').stat().st_size // 1000} kB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
