"""Command line: ``telesurg run [SCENARIO.toml] [--set section.key=value ...] [--out DIR]``.

Exit status: 0 done, 1 the run diverged or failed (its log stays readable),
2 bad input (one line naming the key and what is allowed; nothing runs).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from telesurg import __version__


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="telesurg", description="MuJoCo testbed for bilateral tele-surgery.")
    parser.add_argument("--version", action="version", version=f"telesurg {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="run a scenario headless and log it to MCAP",
                         description="Run a scenario (default: the paper's Section 5) headless.")
    run.add_argument("scenario", nargs="?", help="scenario TOML file (default: the paper's)")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                     help="override one scenario key (repeatable), e.g. --set channel.forward_delay=0.5")
    run.add_argument("--out", help="output directory (default: runs/<scenario name>)")
    show = sub.add_parser("scenario", help="print a resolved scenario as TOML",
                          description="Print the resolved scenario (defaults, file, overrides) as TOML.")
    show.add_argument("scenario", nargs="?", help="scenario TOML file (default: the paper's)")
    show.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE")
    show.add_argument("--reference", action="store_true", help="print the key reference table instead")
    bar = run.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_true", default=None,
                     help="show a progress bar even when not on a terminal")
    bar.add_argument("--no-progress", dest="progress", action="store_false")
    report = sub.add_parser("report", help="draw the paper's figures and measure its claims from a log",
                            description="Figures 4-9, tip paths, tissue hysteresis and report.md, "
                                        "from a run's MCAP log alone.")
    report.add_argument("run", help="run directory or .mcap file")
    report.add_argument("--out", help="output directory (default: RUN's directory/report)")
    report.add_argument("--format", choices=("png", "svg", "pdf"), default="png")
    repro = sub.add_parser("reproduce", help="run the paper's experiment and report every claim",
                           description="Run the paper scenario and the delay sweep 0-2 s, then write "
                                       "the figures and report.md with a verdict per claim.")
    repro.add_argument("--out", default="reproduction", help="output directory (default: reproduction)")
    repro.add_argument("--format", choices=("png", "svg", "pdf"), default="png")
    return parser


def _fail(message: str, status: int) -> int:
    print(f"telesurg: {message}", file=sys.stderr)
    return status


def _log_note(out: Path) -> str:
    log = out / "run.mcap"
    return f"; log up to then: {log}" if log.is_file() else "; no log was written"


def _run(args: argparse.Namespace) -> int:
    from telesurg.scenario import ScenarioError, load_scenario

    try:
        scenario = load_scenario(args.scenario, args.overrides)
    except ScenarioError as exc:
        return _fail(f"error: {exc}", 2)
    name = Path(args.scenario).stem if args.scenario else "paper"
    out = Path(args.out) if args.out else Path("runs") / name
    if out.exists() and not out.is_dir():
        return _fail(f"error: --out {out}: exists and is not a directory", 2)

    from telesurg.runner import simulate

    try:
        result = simulate(scenario, out, progress=args.progress)
    except KeyboardInterrupt:
        return _fail(f"run interrupted{_log_note(out)}", 130)
    except Exception as exc:  # a bug or a broken model: say so in one line, keep the log
        return _fail(f"run failed: {type(exc).__name__}: {exc}{_log_note(out)}", 1)
    summary = result.summary()
    if result.status != "ok":
        return _fail(f"{result.message}; log up to then: {result.files['log']}", 1)
    e = summary["sync_error"]
    settle = e["settling_time"]
    print(f"simulated {result.sim_time:g} s in {result.wall_seconds:.2f} s "
          f"({summary['real_time_factor']:.0f}x real time)")
    print("sync error: final [{:.2e}, {:.2e}] rad, rms [{:.2e}, {:.2e}] rad, settling time {}".format(
        *e["final"], *e["rms"], "never" if settle is None else f"{settle:g} s"))
    print(f"wrote {result.files['log']} and {result.files['summary']}")
    return 0


def _scenario(args: argparse.Namespace) -> int:
    from telesurg.scenario import ScenarioError, load_scenario, reference_table

    if args.reference:
        print(reference_table())
        return 0
    try:
        print(load_scenario(args.scenario, args.overrides).to_toml(), end="")
    except ScenarioError as exc:
        return _fail(f"error: {exc}", 2)
    return 0


def _report(args: argparse.Namespace) -> int:
    from telesurg.mcaplog import LogError, resolve_log_path
    from telesurg.report import report_run

    try:
        log_path = resolve_log_path(args.run)
        out = Path(args.out) if args.out else log_path.parent / "report"
        result = report_run(log_path, out, args.format)
    except LogError as exc:
        return _fail(f"error: {exc}", 2)
    print(f"wrote {len(result.figures)} figures and {result.markdown_path}")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from telesurg.report import reproduce

    result = reproduce(args.out, args.format, progress=None)
    for claim in result.claims:
        print(f"{claim.verdict:8s} {claim.claim}: {claim.measured}")
    print(f"wrote {len(result.figures)} figures and {result.markdown_path}")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "run":
        return _run(args)
    if args.command == "scenario":
        return _scenario(args)
    if args.command == "report":
        return _report(args)
    if args.command == "reproduce":
        return _reproduce(args)
    raise AssertionError(args.command)


if __name__ == "__main__":
    sys.exit(main())
