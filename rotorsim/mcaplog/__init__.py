"""MCAP logging and replay of time-domain runs.

A run is one MCAP file: a ``rotorsim.run`` metadata record (the caller's metadata plus the
units, frame conventions and recorded nodes taken from :mod:`rotorsim.results`), the scenario
file as an attachment, one ``/rotor/state`` protobuf message per sample, and, if the run
finished, a ``rotorsim.summary`` metadata record (``rotorsim.aborted`` if it was interrupted).
:class:`RunRecorder` writes it as the run goes, :func:`read_run` reads it back into a
:class:`~rotorsim.results.SimulationResult`, also when the writer was killed, the file was cut
short or a byte is damaged.

Modules
-------
:mod:`~rotorsim.mcaplog.schema`
    Names, the protobuf schema and the fixed byte layout of a message (the encoder).
:mod:`~rotorsim.mcaplog.writer`
    :class:`RunRecorder`: records committed whole, so that the file is valid for any MCAP
    reader (summary consistent with the records, or no summary) after any interrupt.
:mod:`~rotorsim.mcaplog.reader`
    :func:`read_run`: mcap's own stream reader, CRCs validated, for intact files.
:mod:`~rotorsim.mcaplog.recovery`
    The record scanner for damaged and unfinished files.
:mod:`~rotorsim.mcaplog.export`
    CSV export and the summary ``rotorsim replay`` prints.

Files
-----
zstd chunks of about 64 KiB; the chunk in progress is also written out at least every
``flush_every_s`` of simulated time, so a killed writer loses less than that (the finished
chunks are in the operating system's cache; there is no fsync, so a power failure can lose
more). Chunk, attachment, data-section and summary CRCs are on.

Measured with ``benchmarks/mcap_encode.py`` (``benchmarks/mcap_encode.json``).
"""

from .export import csv_columns, export_csv, summarize
from .reader import ReplayedRun, read_run
from .schema import (
    ABORT_METADATA,
    RUN_METADATA,
    SCHEMA_NAME,
    SUMMARY_METADATA,
    TOPIC,
    RunFormatError,
    descriptor_set,
)
from .writer import RecordingError, RunRecorder, run_metadata

__all__ = [
    "TOPIC",
    "SCHEMA_NAME",
    "RUN_METADATA",
    "SUMMARY_METADATA",
    "ABORT_METADATA",
    "RunRecorder",
    "ReplayedRun",
    "RecordingError",
    "RunFormatError",
    "read_run",
    "export_csv",
    "summarize",
    "descriptor_set",
    "csv_columns",
    "run_metadata",
]
