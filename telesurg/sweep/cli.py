"""``telesurg sweep`` and ``telesurg sweep-report``: the command line of telesurg.sweep."""

from __future__ import annotations

import argparse
import signal
from pathlib import Path

from telesurg.outputs import fail


def add_parsers(sub) -> None:
    """Add ``telesurg sweep`` and ``telesurg sweep-report`` to the CLI's subcommand parsers ``sub``."""
    sweep = sub.add_parser("sweep", help="run a sweep spec on every core (or Ray): results table and figures",
                           description="Expand a sweep spec (grid, random, repeats over scenario keys), run "
                                       "every run not yet in DIR, write DIR/results.parquet and .csv and the "
                                       "sweep's figures.")
    from telesurg.sweep.spec import shipped_specs

    sweep.add_argument("spec", help="sweep spec TOML file, or a shipped one by name ("
                                    + ", ".join(shipped_specs()) + ")")
    sweep.add_argument("--out", help="results folder (default: runs/sweeps/<spec name>)")
    sweep.add_argument("--jobs", type=int, default=None, help="runs at once (default: every core)")
    sweep.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                       help="run on a Ray cluster at ADDRESS (no address: a local Ray instance)")
    sweep.add_argument("--max-runs", type=int, default=100_000, help="refuse specs expanding past this")
    sweep.add_argument("--metric", default="sync_rms", help="the figures' metric (default sync_rms)")
    sweep.add_argument("--no-report", dest="report", action="store_false", help="do not draw the figures")
    bar = sweep.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_true", default=None)
    bar.add_argument("--no-progress", dest="progress", action="store_false")
    report = sub.add_parser("sweep-report", help="draw a sweep's figures and league table from its folder",
                            description="Stability map, line or box plots and the league table of laws, "
                                        "from DIR/results.parquet alone.")
    report.add_argument("dir", help="a sweep's results folder")
    report.add_argument("--metric", default="sync_rms", help="the figures' metric (default sync_rms)")
    report.add_argument("--format", choices=("png", "svg", "pdf"), default="png")


_fail = fail


def sweep_command(args: argparse.Namespace) -> int:
    """``telesurg sweep SPEC``: expand the spec, run what is not done into ``--out``, write the tables and figures.

    Returns the exit status: 0 done, 1 the sweep failed, 2 a bad spec or option, 128 + the signal's
    number when interrupted (its finished runs kept, to resume).
    """
    from telesurg.outputs import OutputError, exit_status, hold_output_lock, signal_name, signals_raise
    from telesurg.sweep import SweepError, load_sweep, run_sweep
    from telesurg.sweep.spec import spec_path
    from telesurg.sweep.table import ResultStore

    if args.jobs is not None and args.jobs < 1:
        return _fail(f"error: --jobs {args.jobs}: must be at least 1", 2)
    if args.max_runs < 1:
        return _fail(f"error: --max-runs {args.max_runs}: must be at least 1", 2)
    args.spec = str(spec_path(args.spec))
    try:
        import sys

        bar = args.progress if args.progress is not None else sys.stderr.isatty()
        sweep = load_sweep(args.spec, max_runs=args.max_runs, progress=bar)
        spec_text = Path(args.spec).read_text(encoding="utf-8-sig")
    except SweepError as exc:
        return _fail(f"error: {exc}", 2)
    out = Path(args.out) if args.out else Path("runs") / "sweeps" / Path(args.spec).stem
    try:
        if args.ray is not None:  # before anything is written, the folder and its lock file included
            from telesurg.sweep.run import connect_ray

            connect_ray(args.ray or None)
        hold_output_lock(out)  # until the command ends, its figures included
    except (SweepError, OutputError) as exc:
        return _fail(f"error: {exc}", 2)
    try:
        with signals_raise():
            outcome = run_sweep(sweep, out, jobs=args.jobs, ray=False if args.ray is None else args.ray,
                                progress=args.progress, spec_text=spec_text)
    except (SweepError, OutputError) as exc:
        return _fail(f"error: {exc}", 2)
    except KeyboardInterrupt as exc:
        done = len(ResultStore(out).finished())
        return _fail(f"sweep interrupted by {signal_name(exc)}; {done} of {sweep.total} "
                     f"runs are done and in {out / 'results.parquet'} (run it again to resume)", exit_status(exc))
    except Exception as exc:
        return _fail(f"sweep failed: {type(exc).__name__}: {exc}; finished runs are in {out}", 1)
    print(sweep_line(outcome))
    if outcome.tables:
        print("wrote " + " and ".join(str(p) for p in outcome.tables))
    if args.report and outcome.tables:
        status = report_command(argparse.Namespace(dir=str(out), metric=args.metric, format="png"))
        if status:
            return status
    return 0


def sweep_line(outcome) -> str:
    """What a sweep did, in one line: this invocation's runs, then the whole table's."""
    runs = f"{outcome.ran} run{'s' if outcome.ran != 1 else ''}"
    line = (f"{runs} in {outcome.wall_seconds:.1f} s ({outcome.real_time_factor:,.0f}x real time), "
            f"{outcome.failed} of them not ok")
    if outcome.skipped:
        line += f"; {outcome.skipped} already done"
    return line + f"; {outcome.total} in all, {outcome.failed_in_all} not ok"


def report_command(args: argparse.Namespace) -> int:
    """``telesurg sweep-report DIR``: the figures and league table of a sweep's results folder.

    Returns the exit status: 0 done, 2 not a sweep's folder or a bad ``--metric``, 130 when
    interrupted.
    """
    from telesurg.outputs import OutputError, hold_output_lock, signals_raise
    from telesurg.sweep.report import draw

    directory = Path(args.dir)
    if not (directory / "results.parquet").is_file() or not (directory / "sweep.json").is_file():
        return _fail(f"error: {directory}: not a sweep's results folder (no results.parquet and sweep.json)", 2)
    try:
        hold_output_lock(directory, "sweep-report")  # it writes the figures into the sweep's folder
    except OutputError as exc:
        return _fail(f"error: {exc}", 2)
    try:
        with signals_raise():
            report = draw(directory, args.metric, args.format)
    except ValueError as exc:
        return _fail(f"error: {exc}", 2)
    except KeyboardInterrupt:
        return _fail("sweep-report interrupted; figures written atomically, none half-made", 128 + signal.SIGINT)
    print(f"wrote {len(report.figures)} figure{'s' if len(report.figures) != 1 else ''} and {report.markdown}")
    return 0
