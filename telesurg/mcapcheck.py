"""``telesurg check``: what an MCAP log holds, whether it is complete, and recovery of a killed run's log.

A run killed hard (``kill -9``, power loss) leaves a file without its summary,
index and footer; its finished chunks are still readable in file order.
:func:`inspect_log` streams the records to report them, and :func:`recover_log`
rewrites every recoverable record into a complete file.
"""

from __future__ import annotations

import hashlib
import json
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import EndOfFile, RecordLengthLimitExceeded
from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, Chunk, DataEnd, Footer, Message, Metadata, Schema
from mcap.stream_reader import CRCValidationError, StreamReader, breakup_chunk
from mcap.writer import CompressionType, Writer

from telesurg.mcaplog import READ_ERRORS, LogError, resolve_log_path
from telesurg.network.config import embed_traces
from telesurg.outputs import atomic_path, short_text
from telesurg.scenario import (
    Scenario,
    ScenarioError,
    load_components,
    parse_override,
    scenario_from_dict,
    unimported_components,
    with_overrides,
)


@dataclass
class TopicSummary:
    """One channel of a log, as :func:`inspect_log` counted it.

    Its topic, schema name and message encoding, the messages read, and the first and last log
    times (ns of sim time; None before a message).
    """

    topic: str
    schema: str
    encoding: str
    messages: int = 0
    first_time: int | None = None  # ns (sim time)
    last_time: int | None = None


@dataclass
class LogReport:
    """What :func:`inspect_log` found in one file."""

    path: Path
    size: int  # bytes
    complete: bool  # footer read and every record intact: summary and index written
    readable_bytes: int  # end of the last whole record
    chunks: int = 0
    topics: dict[int, TopicSummary] = field(default_factory=dict)  # by channel id
    metadata: list[str] = field(default_factory=list)
    attachments: list[str] = field(default_factory=list)
    stopped_by: str = ""  # why reading stopped early, for an incomplete file
    corrupt: str = ""  # why the file is damaged (CRC or record errors), "" if it is not
    finished: bool = False  # the file ends with a footer and the closing magic: its writer finished

    @property
    def messages(self) -> int:
        """The messages read, every topic."""
        return sum(t.messages for t in self.topics.values())

    @property
    def condition(self) -> str:
        """complete, unfinished (records intact, no summary: a killed writer) or corrupt."""
        return "corrupt" if self.corrupt else "complete" if self.complete else "unfinished"

    def time_range(self) -> tuple[float, float] | None:
        """The first and last log times over every topic (s of sim time), or None with no message."""
        stamps = [s for t in self.topics.values() for s in (t.first_time, t.last_time) if s is not None]
        return (min(stamps) / 1e9, max(stamps) / 1e9) if stamps else None


#: What reading a file that simply ends too early raises: a torn last record, no footer. The
#: foxglove writer streams a chunk under a placeholder length (2^64 - 1) until it ends it, so a
#: killed writer's last record is often "too long".
_END_OF_DATA = (EndOfFile, EOFError, struct.error, RecordLengthLimitExceeded)
_FOOTER = struct.Struct("<BQQQI")  # opcode, length, summary_start, summary_offset_start, summary_crc
_MAGIC = b"\x89MCAP0\r\n"


def _tail(path: Path, size: int) -> tuple[int, int] | None:
    """(summary_start, summary_crc) if the file ends with a footer and the MCAP magic, else None."""
    if size < len(_MAGIC) * 2 + _FOOTER.size:
        return None
    with open(path, "rb") as f:
        f.seek(size - len(_MAGIC) - _FOOTER.size)
        tail = f.read()
    if tail[-len(_MAGIC):] != _MAGIC:
        return None
    opcode, length, summary_start, _, summary_crc = _FOOTER.unpack(tail[:_FOOTER.size])
    if opcode != Opcode.FOOTER or length != _FOOTER.size - 9:
        return None
    return summary_start, summary_crc


def _summary_crc_problem(path: Path, size: int, summary_start: int, summary_crc: int) -> str:
    """Why the summary section fails its CRC ('' if it passes or has none)."""
    if summary_crc == 0 or summary_start == 0:
        return ""
    end = size - len(_MAGIC) - 4  # up to the footer's summary_crc field
    if not 0 < summary_start <= end:
        return f"the footer points its summary at byte {summary_start:,}, outside the file"
    crc = 0
    with open(path, "rb") as f:
        f.seek(summary_start)
        left = end - summary_start
        while left > 0:
            block = f.read(min(left, 1 << 20))
            if not block:
                break
            crc = zlib.crc32(block, crc)
            left -= len(block)
    return "" if crc == summary_crc else "the summary section fails its CRC"


def _attachment_crc_ok(f, start: int, end: int) -> bool:
    """An Attachment record's own CRC (the mcap reader skips it): crc32 of its fields after the
    opcode and length, stored in its last 4 bytes (0: none)."""
    here = f.tell()
    try:
        f.seek(start)
        raw = f.read(end - start)
    finally:
        f.seek(here)
    if len(raw) < 13:
        return False
    stored = struct.unpack("<I", raw[-4:])[0]
    return stored == 0 or zlib.crc32(raw[9:-4]) == stored


def _records(path: Path, report: LogReport) -> Iterator[object]:
    """Every whole record in file order; stops quietly at a torn, corrupt or missing tail, noting why
    in report: stopped_by always, corrupt when the records themselves are damaged (a CRC, a record
    that does not parse, a file whose writer finished but that ends too early)."""
    tail = _tail(path, report.size)
    report.finished = tail is not None
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, validate_crcs=True, emit_chunks=True).records:
                start, report.readable_bytes = report.readable_bytes, f.tell()
                if isinstance(record, Chunk):
                    inner = breakup_chunk(record, validate_crc=True)
                    report.chunks += 1
                    yield from inner
                else:
                    if isinstance(record, Attachment) and not _attachment_crc_ok(f, start, f.tell()):
                        raise CRCValidationError(0, 1, record)
                    yield record
            report.readable_bytes = f.tell()
        except READ_ERRORS as exc:
            report.stopped_by = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
            report.stopped_by = short_text(" ".join(report.stopped_by.split()), 200)
            if isinstance(exc, CRCValidationError):
                report.corrupt = f"{type(exc.record).__name__} record fails its CRC"
            elif not isinstance(exc, _END_OF_DATA):
                report.corrupt = f"a damaged record ({report.stopped_by})"
            elif report.finished:
                report.corrupt = ("the file ends with a footer, so its writer finished, but a record "
                                  f"before it is damaged ({report.stopped_by})")
            if report.corrupt:
                report.corrupt += f" after byte {report.readable_bytes:,}"
                report.complete = False
    if tail is not None and not report.corrupt and not report.stopped_by:
        report.corrupt = _summary_crc_problem(path, report.size, *tail)
        if report.corrupt:
            report.complete = False


def inspect_log(run: str | Path) -> LogReport:
    """Stream a log and report its topics, counts, time range and completeness."""
    path = resolve_log_path(run)
    report = LogReport(path, path.stat().st_size, complete=False, readable_bytes=0)
    schemas: dict[int, Schema] = {}
    for _ in _scan(path, report, schemas):
        pass
    if report.readable_bytes == 0 and report.stopped_by:
        raise LogError(f"{path}: not an MCAP file ({report.stopped_by})")
    return report


def _scan(path: Path, report: LogReport, schemas: dict[int, Schema]) -> Iterator[object]:
    """Fill report while yielding the data records (schemas, channels, messages, metadata, attachments)."""
    in_summary = False
    for record in _records(path, report):
        if isinstance(record, DataEnd):
            in_summary = True  # what follows repeats schemas and channels, or indexes them
        elif isinstance(record, Footer):
            report.complete = True
        elif in_summary:
            continue
        elif isinstance(record, Schema):
            schemas[record.id] = record
            yield record
        elif isinstance(record, Channel):
            schema = schemas.get(record.schema_id)
            report.topics.setdefault(record.id, TopicSummary(
                record.topic, schema.name if schema else "", record.message_encoding))
            yield record
        elif isinstance(record, Message):
            topic = report.topics.get(record.channel_id)
            if topic is None:  # no channel record before it: written by something else, or damaged
                report.corrupt = report.corrupt or f"a message on channel {record.channel_id}, never declared"
                continue
            topic.messages += 1
            if topic.first_time is None:
                topic.first_time = record.log_time
            topic.last_time = record.log_time
            yield record
        elif isinstance(record, Metadata):
            report.metadata.append(record.name)
            yield record
        elif isinstance(record, Attachment):
            report.attachments.append(record.name)
            yield record


def recover_log(run: str | Path, out: str | Path) -> LogReport:
    """Write every recoverable record of a log into a complete MCAP file at out; report the new file."""
    path = resolve_log_path(run)
    out = Path(out)
    if out.resolve() == path.resolve():
        raise LogError(f"{out}: would overwrite the log being recovered")
    source = LogReport(path, path.stat().st_size, complete=False, readable_bytes=0)
    schema_ids: dict[int, int] = {}
    channel_ids: dict[int, int] = {}
    schemas: dict[int, Schema] = {}
    with atomic_path(out) as partial, open(partial, "wb") as f:
        writer = Writer(f, compression=CompressionType.ZSTD)
        writer.start(profile="", library="telesurg check --recover")
        for record in _scan(path, source, schemas):
            if isinstance(record, Schema):
                schema_ids[record.id] = writer.register_schema(record.name, record.encoding, record.data)
            elif isinstance(record, Channel):
                channel_ids[record.id] = writer.register_channel(
                    record.topic, record.message_encoding, schema_ids.get(record.schema_id, 0),
                    dict(record.metadata))
            elif isinstance(record, Message):
                writer.add_message(channel_ids[record.channel_id], record.log_time, record.data,
                                   record.publish_time, record.sequence)
            elif isinstance(record, Metadata):
                writer.add_metadata(record.name, dict(record.metadata))
            elif isinstance(record, Attachment):
                writer.add_attachment(record.create_time, record.log_time, record.name,
                                      record.media_type, record.data)
        writer.finish()
        if source.readable_bytes == 0 and source.stopped_by:
            raise LogError(f"{path}: not an MCAP file ({source.stopped_by})")  # out stays untouched
    return inspect_log(out)


def format_report(report: LogReport) -> str:
    """The text ``telesurg check`` prints."""
    lines = []
    readable = (f"{report.messages:,} messages in {report.chunks} chunk{'s' if report.chunks != 1 else ''}, "
                f"{report.readable_bytes:,} of {report.size:,} bytes")
    if report.corrupt:
        lines.append(f"{report.path}: CORRUPT, {report.corrupt}; readable before the damage: {readable}")
    elif report.complete:
        lines.append(f"{report.path}: complete MCAP log (summary and index written), {report.size:,} bytes")
    else:
        lines.append(f"{report.path}: INCOMPLETE, no summary or index (the writer did not finish); "
                     f"recoverable: {readable}")
    span = report.time_range()
    if span is not None:
        lines.append(f"  time range: {span[0]:.3f} .. {span[1]:.3f} s")
    width = max([len(t.topic) for t in report.topics.values()] + [5])
    lines.append(f"  {'topic':{width}s}  {'schema':26s} {'messages':>9s}  time range (s)")
    for t in sorted(report.topics.values(), key=lambda t: t.topic):
        when = (f"{t.first_time / 1e9:.3f} .. {t.last_time / 1e9:.3f}" if t.first_time is not None else "-")
        lines.append(f"  {t.topic:{width}s}  {t.schema:26s} {t.messages:9,d}  {when}")
    lines.append(f"  metadata: {', '.join(report.metadata) or 'none'}; "
                 f"attachments: {', '.join(report.attachments) or 'none'}")
    return "\n".join(lines)


def verdict(report: LogReport) -> str:
    """One line for a log that is not complete: unfinished or corrupt, and what --recover can do."""
    if report.corrupt:
        return (f"{report.path}: corrupt: {report.corrupt}; --recover copies the "
                f"{report.messages:,} messages before the damage")
    return (f"{report.path}: incomplete: the writer did not finish (killed?); --recover copies its "
            f"{report.messages:,} readable messages into a complete file")


def _preset_refills(data: dict, overrides: list[str]) -> dict:
    """A logged scenario sets every key: a preset set on top of it fills its keys again."""
    from telesurg.network.config import refill_preset
    from telesurg.scenario import parse_override

    paths = [parse_override(text)[0] for text in overrides]
    if ["channel", "preset"] not in paths or not isinstance(data.get("channel"), dict):
        return data
    given = {p[1] for p in paths if len(p) == 2 and p[0] == "channel"}
    return {**data, "channel": refill_preset(data["channel"], given)}


def logged_scenario(run: str | Path, overrides: list[str] = (), *, to_run: bool = False,
                    trust_components: bool = False) -> Scenario:
    """The scenario a log was made with (its ``scenario`` metadata), plus any --set overrides.

    A log is data: a user component it names (``"package.module:Class"``) is checked as an
    import path and not imported. ``to_run`` (``telesurg run --from``): the scenario is to be
    run, so each such component is imported and checked, which runs its module's code; a
    component the log names whose module this process has not imported already (an API user's
    own code) is refused with ScenarioError unless ``trust_components`` (``--trust-components``).
    A component set by an override is the user's own choice and is imported as a scenario file's.

    Raises LogError if the log has no scenario or its stored sha256 does not
    match the stored JSON (the metadata was altered), ScenarioError for a bad override.
    """
    path = resolve_log_path(run)
    report = LogReport(path, path.stat().st_size, complete=False, readable_bytes=0)
    stored = None
    for record in _records(path, report):
        if isinstance(record, Metadata) and record.name == "scenario":
            stored = dict(record.metadata)
            break
    if stored is None or "json" not in stored:
        raise LogError(f"{path}: holds no scenario metadata"
                       + (f" ({report.stopped_by})" if report.stopped_by else ""))
    if "sha256" in stored and hashlib.sha256(stored["json"].encode()).hexdigest() != stored["sha256"]:
        raise LogError(f"{path}: scenario metadata does not match its sha256")
    try:
        data = json.loads(stored["json"])
    except ValueError as exc:
        raise LogError(f"{path}: scenario metadata is not JSON ({short_text(str(exc), 120)})") from None
    if not isinstance(data, dict):
        raise LogError(f"{path}: scenario metadata is not a table of sections")
    data = _preset_refills(data, overrides)
    data = with_overrides(data, overrides)
    if isinstance(data.get("channel"), dict):  # a trace file given by --set: read it, relative to cwd
        data["channel"] = embed_traces(data["channel"], Path.cwd())
    scenario = scenario_from_dict(data, import_components=False)
    if to_run:
        given = {".".join(parse_override(text)[0]) for text in overrides}
        named = [(key, value) for key, value in unimported_components(scenario) if key not in given]
        if named and not trust_components:
            key, value = named[0]
            raise ScenarioError(f"{path} names user code ({key} = {json.dumps(value)}); rerun with "
                                "--trust-components to import it")
        load_components(scenario)
    return scenario
