"""Crash safety under kill -9: run, render, reproduce and sweep killed at random moments.

Each command is started in a fresh folder and killed with SIGKILL after a
random delay (seeded: the same moments every time). Afterwards every output
must be complete, absent, or recoverable with ``telesurg check --recover``;
none may be silently corrupt:

- a ``run.mcap`` is complete, or incomplete and recovered into a complete copy;
- ``summary.json``, figures, ``report.md``, ``video.mp4``, ``results.parquet`` and
  ``results.csv`` are absent or whole (they are written as NAME.partial and renamed);
- a sweep's journal parses (a torn last line is allowed) and re-running the
  sweep completes its table with no duplicates and no gaps.

    python scripts/crash_kill.py [--trials 50] [--commands run render reproduce sweep]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

TELESURG = [sys.executable, "-m", "telesurg"]
WHOLE = {".png", ".md", ".mp4", ".json", ".parquet", ".csv"}

SWEEP = """
[set]
simulation.duration = 2.0
[grid]
channel.forward_delay = [0.0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.12, 0.14]
controller.coupling_gain = [1.0, 2.0, 3.0]
"""


def command(kind: str, out: Path, work: Path) -> tuple[list[str], float]:
    """The command line and the longest useful kill delay (s)."""
    if kind == "run":
        return [*TELESURG, "run", "--set", "simulation.duration=120", "--out", str(out), "--no-progress"], 2.5
    if kind == "render":
        out.mkdir(parents=True, exist_ok=True)
        return [*TELESURG, "render", str(work / "base"), "--out", str(out / "video.mp4"), "--width", "320",
                "--height", "240", "--no-progress"], 4.0
    if kind == "reproduce":
        return [*TELESURG, "reproduce", "--out", str(out)], 9.0
    spec = work / "sweep.toml"
    return [*TELESURG, "sweep", str(spec), "--out", str(out), "--jobs", "2", "--no-progress"], 5.0


def check_mcap(path: Path) -> str:
    status = subprocess.run([*TELESURG, "check", str(path)], capture_output=True, text=True)
    if status.returncode == 0:
        return "complete"
    recovered = path.with_suffix(".recovered.mcap")
    fix = subprocess.run([*TELESURG, "check", str(path), "--recover", str(recovered)], capture_output=True,
                         text=True)
    if fix.returncode == 0 and subprocess.run([*TELESURG, "check", str(recovered)],
                                              capture_output=True).returncode == 0:
        recovered.unlink()
        return "recovered"
    if "nothing to recover" in fix.stderr:  # check says so: not silent
        return "unfinished before its first whole record (check: nothing to recover)"
    return f"CORRUPT ({status.stdout.strip().splitlines()[-1] if status.stdout.strip() else status.stderr.strip()})"


def whole(path: Path) -> bool:
    data = path.read_bytes()
    if path.suffix == ".json":
        try:
            json.loads(data)
            return True
        except ValueError:
            return False
    if path.suffix == ".png":
        return data.startswith(b"\x89PNG") and data.rstrip().endswith(b"IEND\xaeB`\x82")
    if path.suffix == ".parquet":
        return data[:4] == b"PAR1" and data[-4:] == b"PAR1"
    if path.suffix == ".mp4":
        return b"moov" in data
    return bool(data) or path.suffix in (".csv", ".md")


def audit(kind: str, out: Path, spec: Path) -> Counter:
    tally: Counter = Counter()
    if not out.exists():
        tally["absent"] += 1
        return tally
    for path in sorted(out.rglob("*")):
        if path.name.endswith(".partial"):
            tally["a .partial left (never under its final name)"] += 1
        if path.is_dir() or path.name.endswith(".partial"):
            continue
        if path.suffix == ".mcap":
            tally[f"run.mcap {check_mcap(path)}"] += 1
        elif path.suffix in WHOLE:
            tally["whole" if whole(path) else f"CORRUPT {path.relative_to(out)}"] += 1
    if not any(k for k in tally if not k.startswith("a .partial")):
        tally["nothing under a final name"] += 1
    if kind == "sweep" and (out / "sweep.json").is_file():
        resumed = subprocess.run([*TELESURG, "sweep", str(spec), "--out", str(out), "--no-report",
                                  "--no-progress"], capture_output=True, text=True)
        import pyarrow.parquet as pq

        rows = pq.read_table(out / "results.parquet").to_pylist() if resumed.returncode == 0 else []
        keys = [r["run"] for r in rows]
        ok = resumed.returncode == 0 and len(keys) == len(set(keys)) == 24
        tally["sweep resumed to 24 rows, no duplicates" if ok else f"CORRUPT sweep resume ({resumed.stderr})"] += 1
    return tally


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=50)
    parser.add_argument("--commands", nargs="+", default=["run", "render", "reproduce", "sweep"])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = random.Random(args.seed)
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        (work / "sweep.toml").write_text(SWEEP)
        subprocess.run([*TELESURG, "run", "--set", "simulation.duration=4", "--out", str(work / "base"),
                        "--no-progress"], check=True, capture_output=True, env=env)
        for kind in args.commands:
            tally: Counter = Counter()
            for trial in range(args.trials):
                out = work / f"{kind}{trial}"
                line, longest = command(kind, out, work)
                proc = subprocess.Popen(line, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
                time.sleep(rng.uniform(0.2, longest))
                proc.send_signal(signal.SIGKILL)
                proc.wait()
                tally.update(audit(kind, out, work / "sweep.toml"))
            bad += sum(v for k, v in tally.items() if k.startswith("CORRUPT"))
            print(f"{kind}, killed {args.trials} times: " + ", ".join(f"{k}: {v}" for k, v in sorted(tally.items())))
    print("kill -9: " + ("no output was silently corrupt" if not bad else f"{bad} CORRUPT outputs"))
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
