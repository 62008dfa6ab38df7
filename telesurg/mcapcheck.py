"""``telesurg check``: what an MCAP log holds, whether it is complete, and recovery of a killed run's log.

A run killed hard (``kill -9``, power loss) leaves a file without its summary,
index and footer; its finished chunks are still readable in file order.
:func:`inspect_log` streams the records to report them, and :func:`recover_log`
rewrites every recoverable record into a complete file.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Attachment, Channel, Chunk, DataEnd, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import CompressionType, Writer

from telesurg.mcaplog import READ_ERRORS, LogError, resolve_log_path
from telesurg.scenario import Scenario, scenario_from_dict, with_overrides


@dataclass
class TopicSummary:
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
    complete: bool  # footer read: summary and index written
    readable_bytes: int  # end of the last whole record
    chunks: int = 0
    topics: dict[int, TopicSummary] = field(default_factory=dict)  # by channel id
    metadata: list[str] = field(default_factory=list)
    attachments: list[str] = field(default_factory=list)
    stopped_by: str = ""  # why reading stopped early, for an incomplete file

    @property
    def messages(self) -> int:
        return sum(t.messages for t in self.topics.values())

    def time_range(self) -> tuple[float, float] | None:
        stamps = [s for t in self.topics.values() for s in (t.first_time, t.last_time) if s is not None]
        return (min(stamps) / 1e9, max(stamps) / 1e9) if stamps else None


def _records(path: Path, report: LogReport) -> Iterator[object]:
    """Every whole record in file order; stops quietly at a torn or missing tail (noted in report)."""
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, validate_crcs=True, emit_chunks=True).records:
                report.readable_bytes = f.tell()
                if isinstance(record, Chunk):
                    report.chunks += 1
                    yield from breakup_chunk(record, validate_crc=True)
                else:
                    yield record
            report.readable_bytes = f.tell()
        except READ_ERRORS as exc:
            report.stopped_by = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__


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
            topic = report.topics[record.channel_id]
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
    with open(out, "wb") as f:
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
        out.unlink()
        raise LogError(f"{path}: not an MCAP file ({source.stopped_by})")
    return inspect_log(out)


def format_report(report: LogReport) -> str:
    """The text ``telesurg check`` prints."""
    lines = []
    if report.complete:
        lines.append(f"{report.path}: complete MCAP log (summary and index written), {report.size:,} bytes")
    else:
        lines.append(f"{report.path}: INCOMPLETE, no summary or index (the writer did not finish); "
                     f"recoverable: {report.messages:,} messages in {report.chunks} chunks, "
                     f"{report.readable_bytes:,} of {report.size:,} bytes")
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


def logged_scenario(run: str | Path, overrides: list[str] = ()) -> Scenario:
    """The scenario a log was made with (its ``scenario`` metadata), plus any --set overrides.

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
    return scenario_from_dict(with_overrides(json.loads(stored["json"]), overrides))
