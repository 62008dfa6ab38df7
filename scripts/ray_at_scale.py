"""Ray at scale: a 10,000-run sweep on a local Ray cluster, one worker killed mid-sweep, against the local sweep.

    python scripts/ray_at_scale.py [--runs 10000] [--duration 0.2]

Starts a cluster with ``ray start --head`` (2 CPUs, a free port), runs the sweep as a client of it
(``telesurg sweep SPEC --ray 127.0.0.1:PORT``), kills one Ray worker process (``ray::_ray_batch``)
with SIGKILL once the first rows are in, lets Ray re-run the batch it held, then compares the table,
column by column (timings aside), with the same sweep run locally. Then it kills the sweep itself
with SIGKILL mid-way and resumes it on the cluster. Prints the times; exits 1 if a table differs.
``ray stop`` runs at the end whatever happens.
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from telesurg.sweep.run import ray_batch_workers

TIMING = ("wall_seconds", "real_time_factor", "cpu_seconds")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def sweep(spec: Path, out: Path, *extra: str, wait: bool = True):
    cmd = [sys.executable, "-m", "telesurg", "sweep", str(spec), "--out", str(out), "--no-report", *extra]
    if not wait:
        return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"sweep failed: {proc.stderr.strip()[-500:]}")
    return time.perf_counter() - start, proc.stdout.strip().splitlines()[0]


def rows_of(out: Path) -> dict[str, dict]:
    import pyarrow.parquet as pq

    return {r["run"]: {k: v for k, v in r.items() if k not in TIMING}
            for r in pq.read_table(out / "results.parquet").to_pylist()}


def wait_for_rows(out: Path, n: int, timeout: float = 120.0) -> None:
    from telesurg.sweep.table import ResultStore

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if len(ResultStore(out).finished_indices()) >= n:
                return
        except OSError:
            pass
        time.sleep(0.05)
    raise SystemExit(f"no {n} rows in {out} after {timeout} s")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10_000)
    parser.add_argument("--duration", type=float, default=0.2)
    args = parser.parse_args()
    port = free_port()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        spec = folder / "spec.toml"
        spec.write_text(f"[set]\nsimulation.duration = {args.duration}\n[random]\nn = {args.runs}\nseed = 0\n"
                        "controller.coupling_gain = { uniform = [1.0, 10.0] }\n"
                        "controller.leakage = { uniform = [0.0, 0.5] }\n")
        local_wall, local_line = sweep(spec, folder / "local", "--jobs", "2")
        print(f"local, --jobs 2: {local_wall:.1f} s   ({local_line})")
        env = {**os.environ, "RAY_ADDRESS": ""}
        subprocess.run(["ray", "start", "--head", "--num-cpus", "2", "--port", str(port), "--include-dashboard",
                        "false", "--disable-usage-stats"], check=True, capture_output=True, env=env)
        try:
            address = f"127.0.0.1:{port}"
            start = time.perf_counter()
            proc = sweep(spec, folder / "ray", "--ray", address, wait=False)
            wait_for_rows(folder / "ray", max(1, args.runs // 20))
            victims = ray_batch_workers()
            if victims:
                os.kill(victims[0], signal.SIGKILL)
            _, err = proc.communicate(timeout=1800)
            ray_wall = time.perf_counter() - start
            if proc.returncode != 0:
                raise SystemExit(f"the Ray sweep failed after a worker was killed: {err.strip()[-500:]}")
            print(f"Ray cluster (ray start --head, 2 CPUs), the sweep as its client, worker {victims[:1]} killed "
                  f"mid-sweep: {ray_wall:.1f} s")
            same = rows_of(folder / "local") == rows_of(folder / "ray")
            print(f"  its table equals the local sweep's, run for run and column for column: {same}")

            proc = sweep(spec, folder / "resumed", "--ray", address, wait=False)
            wait_for_rows(folder / "resumed", max(1, args.runs // 4))
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=60)
            from telesurg.sweep.table import ResultStore

            kept = len(ResultStore(folder / "resumed").finished_indices())
            wall, line = sweep(spec, folder / "resumed", "--ray", address)
            resumed = rows_of(folder / "resumed")
            print(f"  the sweep killed with SIGKILL at {kept} of {args.runs} runs, then resumed on the cluster in "
                  f"{wall:.1f} s ({line}): equals the local table: {resumed == rows_of(folder / 'local')}")
            return 0 if same and resumed == rows_of(folder / "local") else 1
        finally:
            subprocess.run(["ray", "stop", "--force"], capture_output=True, env=env)


if __name__ == "__main__":
    sys.exit(main())
