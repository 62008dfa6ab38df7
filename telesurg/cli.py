"""Command line: ``telesurg run [SCENARIO.toml] [--set section.key=value ...] [--out DIR]``.

Exit status, for every command: 0 done, 1 the run diverged or the work
failed (one line says so; a run's log stays readable), 2 bad input or a bad
output path (one line naming it; nothing runs), 128 + the signal's number (130
SIGINT, 143 SIGTERM) when a signal stopped it (one line; no half-written file
is left under its final name), 141 when stdout was closed early (``| head``),
quietly. A bare ``telesurg`` prints the usage and the commands, exit 2.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
from pathlib import Path

from telesurg._version import __version__
from telesurg.outputs import (
    RUN_DERIVED,
    OutputError,
    check_output_dir,
    check_output_file,
    command_scope,
    exit_status,
    fail,
    file_state,
    hold_output_lock,
    one_line,
    remove_stale,
    signal_name,
    signals_raise,
)

BROKEN_PIPE_STATUS = 141  # 128 + SIGPIPE, what a shell reports for a writer whose reader went away


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="telesurg", description="MuJoCo testbed for bilateral tele-surgery.")
    parser.add_argument("--version", action="version", version=f"telesurg {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser,
                                title="commands (telesurg COMMAND --help for each)")
    run = sub.add_parser("run", help="run a scenario headless and log it to MCAP",
                         description="Run a scenario (default: the paper's Section 5) headless.")
    run.add_argument("scenario", nargs="?", metavar="SCENARIO",
                     help="a named scenario (telesurg scenarios lists them) or a TOML file (default: the paper's)")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                     help="override one scenario key (repeatable), e.g. --set channel.forward_delay=0.5")
    run.add_argument("--out", help="output directory (default: runs/<scenario name>)")
    run.add_argument("--video", action="store_true",
                     help="also render DIR/video.mp4 from the log (as `telesurg render DIR`)")
    run.add_argument("--from", dest="from_log", metavar="RUN.mcap",
                     help="re-run the exact scenario a log was made with (--set still applies on top)")
    run.add_argument("--trust-components", action="store_true",
                     help="--from: import the user components (package.module:Class) the log names, which "
                          "runs their code; without it such a log is refused (docs/guide/running.md)")
    run.add_argument("--live", action="store_true",
                     help="serve the run over Foxglove's WebSocket protocol on 127.0.0.1 while it goes on")
    run.add_argument("--port", type=int, default=None, help="--live port (default 8765; 0: any free port)")
    run.add_argument("--host", default=None,
                     help="--live address to bind (default 127.0.0.1; 0.0.0.0: every interface, anyone can connect)")
    run.add_argument("--operator", choices=("scenario", "foxglove"), default=None,
                     help="who is at the master: the scenario's operator, or a person sending commands from "
                          "Foxglove over --live (python engine); default: the scenario's, or the logged "
                          "commands of a --from session")
    run.add_argument("--realtime", type=float, nargs="?", const=1.0, default=None, metavar="RATE",
                     help="pace the run to RATE sim seconds per wall second (default 1.0)")
    run.add_argument("--no-scene", dest="scene", action="store_false",
                     help="log state and pose only, without the Foxglove 3D scene and events")
    check = sub.add_parser("check", help="report what an MCAP log holds; recover a killed run's log",
                           description="Topics, message counts, time range and whether the file is "
                                       "complete; for an incomplete file, how much is recoverable.")
    check.add_argument("log", help="run directory or .mcap file")
    check.add_argument("--recover", nargs="?", const="", default=None, metavar="OUT",
                       help="write every recoverable record to a complete copy "
                            "(default: LOG with .recovered.mcap)")
    show = sub.add_parser("scenario", help="print a resolved scenario as TOML",
                          description="Print the resolved scenario (defaults, file, overrides) as TOML.")
    show.add_argument("scenario", nargs="?", metavar="SCENARIO",
                      help="a named scenario (printed as shipped, with its sources) or a TOML file "
                           "(default: the paper's)")
    show.add_argument("--from", dest="from_log", metavar="RUN.mcap",
                      help="print the scenario a log was made with (a run directory or .mcap file)")
    show.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE")
    show.add_argument("--reference", action="store_true", help="print the key reference table instead")
    sub.add_parser("scenarios", help="list the named scenarios, one line each with its source",
                   description="The scenarios shipped with telesurg: telesurg run NAME runs one, "
                               "telesurg scenario NAME prints it.")
    bar = run.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_true", default=None,
                     help="show a progress bar even when not on a terminal")
    bar.add_argument("--no-progress", dest="progress", action="store_false")
    report = sub.add_parser("report", help="draw a run's figures, metrics and (adaptive law) the paper's claims",
                            description="Figures 4-9, tip paths, tissue hysteresis, tissue force, network "
                                        "ages and report.md (the run, its metrics, and for the adaptive "
                                        "law the paper's claims), from a run's MCAP log alone.")
    report.add_argument("run", help="run directory or .mcap file")
    report.add_argument("--out", help="output directory (default: RUN's directory/report)")
    report.add_argument("--format", choices=("png", "svg", "pdf"), default="png")
    repro = sub.add_parser("reproduce", help="run the paper's experiment and report every claim",
                           description="Run the paper scenario and the delay sweep 0-2 s, then write "
                                       "the figures and report.md with a verdict per claim.")
    repro.add_argument("--out", default="reproduction", help="output directory (default: reproduction)")
    repro.add_argument("--format", choices=("png", "svg", "pdf"), default="png")
    layout = sub.add_parser("layout", help="write a Foxglove layout sized for a run's arms",
                            description="A Foxglove/Lichtblick layout for a logged run: a plot per joint "
                                        "of its arms, its tips' axes, its law's estimates, a 3D view "
                                        "framing its arms (Layouts > Import from file).")
    layout.add_argument("run", help="run directory or .mcap file")
    layout.add_argument("--kind", choices=("run", "network", "tissue", "sweep_run", "operator"), default="run",
                        help="which layout (default run: Figs. 4, 5, 8, 9 and the 3D scene)")
    layout.add_argument("--out", help="the .json file (default: foxglove_<kind>_layout.json next to the log)")
    video = sub.add_parser("render", help="render a run's log to an H.264 MP4 video, offscreen",
                           description="Replay a run's logged pose in the model attached to its log and "
                                       "render it offscreen (EGL, else OSMesa) to an H.264 MP4.")
    video.add_argument("run", help="run directory or .mcap file")
    video.add_argument("--out", help="output video, an .mp4 file (default: video.mp4 next to the log)")
    video.add_argument("--fps", type=float, default=30.0, help="video frames per second (default 30)")
    video.add_argument("--width", type=int, default=1280, help="pixels (default 1280)")
    video.add_argument("--height", type=int, default=720, help="pixels (default 720)")
    video.add_argument("--camera", help="camera of the logged model, or 'free' (default: 'video')")
    video.add_argument("--speed", type=float, default=1.0,
                       help="sim seconds per video second (default 1; 0.5 is slow motion)")
    video_bar = video.add_mutually_exclusive_group()
    video_bar.add_argument("--progress", dest="progress", action="store_true", default=None,
                           help="show a progress bar even when not on a terminal")
    video_bar.add_argument("--no-progress", dest="progress", action="store_false")
    from telesurg.sweep.cli import add_parsers

    add_parsers(sub)
    return parser


_fail = fail


def _remove_stale_note(out: Path, before: tuple | None) -> None:
    """After a run rewrote out/run.mcap: remove what was derived from the earlier log, and say so."""
    if file_state(out / "run.mcap") == before:
        return  # the earlier log (if any) is untouched: so is what was made from it
    if not any(os.path.lexists(out / name) for name in RUN_DERIVED) and not any(out.glob("*.partial")):
        return
    from telesurg.report import report_files

    removed = remove_stale(out, RUN_DERIVED, report_files())
    tops = sorted({name.split("/")[0] + ("/" if "/" in name else "") for name in removed})
    if tops:
        print(f"removed what the earlier run in {out} left, now stale: {', '.join(tops)}", flush=True)


def _log_note(out: Path, before: tuple | None = None) -> str:
    log = out / "run.mcap"
    written = log.is_file() and file_state(log) != before
    return f"; log up to then: {log}" if written else "; no log was written"


def _run_options_error(args: argparse.Namespace) -> str | None:
    if args.from_log and args.scenario:
        return "give a scenario file or --from RUN.mcap, not both"
    if args.trust_components and not args.from_log:
        return "--trust-components needs --from (a scenario file's components are imported as written)"
    if args.port is not None and not args.live:
        return "--port needs --live"
    if args.port is not None and not 0 <= args.port <= 65535:
        return f"--port {args.port}: must be 0..65535"
    if args.host is not None and not args.live:
        return "--host needs --live"
    if args.host is not None and not _host_ok(args.host):
        return f"--host {one_line(args.host)[:80]!r}: not an IP address or host name"
    if args.operator == "foxglove" and not args.live:
        return "--operator foxglove needs --live (the commands come over its WebSocket)"
    if args.realtime is not None and not (math.isfinite(args.realtime) and args.realtime > 0):
        return f"--realtime {args.realtime:g}: must be a finite number > 0 (sim s per wall s)"
    return None


def _host_ok(host: str) -> bool:
    import ipaddress
    import re

    try:
        ipaddress.ip_address(host)
        return True
    except ValueError:
        label = r"[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
        return len(host) <= 253 and re.fullmatch(rf"{label}(?:\.{label})*", host) is not None


def _run(args: argparse.Namespace) -> int:
    from telesurg.scenario import ScenarioError, load_scenario

    if args.video and (status := _select_gl()) is not None:  # before anything imports mujoco
        return status

    problem = _run_options_error(args)
    if problem:
        return _fail(f"error: {problem}", 2)
    try:
        if args.from_log:
            from telesurg.mcapcheck import logged_scenario
            from telesurg.mcaplog import LogError, resolve_log_path

            try:
                source = resolve_log_path(args.from_log)
                scenario = logged_scenario(source, args.overrides, to_run=True,
                                           trust_components=args.trust_components)
            except LogError as exc:
                return _fail(f"error: --from: {exc}", 2)
            name = (source.parent.name if source.name == "run.mcap" else source.stem) + "-rerun"
        else:
            from telesurg.library import resolve

            path = resolve(args.scenario) if args.scenario else None
            scenario = load_scenario(path, args.overrides)
            name = Path(args.scenario).stem if args.scenario else "paper"
    except ScenarioError as exc:
        return _fail(f"error: {exc}", 2)
    operator = None
    if args.operator == "foxglove" or (args.from_log and args.operator is None):
        from telesurg.teleop import TeleopError, session_for

        try:
            scenario, operator = session_for(scenario, args.operator, source if args.from_log else None,
                                             args.realtime)
        except TeleopError as exc:
            return _fail(f"error: {exc}", 2)
        if operator is not None and operator.live and args.realtime is None:
            args.realtime = 1.0  # a person needs the run paced
    out = Path(args.out) if args.out else Path("runs") / name
    try:
        check_output_dir(out)
    except OutputError as exc:
        return _fail(f"error: {exc}", 2)
    if args.from_log and (out / "run.mcap").resolve() == source.resolve():
        return _fail(f"error: --out {out}: would overwrite the log given to --from", 2)
    try:  # one owner per output folder, until the command ends (its --video included)
        hold_output_lock(out)
    except OutputError as exc:
        return _fail(f"error: {exc}", 2)

    from telesurg.engine.python import ComponentError
    from telesurg.runner import Interrupted, LiveViewError, simulate

    def notify(line: str) -> None:
        print(line, flush=True)

    before = file_state(out / "run.mcap")
    try:
        with signals_raise(lambda signum: Interrupted(signal.Signals(signum).name)):
            try:
                result = simulate(scenario, out, progress=args.progress, scene=args.scene,
                                  live_port=(8765 if args.port is None else args.port) if args.live else None,
                                  realtime=args.realtime, notify=notify, live_host=args.host or "127.0.0.1",
                                  operator=operator)
            finally:
                _remove_stale_note(out, before)
    except Interrupted as exc:
        where = (f"{exc.result.message}; its log is complete: {exc.result.files['log']}"
                 if exc.result is not None
                 else f"run interrupted by {exc.signal_name}{_log_note(out, before)}")
        return _fail(where, 128 + getattr(signal, exc.signal_name, signal.SIGINT))
    except KeyboardInterrupt as exc:
        return _fail(f"run interrupted by {signal_name(exc)}{_log_note(out, before)}", exit_status(exc))
    except LiveViewError as exc:
        return _fail(str(exc), 1)
    except ComponentError as exc:  # a user's component failed: its key, class and method, and the log
        return _fail(f"error: {exc}{_log_note(out, before)}", 1)
    except BrokenPipeError:
        raise
    except Exception as exc:  # a bug or a broken model: say so in one line, keep the log
        return _fail(f"run failed: {type(exc).__name__}: {exc}{_log_note(out, before)}", 1)
    summary = result.summary()
    if result.status != "ok":
        return _fail(f"{result.message}; log up to then: {result.files['log']}", 1)
    e = summary["sync_error"]
    print(f"simulated {result.sim_time:g} s in {result.wall_seconds:.2f} s "
          f"({summary['real_time_factor']:.0f}x real time)")
    from telesurg.arms.binding import bind
    from telesurg.summary import settling_text

    unit = bind(scenario, "slave").file.unit_label("rad")

    def joints(values) -> str:
        return "[" + ", ".join(f"{v:.2e}" for v in values) + "]"

    if "task" in summary:
        k = summary["task"]
        print(f"tip tracking: rms {k['tracking_rms_mm']:.3g} mm, peak {k['tracking_peak_mm']:.3g} mm; orientation: "
              f"rms {k['orientation_rms_deg']:.3g} deg; force feedback error rms {k['feedback_rms']:.3g} N; "
              f"clutch pressed {k['clutch_count']}x; RCM drift peak {k['rcm_drift_peak_mm']:.2g} mm")
    else:
        print(f"sync error ({unit}): final {joints(e['final'])}, rms {joints(e['rms'])}, settling time "
              f"{settling_text(e)}")
    passivity = summary.get("passivity")
    if passivity and all(v is not None for v in passivity["violation"].values()):
        v = passivity["violation"]
        print(f"passivity: largest E_out - allowance master {v['master']:.3g} J, slave {v['slave']:.3g} J "
              "(<= 0: no port gave out more than it was given)"
              + (f"; lowest tanks {passivity['tank_lowest']['master']:.3g} J, "
                 f"{passivity['tank_lowest']['slave']:.3g} J" if "tank_lowest" in passivity else ""))
    mmt = summary.get("mmt")
    if mmt:
        error = (f" ({100 * mmt['stiffness_error']:+.2g}% off the tissue's {mmt['true_stiffness']:g} N/m)"
                 if mmt.get("stiffness_error") is not None else "")
        print(f"mmt: estimated stiffness {mmt['stiffness']:.4g} N/m{error}, damping {mmt['damping']:.3g} N s/m, "
              f"{mmt['samples']:,} contact samples")
    if "operator" in summary:
        o = summary["operator"]
        print(f"operator: {o['commands']} commands applied, {o['dropped']} dropped"
              + (f" (first: {o['first_dropped']})" if o.get("first_dropped") else ""))
    print(f"wrote {result.files['log']} and {result.files['summary']}")
    if args.video:
        return _render_video(result.files["log"], None, None, args.progress)
    return 0


def _scenario(args: argparse.Namespace) -> int:
    from telesurg.scenario import ScenarioError, load_scenario, reference_table

    if args.reference:
        if args.scenario or args.from_log or args.overrides:
            return _fail("error: --reference prints the key table alone; drop the other arguments", 2)
        print(reference_table())
        return 0
    if args.from_log and args.scenario:
        return _fail("error: give a scenario file or --from RUN.mcap, not both", 2)
    try:
        if args.from_log:
            from telesurg.mcapcheck import logged_scenario
            from telesurg.mcaplog import LogError

            try:
                scenario = logged_scenario(args.from_log, args.overrides)
            except LogError as exc:
                return _fail(f"error: --from: {exc}", 2)
        else:
            from telesurg.library import resolve

            path = resolve(args.scenario) if args.scenario else None
            scenario = load_scenario(path, args.overrides)
            if path is not None and path != Path(args.scenario) and not args.overrides:
                print(path.read_text(encoding="utf-8"), end="")  # a named scenario, with its sources
                return 0
    except ScenarioError as exc:
        return _fail(f"error: {exc}", 2)
    print(scenario.to_toml(), end="")
    return 0


def _scenarios(args: argparse.Namespace) -> int:
    from telesurg.library import named_scenarios

    listed = named_scenarios()
    width = max((len(n.name) for n in listed), default=0)
    for named in listed:
        print(named.line(width))
    return 0


def _report(args: argparse.Namespace) -> int:
    from telesurg.mcaplog import LogError, resolve_log_path

    try:
        log_path = resolve_log_path(args.run)
    except LogError as exc:
        return _fail(f"error: {exc}", 2)
    out = Path(args.out) if args.out else log_path.parent / "report"
    try:
        check_output_dir(out)
    except OutputError as exc:
        return _fail(f"error: {exc}", 2)
    from telesurg.report import report_run

    try:
        with signals_raise():
            result = report_run(log_path, out, args.format)
    except LogError as exc:
        return _fail(f"error: {exc}", 2)
    except KeyboardInterrupt as exc:
        return _fail(f"report interrupted by {signal_name(exc)}; no report was written to {out}",
                     exit_status(exc))
    except BrokenPipeError:
        raise
    except Exception as exc:  # a log the figures cannot be drawn from, a full disk, a bug: one line
        return _fail(f"report failed: {type(exc).__name__}: {exc}; no report was written to {out}", 1)
    print(f"wrote {len(result.figures)} figure{'s' if len(result.figures) != 1 else ''} and {result.markdown_path}")
    if result.law and result.law != "adaptive":
        print(f"note: law {result.law}: a metrics table, no verdicts on the paper's claims (they are about "
              "its adaptive law)")
    elif result.law and not result.paper:
        print("note: the adaptive law on other arms than the paper's planar2: a metrics table, no verdicts on "
              "the paper's claims (they are about its system)")
    elif result.status is not None and result.status.claims_note():
        print(f"note: {result.status.claims_note()}: every verdict is n/a")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    out = Path(args.out)
    try:
        check_output_dir(out)
        hold_output_lock(out)
    except OutputError as exc:
        return _fail(f"error: {exc}", 2)
    from telesurg.report import reproduce
    from telesurg.runner import Interrupted

    doing = ["starting"]

    def phase(what: str) -> None:
        doing[0] = what

    try:
        with signals_raise(lambda signum: Interrupted(signal.Signals(signum).name)):
            result = reproduce(out, args.format, progress=None, phase=phase)
    except KeyboardInterrupt as exc:
        return _fail(f"reproduce interrupted by {signal_name(exc)} while {doing[0]}; no report was "
                     f"written (finished run logs are kept under {out})", exit_status(exc))
    except BrokenPipeError:
        raise
    except Exception as exc:
        return _fail(f"reproduce failed while {doing[0]}: {type(exc).__name__}: {exc}; "
                     "no report was written", 1)
    for claim in result.claims:
        print(f"{claim.verdict:8s} {claim.claim}: {claim.measured}")
    print(f"wrote {len(result.figures)} figure{'s' if len(result.figures) != 1 else ''} and {result.markdown_path}")
    return 0


def _check(args: argparse.Namespace) -> int:
    from telesurg.mcapcheck import format_report, inspect_log, recover_log, verdict
    from telesurg.mcaplog import LogError, resolve_log_path

    try:
        path = resolve_log_path(args.log)
    except LogError as exc:
        return _fail(f"error: {exc}", 2)
    out = None
    if args.recover is not None:
        out = Path(args.recover) if args.recover else path.with_suffix(".recovered.mcap")
        if out.is_dir() or not out.parent.is_dir():
            return _fail(f"error: --recover {out}: must be a file path in an existing directory", 2)
        if out.resolve() == path.resolve():
            return _fail(f"error: --recover {out}: would overwrite the log being recovered", 2)
        try:
            check_output_file(out, "--recover")
        except OutputError as exc:
            return _fail(f"error: {exc}", 2)
    try:
        with signals_raise():
            report = inspect_log(path)
            print(format_report(report), flush=True)
            if out is not None:
                if not report.messages and not report.metadata:
                    return _fail(f"nothing to recover: {path} holds no whole message or metadata", 1)
                copy = recover_log(path, out)
                print(f"recovered {copy.messages:,} messages into {out} "
                      f"(complete: {str(copy.complete).lower()})")
                return 0
    except KeyboardInterrupt as exc:
        return _fail(f"check interrupted by {signal_name(exc)}" + (f"; {out} was not written" if out else ""),
                     exit_status(exc))
    except BrokenPipeError:
        raise
    except (LogError, OSError) as exc:
        return _fail(f"check failed: {exc}", 1)
    if report.complete:
        return 0
    return _fail(verdict(report), 1)


def _layout(args: argparse.Namespace) -> int:
    from telesurg.foxglove_layouts import FILE_NAMES, for_log, write
    from telesurg.mcaplog import LogError, resolve_log_path

    try:
        log_path = resolve_log_path(args.run)
        out = Path(args.out) if args.out else log_path.parent / FILE_NAMES[args.kind]
        check_output_file(out, "--out", (".json",))
        value = for_log(log_path, args.kind)
    except (LogError, OutputError) as exc:
        return _fail(f"error: {exc}", 2)
    try:
        write(out, value)
    except OSError as exc:
        return _fail(f"layout failed: {exc}", 1)
    plots = sum(1 for key in value["configById"] if key.startswith("Plot!"))
    print(f"wrote {out} ({plots} plots); in Foxglove: Layouts > Import from file")
    return 0


def _select_gl() -> int | None:
    """Pick MuJoCo's offscreen GL backend (MUJOCO_GL) before mujoco is imported; a status on failure."""
    from telesurg.offscreen import NoOffscreenGL, select_backend

    try:
        notice = select_backend()
    except NoOffscreenGL as exc:
        return _fail(str(exc), 1)
    if notice:
        print(f"telesurg: {notice}", file=sys.stderr)
    return None


def _render_video(run: str, out: str | None, options: dict | None, progress: bool | None) -> int:
    """Render a log to MP4 (telesurg.render); ``options`` are VideoSettings fields, None the defaults.

    SIGINT and SIGTERM stop it like Ctrl-C: the partial file is removed, exit 128 + the signal.
    """
    try:
        with signals_raise():
            return _render_video_now(run, out, options, progress)
    except KeyboardInterrupt as exc:
        return _fail(f"render interrupted by {signal_name(exc)}; no video was written", exit_status(exc))


def _render_video_now(run: str, out: str | None, options: dict | None, progress: bool | None) -> int:
    try:  # importing mujoco fails on a MUJOCO_GL it does not know
        from telesurg.mcaplog import LogError, resolve_log_path
        from telesurg.render import RenderSettingsError, VideoSettings, render_video
    except Exception as exc:
        return _fail(f"render failed: {type(exc).__name__}: {exc}", 1)
    try:
        settings = VideoSettings(**(options or {}))
        hold_output_lock(Path(out).parent if out else resolve_log_path(run).parent)  # the video's folder
        result = render_video(run, out, settings, progress=progress)
    except (LogError, RenderSettingsError, OutputError) as exc:
        return _fail(f"error: {exc}", 2)
    except BrokenPipeError:
        raise
    except Exception as exc:  # RenderError (GL, ffmpeg) or a bug: one line
        return _fail(f"render failed: {type(exc).__name__}: {exc}", 1)
    print(f"wrote {result.path} ({result.frames} frames in {result.wall_seconds:.1f} s, "
          f"{result.frames_per_second:.0f} frames/s, {result.backend})")
    return 0


def _render(args: argparse.Namespace) -> int:
    try:
        with signals_raise():  # the GL probe, before _render_video's own handler
            status = _select_gl()
    except KeyboardInterrupt as exc:
        return _fail(f"render interrupted by {signal_name(exc)}; no video was written", exit_status(exc))
    if status is not None:
        return status
    if args.out is not None:
        from telesurg.render import VIDEO_SUFFIXES

        try:
            check_output_file(args.out, "--out", VIDEO_SUFFIXES)
        except OutputError as exc:
            return _fail(f"error: {exc}", 2)
    options = {"fps": args.fps, "width": args.width, "height": args.height, "camera": args.camera,
               "speed": args.speed}
    return _render_video(args.run, args.out, options, args.progress)


def _sweep(args: argparse.Namespace) -> int:
    from telesurg.sweep.cli import sweep_command

    return sweep_command(args)


def _sweep_report(args: argparse.Namespace) -> int:
    from telesurg.sweep.cli import report_command

    return report_command(args)


COMMANDS = {"run": _run, "scenario": _scenario, "scenarios": _scenarios, "check": _check, "report": _report,
            "reproduce": _reproduce, "render": _render, "layout": _layout, "sweep": _sweep,
            "sweep-report": _sweep_report}


def _quiet_stdout() -> None:
    """Point stdout at /dev/null, so the interpreter's last flush does not fail on the closed pipe."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # not a real file (tests capture stdout)
        pass


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` (default: the process's arguments) and run the command; its exit status.

    The module docstring's exit statuses: 0 done, 1 diverged or failed, 2 bad input (a bare
    ``telesurg`` prints its help), 128 + a signal's number, 141 (BROKEN_PIPE_STATUS) when stdout's
    reader went away. Argument errors exit 2 from the parser itself.
    """
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:  # a bare `telesurg`: what it can do
        sys.stderr.write(parser.format_help())
        return 2
    try:
        with command_scope():  # the output folder locks a command takes are held until it ends
            status = COMMANDS[args.command](args)
        sys.stdout.flush()
    except BrokenPipeError:  # `telesurg ... | head`: the reader has what it wanted
        _quiet_stdout()
        return BROKEN_PIPE_STATUS
    return status


def exit_main() -> None:
    """The ``telesurg`` command: :func:`main`, then the process ends at once with its status.

    Python's teardown of numba, MuJoCo and pyarrow costs about 0.4 s a command, and there is nothing
    left for it to do: every file a command writes is closed and renamed into place before main
    returns, and its pools, threads and servers are shut down. A process that loaded Ray exits the
    usual way, since Ray's exit handler stops the local instance it started.
    """
    status = main()
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except BrokenPipeError:
        _quiet_stdout()
        status = BROKEN_PIPE_STATUS
    if "ray" in sys.modules:
        sys.exit(status)
    os._exit(status if isinstance(status, int) else 1)


if __name__ == "__main__":
    exit_main()
