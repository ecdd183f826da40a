"""Writing a run log while the run goes, so that no reader ever sees a count that lies.

A run is one MCAP file: the header, a ``rotorsim.run`` metadata record (the caller's metadata
plus the units, frame conventions and recorded nodes taken from :mod:`rotorsim.results`), the
scenario file as an attachment, the schema and channel records, then zstd chunks of
``/rotor/state`` messages, and at the end a ``rotorsim.summary`` (finished) or
``rotorsim.aborted`` (interrupted) metadata record, the data end, the summary section and the
footer.

How the file stays valid
------------------------
The file is written through one primitive: a whole record (or a chunk with its message index)
is written, and only then does the writer's account of what is on disk (byte length,
data-section CRC, messages stored, chunk, metadata and attachment indexes, samples accepted
into the chunk in progress) change, in a single assignment of an immutable snapshot. An
exception can arrive anywhere (Ctrl-C, a SIGTERM turned into an exception, a full disk): the
file is then the committed records plus at most part of the one being written, and the
snapshot is either the old or the new one, never a mixture. Closing (:meth:`RunRecorder.finish`,
the abort of a ``with`` block that raised, a failure) first cuts the file back to the committed
length, writes the chunk in progress and the closing record, then the data end, a summary
section computed from the snapshot alone, the footer and the closing magic. Each of these
steps commits in turn, so a closing that is itself interrupted resumes where it stopped, and
SIGINT and SIGTERM are held back while it runs (:func:`rotorsim.safeio.deferred_signals`).

So whatever arrives and whenever, the file ends either with a summary whose counts are those
of the records on disk, or with a footer and no summary, or (SIGKILL, or a disk too full even
for the footer) after its last whole record without a footer, where a reader that scans from
the start (:func:`rotorsim.mcaplog.read_run`, mcap's stream reader) finds every chunk that was
written. Every sample that :meth:`RunRecorder.write_block` accepted is in the file after any
interrupt but SIGKILL (which loses at most ``flush_every_s`` of simulated time, the chunk in
progress) or a full disk (which keeps the chunks that fitted, and says how many samples).

The messages are encoded as whole MCAP records with numpy (:meth:`Layout.records`); measured
with ``benchmarks/mcap_encode.py``.
"""

from __future__ import annotations

import contextlib
import datetime
import errno
import math
import os
import struct
import sys
import zlib
from typing import IO, NamedTuple

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.writer import LIBRARY_IDENTIFIER

from rotorsim import __version__, safeio
from rotorsim.results import NODE_VARIABLES, NodeMotion

from .schema import (
    ABORT_METADATA,
    CHUNK_SIZE,
    MAGIC,
    RESERVED_KEYS,
    RUN_METADATA,
    SCENARIO_MEDIA_TYPE,
    SCHEMA_NAME,
    SUMMARY_METADATA,
    TOPIC,
    Layout,
    descriptor_set,
    layout_metadata,
    node_tuple,
    to_json,
)

__all__ = ["RunRecorder", "RecordingError", "run_metadata"]

#: How far the opening records have reached the disk.
_NOTHING, _HEADER, _RUN, _SCENARIO, _SCHEMA, _READY = range(6)
_SCHEMA_ID = 1
_CHANNEL_ID = 1


class RecordingError(OSError):
    """Writing the log failed (full disk, I/O error).

    The message says how many samples the file keeps; :func:`rotorsim.mcaplog.read_run`
    reads them.
    """


class _State(NamedTuple):
    """What is on disk, and what is accepted but still in memory. Replaced whole, never changed."""

    stage: int = _NOTHING  # opening records on disk
    offset: int = 0  # bytes of whole records on disk
    crc: int = 0  # CRC-32 of those bytes: the data-section CRC so far
    stored: int = 0  # messages in the chunks on disk
    chunks: int = 0  # chunks on disk (entries of the chunk index list that count)
    metadata: int = 0  # metadata records on disk
    attachments: int = 0  # attachments on disk
    first_time: int = 0  # log time (ns) of the first message on disk
    last_time: int = 0  # log time of the last message on disk
    open_bytes: int = 0  # message records accepted into the chunk in progress
    open_count: int = 0
    open_first_t: float = math.nan  # t of its first sample (for the flush rule)
    accepted: int = 0  # samples accepted by write_block: stored + open_count
    last_log_time: int = -1
    last_t: float = math.nan
    end_record: str = ""  # the closing metadata record, once on disk
    closed: bool = False  # data end, summary section, footer and magic on disk


class _FileSink:
    """A file descriptor the recorder owns (held under an exclusive lock)."""

    def __init__(self, fd: int):
        self.fd = fd

    def position(self) -> int:
        return os.lseek(self.fd, 0, os.SEEK_CUR)

    def write(self, data: bytes) -> None:
        view = memoryview(data)
        while view.nbytes:
            n = os.write(self.fd, view)
            if n <= 0:
                raise OSError(errno.EIO, "write returned no progress")
            view = view[n:]

    def cut(self, offset: int) -> None:
        """Drop everything after ``offset`` (part of a record that was being written)."""
        os.ftruncate(self.fd, offset)
        os.lseek(self.fd, offset, os.SEEK_SET)

    def flush(self) -> None:
        pass  # os.write leaves nothing in a user-space buffer

    def close(self) -> None:
        fd, self.fd = self.fd, -1
        if fd >= 0:
            os.close(fd)


class _StreamSink:
    """A caller's binary stream (not closed); offsets count from where it stood at the start."""

    def __init__(self, stream: IO[bytes]):
        self.stream = stream
        self.base = stream.tell()

    def position(self) -> int:
        return self.stream.tell() - self.base

    def write(self, data: bytes) -> None:
        view = memoryview(data)
        while view.nbytes:
            n = self.stream.write(view)
            n = view.nbytes if n is None else n
            if n <= 0:
                raise OSError(errno.EIO, "write returned no progress")
            view = view[n:]

    def cut(self, offset: int) -> None:
        try:
            seekable = self.stream.seekable()
        except (AttributeError, OSError, ValueError):
            seekable = False
        if not seekable or not hasattr(self.stream, "truncate"):
            raise OSError(errno.ESPIPE, "the stream holds part of a record and cannot be cut back to the last whole one")
        self.stream.seek(self.base + offset)
        self.stream.truncate()

    def flush(self) -> None:
        self.stream.flush()

    def close(self) -> None:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            self.stream.flush()


def _record(*records) -> bytes:
    builder = RecordBuilder()
    for record in records:
        record.write(builder)
    return builder.end()


def _message_index(times: np.ndarray, record_size: int) -> bytes:
    """The message index record of a chunk of equal-sized message records (``MessageIndex.write``, vectorised)."""
    entries = np.empty((times.size, 2), "<u8")
    entries[:, 0] = times
    entries[:, 1] = np.arange(times.size, dtype=np.uint64) * np.uint64(record_size)
    body = entries.tobytes()
    return struct.pack("<BQHI", Opcode.MESSAGE_INDEX, 2 + 4 + len(body), _CHANNEL_ID, len(body)) + body


def run_metadata(scenario, settings, modes: int | None = None) -> dict[str, str]:
    """The caller's part of the ``rotorsim.run`` record for a scenario run.

    Parameters
    ----------
    scenario : rotorsim.scenario.Scenario
        Gives ``title``, ``path`` and ``sha256`` of the scenario text.
    settings : rotorsim.scenario.RunSettings
        Solver and profile settings; its ``describe()`` is stored as JSON.
    modes : int, optional
        Number of modes actually used, if it overrides ``settings.modes``.

    Returns
    -------
    dict of str to str
        rotorsim version, scenario title/file/hash, solver settings and the wall-clock
        start (UTC, ISO 8601). Units and conventions are added by :class:`RunRecorder`.
    """
    solver = dict(settings.describe())
    if modes is not None:
        solver["modes"] = modes
    return {
        "rotorsim_version": __version__,
        "scenario_title": str(scenario.title),
        "scenario_file": os.path.basename(str(scenario.path)),
        "scenario_sha256": str(scenario.sha256),
        "solver": to_json(solver),
        "wall_clock_start": datetime.datetime.now(datetime.UTC).isoformat(timespec="milliseconds"),
        "python": f"{sys.version_info.major}.{sys.version_info.minor}.{sys.version_info.micro}",
        "numpy": np.__version__,
    }


class RunRecorder:
    """Write a run to an MCAP file as it is simulated.

    Parameters
    ----------
    path : str, os.PathLike or binary stream
        File to create, or an open binary stream with ``write``, ``flush`` and ``tell`` (it is
        not closed; with ``seek`` and ``truncate`` it can also be cut back after a failed
        write). A path is created through :func:`rotorsim.safeio.open_exclusive`: it is held
        under an exclusive lock while written (a second writer fails with
        :class:`~rotorsim.safeio.OutputBusy`), never one of the inputs of the current
        :func:`~rotorsim.safeio.output_policy`, and an existing file is replaced only if the
        policy allows it (library default: yes; the command line: ``--force``).
    nodes : tuple of int
        1-based node numbers of the columns of the node arrays given to :meth:`write_block`.
    bearing_nodes : tuple of int
        1-based node number of each bearing column.
    metadata : dict of str to str
        Run description for the ``rotorsim.run`` record: rotorsim version, scenario hash,
        solver settings, wall-clock start, ... The recorder adds units, frame conventions and
        the layout under the keys ``format, topic, schema, schema_sha256, nodes, bearing_nodes,
        units, variables, conventions, flush_every_s``, which ``metadata`` must not use.
    scenario_name : str
        Attachment name of the scenario file (e.g. ``"jeffcott.toml"``).
    scenario_text : str
        The scenario file's text, attached as ``application/toml``.
    flush_every_s : float
        Longest stretch of simulated time (s) kept in memory: the chunk in progress is written
        out when its samples span this much, so a killed process loses less.

    Notes
    -----
    Use as a context manager and call :meth:`finish` at the end of a successful run. If the
    block exits with an exception (Ctrl-C included, wherever it lands), or without
    ``finish``, the file is closed properly with a ``rotorsim.aborted`` record instead of the
    summary, and every sample accepted so far is kept. A failing disk raises
    :class:`RecordingError` (an ``OSError``) saying how many samples the file keeps; the file
    is closed as far as the disk allows. See the module notes for the guarantee.
    """

    def __init__(
        self,
        path: str | os.PathLike | IO[bytes],
        *,
        nodes: tuple[int, ...],
        bearing_nodes: tuple[int, ...],
        metadata: dict[str, str],
        scenario_name: str,
        scenario_text: str,
        flush_every_s: float = 0.5,
    ):
        self._state = "new"
        self._nodes = node_tuple(nodes, "nodes")
        self._bearing_nodes = node_tuple(bearing_nodes, "bearing_nodes")
        if not (math.isfinite(flush_every_s) and flush_every_s > 0):
            raise ValueError(f"flush_every_s must be a positive number of seconds, got {flush_every_s!r}")
        clash = sorted(set(metadata) & set(RESERVED_KEYS))
        if clash:
            raise ValueError(f"metadata keys {clash} are filled in by the recorder; rename them")
        bad = [k for k, v in metadata.items() if not isinstance(k, str) or not isinstance(v, str)]
        if bad:
            raise TypeError(f"metadata must map str to str; not so for keys {bad}")
        self._layout = Layout(self._nodes, self._bearing_nodes)
        self._flush_every_s = float(flush_every_s)
        #: Messages per chunk at most: a chunk is written out once it holds more than CHUNK_SIZE bytes.
        self._chunk_messages = CHUNK_SIZE // self._layout.record_size + 1
        self._s = _State()
        self._buffer = bytearray()  # the chunk in progress; only its first open_bytes count
        self._chunk_indexes: list[ChunkIndex] = []  # only the first chunks count
        self._metadata_indexes: list[MetadataIndex] = []
        self._attachment_indexes: list[AttachmentIndex] = []
        self._compressor = zstandard.ZstdCompressor()
        schema = descriptor_set()
        record = dict(metadata)
        record.update(layout_metadata(self._nodes, self._bearing_nodes, self._flush_every_s, schema))
        self._schema = Schema(id=_SCHEMA_ID, name=SCHEMA_NAME, encoding="protobuf", data=schema)
        self._channel = Channel(
            id=_CHANNEL_ID,
            topic=TOPIC,
            message_encoding="protobuf",
            schema_id=_SCHEMA_ID,
            metadata={"nodes": record["nodes"], "bearing_nodes": record["bearing_nodes"]},
        )
        if isinstance(path, (str, os.PathLike)):
            self._name = os.fspath(path)
            self._sink: _FileSink | _StreamSink = _FileSink(safeio.open_exclusive(self._name))
        else:
            self._name = getattr(path, "name", repr(path))
            self._sink = _StreamSink(path)
        self._state = "open"
        try:
            self._open(record, scenario_name, scenario_text)
        except OSError as exc:
            self._fail(exc, "opening")
        except BaseException as exc:
            self._abort(f"{type(exc).__name__}: {exc}".rstrip(": ") + " (while opening the log)")
            raise

    # -- context manager -----------------------------------------------------------------
    def __enter__(self) -> RunRecorder:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if self._state != "open":
            return False
        reason = "recorder closed without finish()" if exc_type is None else f"{exc_type.__name__}: {exc}".rstrip(": ")
        try:
            self._abort(reason)
        except RecordingError as failure:
            if exc is None:
                raise
            exc.add_note(str(failure))
            return False
        if exc is not None:
            exc.add_note(self.kept())  # what the interrupt left (the command line prints it)
        return False

    def kept(self) -> str:
        """What the file holds, in words: for messages after an interrupt or at the end."""
        s = self._s
        samples = f"{s.stored} samples" + (f" (t = {s.first_time / 1e9:.6g} .. {self._t_of(s):.6g} s)" if s.stored else "")
        if s.closed:
            how = "with its summary" if s.end_record == SUMMARY_METADATA else "without a summary (the run did not finish)"
            return f"the log {self._name} was closed {how} and keeps {samples}; it is readable by any MCAP reader"
        return f"the log {self._name} keeps {samples} up to its last whole chunk, without a footer; rotorsim replay reads it"

    def __del__(self):
        # A recorder dropped while open (an interrupt between the constructor and ``with``).
        try:
            if getattr(self, "_state", None) == "open":
                self._close(ABORT_METADATA, self._abort_record("recorder dropped without finish()"), emergency=True)
                self._state = "aborted"
        except BaseException:  # noqa: S110 - nothing can be reported from a finalizer
            pass

    # -- public API ------------------------------------------------------------------------
    @property
    def samples(self) -> int:
        """Samples accepted so far (all of them reach the file unless the process is killed)."""
        return self._s.accepted

    def write_block(
        self,
        t: np.ndarray,
        speed: np.ndarray,
        angle: np.ndarray,
        acceleration: np.ndarray,
        stationary: NodeMotion,
        rotating: NodeMotion,
        bearing_fy: np.ndarray,
        bearing_fz: np.ndarray,
    ) -> None:
        """Append k samples, one ``/rotor/state`` message each.

        Parameters
        ----------
        t, speed, angle, acceleration : array, shape (k,)
            Time (s, strictly increasing over the whole run, ≥ 0), spin speed Ω (rad/s), spin
            angle θ (rad), dΩ/dt (rad/s²).
        stationary, rotating : NodeMotion
            Node displacements in frames S and R, each array of shape (k, nodes).
        bearing_fy, bearing_fz : array, shape (k, bearings)
            Bearing forces on the shaft, stationary frame (N).

        Notes
        -----
        ``log_time = publish_time = round(t·1e9)`` ns and ``sequence`` is the running sample
        index. Call with blocks of samples (a solver output interval): the per-call cost is a
        few tens of µs, the per-sample cost about a µs. If the call is interrupted, a first
        part of the block may have been accepted (:attr:`samples` says how much).
        """
        self._require_open()
        t = np.asarray(t, dtype=np.float64)
        k = t.shape[0] if t.ndim == 1 else -1
        if k < 0:
            raise ValueError(f"t must have shape (k,), got {t.shape}")
        expected = {"speed": (k,), "angle": (k,), "acceleration": (k,)}
        given = {"speed": speed, "angle": angle, "acceleration": acceleration}
        for frame, motion in (("stationary", stationary), ("rotating", rotating)):
            for name in NODE_VARIABLES:
                expected[f"{frame}.{name}"] = (k, len(self._nodes))
                given[f"{frame}.{name}"] = getattr(motion, name)
        for name, value in (("bearing_fy", bearing_fy), ("bearing_fz", bearing_fz)):
            expected[name] = (k, len(self._bearing_nodes))
            given[name] = value
        for name, value in given.items():
            if np.shape(value) != expected[name]:
                raise ValueError(f"{name} has shape {np.shape(value)}, expected {expected[name]} (k = {k} samples)")
        if k == 0:
            return
        if not np.all(np.isfinite(t)) or t[0] < 0:
            raise ValueError("t must be finite and non-negative (MCAP times are unsigned nanoseconds)")
        log_time = np.rint(t * 1e9).astype(np.int64)
        s = self._s
        if log_time[0] <= s.last_log_time or np.any(np.diff(log_time) <= 0):
            raise ValueError(
                "sample times must increase strictly, by at least 1 ns, over the whole run "
                f"(block starts at t = {t[0]!r} s, previous sample at t = {s.last_t!r} s)"
            )
        values = Layout.values(t, speed, angle, acceleration, stationary, rotating, bearing_fy, bearing_fz)
        block = memoryview(self._layout.records(values, _CHANNEL_ID, s.accepted, log_time)).cast("B")
        size = self._layout.record_size
        start = 0
        try:
            while start < k:
                s = self._s
                first_t = s.open_first_t if s.open_count else float(t[start])
                room = self._chunk_messages - s.open_count
                stop = min(k, start + room)
                due = np.flatnonzero(t[start:stop] - first_t >= self._flush_every_s)
                if due.size:
                    stop = start + int(due[0]) + 1
                full = due.size > 0 or s.open_count + (stop - start) >= self._chunk_messages
                buffer = self._buffer
                del buffer[s.open_bytes :]
                buffer += block[start * size : stop * size]
                self._s = s._replace(
                    open_bytes=s.open_bytes + (stop - start) * size,
                    open_count=s.open_count + (stop - start),
                    open_first_t=first_t,
                    accepted=s.accepted + (stop - start),
                    last_log_time=int(log_time[stop - 1]),
                    last_t=float(t[stop - 1]),
                )
                if full:
                    self._write_chunk()
                start = stop
        except OSError as exc:
            self._fail(exc, "writing")

    def finish(self, summary: dict) -> None:
        """Write the ``rotorsim.summary`` record and close the file.

        Parameters
        ----------
        summary : dict
            Status, sample count, peak amplitudes, ... Each value is stored as JSON text
            (numpy scalars and arrays become numbers and lists); :func:`read_run` parses them
            back. The recorder adds ``recorded_samples``, the samples in the file.
        """
        self._require_open()
        record = {str(key): to_json(value) for key, value in summary.items()}
        try:
            with safeio.deferred_signals():
                self._close(SUMMARY_METADATA, lambda s: {**record, "recorded_samples": str(s.stored)})
        except OSError as exc:
            self._fail(exc, "finishing")
        self._state = "finished"
        safeio.record_outcome(self.kept())

    def close(self) -> None:
        """Close without a summary (the run did not finish); a no-op after :meth:`finish`."""
        if self._state == "open":
            self._abort("recorder closed without finish()")

    # -- writing records -------------------------------------------------------------------
    def _require_open(self) -> None:
        if self._state != "open" or self._s.closed:
            raise RuntimeError(f"the MCAP log {self._name} is {self._state}; nothing more can be written")

    def _commit(self, s: _State, data: bytes, **changes) -> None:
        """Write ``data`` after the records of ``s``, then account for it: the one way bytes reach the file."""
        sink = self._sink
        if sink.position() != s.offset:
            sink.cut(s.offset)  # part of a record whose writing was interrupted
        sink.write(data)
        sink.flush()
        self._s = s._replace(offset=s.offset + len(data), crc=zlib.crc32(data, s.crc), **changes)

    def _write_header(self) -> None:
        header = Header(profile="", library=f"rotorsim {__version__}; {LIBRARY_IDENTIFIER}")
        self._commit(self._s, MAGIC + _record(header), stage=_HEADER)

    def _open(self, record: dict[str, str], scenario_name: str, scenario_text: str) -> None:
        self._write_header()
        self._add_metadata(RUN_METADATA, record, stage=_RUN)
        s = self._s
        attachment = Attachment(
            create_time=int(datetime.datetime.now(datetime.UTC).timestamp() * 1e9),
            log_time=0,
            name=scenario_name,
            media_type=SCENARIO_MEDIA_TYPE,
            data=scenario_text.encode("utf-8"),
        )
        data = _record(attachment)
        del self._attachment_indexes[s.attachments :]
        self._attachment_indexes.append(
            AttachmentIndex(
                offset=s.offset,
                length=len(data),
                log_time=attachment.log_time,
                create_time=attachment.create_time,
                data_size=len(attachment.data),
                name=attachment.name,
                media_type=attachment.media_type,
            )
        )
        self._commit(s, data, stage=_SCENARIO, attachments=s.attachments + 1)
        # Schema and channel outside the chunks: on disk before the first message, whatever happens.
        self._commit(self._s, _record(self._schema), stage=_SCHEMA)
        self._commit(self._s, _record(self._channel), stage=_READY)

    def _add_metadata(self, name: str, values: dict[str, str], **changes) -> None:
        s = self._s
        data = _record(Metadata(name=name, metadata=values))
        del self._metadata_indexes[s.metadata :]
        self._metadata_indexes.append(MetadataIndex(offset=s.offset, length=len(data), name=name))
        self._commit(s, data, metadata=s.metadata + 1, **changes)

    def _write_chunk(self) -> None:
        """Write the chunk in progress and its message index; a no-op if it is empty."""
        s = self._s
        if not s.open_count:
            return
        data = bytes(self._buffer[: s.open_bytes])
        times = np.frombuffer(data, self._layout.record_dtype)["head"]["log_time"]
        start_time, end_time = int(times[0]), int(times[-1])
        compressed = self._compressor.compress(data)
        chunk = Chunk(
            message_start_time=start_time,
            message_end_time=end_time,
            uncompressed_size=len(data),
            uncompressed_crc=zlib.crc32(data),
            compression="zstd",
            data=compressed,
        )
        chunk_bytes = _record(chunk)
        index_bytes = _message_index(times, self._layout.record_size)
        del self._chunk_indexes[s.chunks :]
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=start_time,
                message_end_time=end_time,
                chunk_start_offset=s.offset,
                chunk_length=len(chunk_bytes),
                message_index_offsets={_CHANNEL_ID: s.offset + len(chunk_bytes)},
                message_index_length=len(index_bytes),
                compression="zstd",
                compressed_size=len(compressed),
                uncompressed_size=len(data),
            )
        )
        self._commit(
            s,
            chunk_bytes + index_bytes,
            chunks=s.chunks + 1,
            stored=s.stored + s.open_count,
            first_time=s.first_time if s.stored else start_time,
            last_time=end_time,
            open_bytes=0,
            open_count=0,
            open_first_t=math.nan,
        )

    def _tail(self, s: _State, with_summary: bool) -> bytes:
        """Data end, summary section (from ``s`` only: what is on disk) and footer, for a file at ``s``."""
        data_end = _record(DataEnd(data_section_crc=s.crc))
        summary_start = s.offset + len(data_end)
        builder = RecordBuilder()
        offsets = []
        offset_start = 0
        if with_summary:
            groups = []
            if s.stage >= _SCHEMA:
                groups.append((Opcode.SCHEMA, [self._schema]))
            if s.stage >= _READY:
                groups.append((Opcode.CHANNEL, [self._channel]))
            statistics = Statistics(
                message_count=s.stored,
                schema_count=int(s.stage >= _SCHEMA),
                channel_count=int(s.stage >= _READY),
                attachment_count=s.attachments,
                metadata_count=s.metadata,
                chunk_count=s.chunks,
                message_start_time=s.first_time,
                message_end_time=s.last_time,
                channel_message_counts={_CHANNEL_ID: s.stored} if s.stored else {},
            )
            groups += [
                (Opcode.STATISTICS, [statistics]),
                (Opcode.CHUNK_INDEX, self._chunk_indexes[: s.chunks]),
                (Opcode.ATTACHMENT_INDEX, self._attachment_indexes[: s.attachments]),
                (Opcode.METADATA_INDEX, self._metadata_indexes[: s.metadata]),
            ]
            for opcode, records in groups:
                if records:
                    start = builder.count
                    for record in records:
                        record.write(builder)
                    offsets.append(
                        SummaryOffset(group_opcode=opcode, group_start=summary_start + start, group_length=builder.count - start)
                    )
            offset_start = summary_start + builder.count
            for offset in offsets:
                offset.write(builder)
        summary = builder.end()
        footer_start = summary_start if summary else 0
        crc = zlib.crc32(summary)
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, footer_start, offset_start), crc)
        footer = _record(Footer(summary_start=footer_start, summary_offset_start=offset_start, summary_crc=crc))
        return data_end + summary + footer + MAGIC

    def _close(self, name: str, make_record, *, emergency: bool = False) -> None:
        """Write what the file's end still lacks: chunk in progress, closing record, tail.

        Resumable: every step commits, so a closing that was interrupted continues where it
        stopped. ``make_record(state)`` gives the closing record from the state on disk. With
        ``emergency`` (after a failed write) every step is tried and a failing one skipped: the
        open chunk and the closing record if they do not fit, the summary, the footer; the file
        is left at its last whole record.
        """

        def step(action, *args):
            try:
                action(*args)
            except OSError:
                if not emergency:
                    raise

        if self._s.closed:
            return
        if self._s.stage < _HEADER:  # interrupted before the first byte: still a valid (empty) MCAP file
            step(self._write_header)
        if self._s.stage >= _READY and not self._s.end_record:
            step(self._write_chunk)
            step(lambda: self._add_metadata(name, make_record(self._s), end_record=name))
        for with_summary in (True, False):
            s = self._s
            if s.stage < _HEADER:
                break  # not even the header fits: leave the file empty
            try:
                self._commit(s, self._tail(s, with_summary), closed=True)
                break
            except OSError:
                if not emergency:
                    raise
        if not self._s.closed:
            with contextlib.suppress(OSError):
                self._sink.cut(self._s.offset)
        self._sink.close()

    def _abort_record(self, reason: str):
        return lambda s: {"reason": reason, "samples": str(s.stored), "t_last": repr(self._t_of(s))}

    def _t_of(self, s: _State) -> float:
        """t of the last sample on disk."""
        return s.last_t if s.stored == s.accepted else (s.last_time / 1e9 if s.stored else math.nan)

    def _abort(self, reason: str) -> None:
        interrupted = None
        for _ in range(3):
            try:
                with safeio.deferred_signals():
                    self._close(ABORT_METADATA, self._abort_record(reason))
                break
            except OSError as failure:
                self._fail(failure, "closing")
            except BaseException as again:  # a second Ctrl-C before the signals were held: finish closing first
                interrupted = again
        self._state = "aborted"
        if interrupted is not None:
            raise interrupted

    def _fail(self, exc: OSError, doing: str):
        """Close as far as the disk allows, then raise RecordingError saying what the file keeps."""
        self._state = "broken"
        reason = f"{doing} the log failed: {exc.strerror or exc}"
        try:
            with safeio.deferred_signals():
                self._close(ABORT_METADATA, self._abort_record(reason), emergency=True)
        finally:
            self._sink.close()
        s = self._s
        accepted = f"after {s.accepted} samples" + (f" (t = {s.last_t:.6g} s)" if s.accepted else "")
        kept = f"{s.stored} samples" + (f", to t = {self._t_of(s):.6g} s" if s.stored else "")
        end = "closed without a summary" if s.closed else "ending after its last whole record (no footer)"
        raise RecordingError(
            exc.errno if exc.errno is not None else errno.EIO,
            f"{doing} the MCAP log {self._name} failed {accepted}: {exc.strerror or exc}. "
            f"The file keeps {kept}, {end}; read it with rotorsim.mcaplog.read_run",
        ) from exc
