"""Damaged and unfinished MCAP files: read_run recovers what is intact and says what was lost.

References: the data a writer produced (regenerated exactly from the sample index, or kept
from a complete file), and the chunk boundaries that the mcap project's own seeking reader
reports for the complete file. Expectations are exact: a cut keeps exactly the samples of
the chunks that end before it; a damaged chunk loses exactly its own samples.
"""

from __future__ import annotations

import errno
import importlib.util
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from rotorsim import mcaplog

_spec = importlib.util.spec_from_file_location("mcap_crash_writer", Path(__file__).with_name("mcap_crash_writer.py"))
helpers = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(helpers)

REPO = Path(__file__).resolve().parents[1]
SAMPLES = 2000


def assert_prefix(result, reference, n):
    """``result`` holds exactly the first ``n`` samples of ``reference``."""
    assert result.samples == n
    if n == 0:
        return  # without the run metadata the node count is unknown: shapes (0, 0)
    np.testing.assert_array_equal(result.t, reference.t[:n])
    np.testing.assert_array_equal(result.stationary.z, reference.stationary.z[:n])
    np.testing.assert_array_equal(result.rotating.gamma, reference.rotating.gamma[:n])
    np.testing.assert_array_equal(result.bearing_fy, reference.bearing_fy[:n])


def write_all(path, result, flush_every_s=0.1):
    with mcaplog.RunRecorder(
        path,
        nodes=result.nodes,
        bearing_nodes=result.bearing_nodes,
        metadata={"rotorsim_version": "test"},
        scenario_name="synthetic.toml",
        scenario_text=helpers.SCENARIO,
        flush_every_s=flush_every_s,
    ) as recorder:
        for start in range(0, result.samples, 50):
            recorder.write_block(*helpers.block_args(result, start, min(start + 50, result.samples)))
        recorder.finish({"status": "ok", "samples": result.samples})


@pytest.fixture(scope="module")
def source():
    return helpers.indexed_run(0, SAMPLES)


@pytest.fixture(scope="module")
def complete_file(source, tmp_path_factory):
    path = tmp_path_factory.mktemp("crash") / "complete.mcap"
    write_all(path, source)
    with open(path, "rb") as f:
        chunks = sorted(make_reader(f).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    return path, path.read_bytes(), chunks


def run_record_end(path) -> int:
    """Where the ``rotorsim.run`` record ends: a file cut before holds no rotorsim record."""
    with open(path, "rb") as f:
        (index,) = [m for m in make_reader(f).get_summary().metadata_indexes if m.name == mcaplog.RUN_METADATA]
    return index.offset + index.length


def samples_through(source, log_time_ns):
    return int(np.searchsorted(np.rint(source.t * 1e9), log_time_ns, side="right"))


def test_sigkilled_writer_loses_less_than_a_second(tmp_path):
    path = tmp_path / "killed.mcap"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
    child = subprocess.Popen(
        [sys.executable, str(Path(__file__).with_name("mcap_crash_writer.py")), str(path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    deadline = time.monotonic() + 30
    try:
        while True:
            line = child.stdout.readline()
            assert line, f"writer exited early: {child.stderr.read()}"
            if float(line.split()[1]) >= 3.0 or time.monotonic() > deadline:
                break
        child.send_signal(signal.SIGKILL)
        rest = child.stdout.read()  # what the child printed before it died
    finally:
        child.kill()
        child.wait()
    assert child.returncode == -signal.SIGKILL
    reported = [line.split() for line in (line + rest).split("\n")[:-1]]
    last_t = float(reported[-1][1])  # every write_block up to here had returned

    replayed = mcaplog.read_run(path)
    assert not replayed.complete and replayed.summary is None
    assert replayed.result.status == "failed"
    assert "the writer did not finish" in replayed.problems[0]
    assert f"{replayed.result.samples} samples recovered up to t = " in replayed.problems[0]
    n = replayed.result.samples
    assert_prefix(replayed.result, helpers.indexed_run(0, n), n)
    t_end = replayed.result.t[-1]
    assert t_end >= last_t - 1.0  # the requirement
    assert t_end >= last_t - 0.5 - 2 * helpers.DT  # what flush_every_s = 0.5 promises
    assert replayed.scenario_text == helpers.SCENARIO
    assert replayed.metadata["purpose"] == "killed mid-run"


def test_truncated_at_any_byte(source, complete_file, tmp_path):
    path, data, chunks = complete_file
    assert len(chunks) >= 15
    rng = np.random.default_rng(11)
    first = chunks[0].chunk_start_offset
    cuts = {0, 3, 8, 12, 40, first - 1, first, first + 30, len(data) - 1, len(data) - 8, len(data) - 30}
    for c in chunks[::3]:
        end = c.chunk_start_offset + c.chunk_length
        cuts |= {end - 1, end, end + 5}
    cuts |= set(rng.integers(first, len(data), 12).tolist())
    cut_file = tmp_path / "cut.mcap"
    described = run_record_end(path)
    assert described < first
    cuts |= {described - 1, described}
    for cut in sorted(cuts):
        cut_file.write_bytes(data[:cut])
        if cut < described:  # empty, magic only, header only, part of the run record: refused in one line
            with pytest.raises(mcaplog.RunFormatError, match="empty|no record|holds no rotorsim record") as refused:
                mcaplog.read_run(cut_file)
            assert "\n" not in str(refused.value)
            continue
        replayed = mcaplog.read_run(cut_file)
        whole = [c for c in chunks if c.chunk_start_offset + c.chunk_length <= cut]
        n = samples_through(source, whole[-1].message_end_time) if whole else 0
        assert_prefix(replayed.result, source, n)
        assert not replayed.complete, cut
        assert replayed.problems, cut
        if cut >= first:  # the run metadata precedes the first chunk
            assert replayed.result.nodes == source.nodes
            assert replayed.result.stationary.y.shape == (n, len(source.nodes))
        if 0 < n < SAMPLES:
            assert f"{n} samples recovered up to t = {source.t[n - 1]:.6g} s" in " ".join(replayed.problems)


@pytest.mark.parametrize(
    "where, within",
    [
        ("compressed data", lambda c: c.chunk_length // 2),
        ("zstd frame magic", lambda c: 9 + 32 + 4 + 8),
        ("last data byte", lambda c: c.chunk_length - 1),
        ("chunk CRC", lambda c: 9 + 24),
        ("chunk length", lambda c: 1),
        ("record length", lambda c: 9 + 32 + 4 + 1),
    ],
)
def test_flipped_byte_inside_a_chunk_drops_that_chunk(source, complete_file, tmp_path, where, within):
    path, data, chunks = complete_file
    k = len(chunks) // 2
    chunk = chunks[k]
    damaged = bytearray(data)
    damaged[chunk.chunk_start_offset + within(chunk)] ^= 0x10
    out = tmp_path / "flipped.mcap"
    out.write_bytes(bytes(damaged))

    replayed = mcaplog.read_run(out)
    assert not replayed.complete
    text = " ".join(replayed.problems)
    assert str(chunk.chunk_start_offset) in text
    assert "dropped" in text
    lost_from = samples_through(source, chunk.message_start_time - 1)
    lost_to = samples_through(source, chunk.message_end_time)
    assert f"samples {lost_from} to {lost_to - 1} are missing" in text
    keep = np.r_[0:lost_from, lost_to:SAMPLES]
    result = replayed.result
    assert result.samples == keep.size
    np.testing.assert_array_equal(result.t, source.t[keep])
    np.testing.assert_array_equal(result.stationary.y, source.stationary.y[keep])
    np.testing.assert_array_equal(result.bearing_fz, source.bearing_fz[keep])
    assert replayed.summary is not None  # the records after the damaged chunk were still read


def test_damaged_chunk_header_time_is_reported_and_data_kept(source, complete_file, tmp_path):
    """The start time in a chunk header is outside the chunk's CRC; the data-section CRC catches it."""
    path, data, chunks = complete_file
    chunk = chunks[3]
    damaged = bytearray(data)
    damaged[chunk.chunk_start_offset + 9 + 2] ^= 0x01
    out = tmp_path / "header.mcap"
    out.write_bytes(bytes(damaged))
    replayed = mcaplog.read_run(out)
    assert not replayed.complete
    text = " ".join(replayed.problems)
    assert "data section CRC check failed" in text and f"chunk at offset {chunk.chunk_start_offset}" in text
    assert_prefix(replayed.result, source, SAMPLES)


def test_exception_inside_the_run_keeps_every_sample(source, tmp_path):
    path = tmp_path / "exception.mcap"
    with pytest.raises(ZeroDivisionError):
        with mcaplog.RunRecorder(
            path, nodes=source.nodes, bearing_nodes=source.bearing_nodes, metadata={},
            scenario_name="s.toml", scenario_text="", flush_every_s=100.0,
        ) as recorder:  # fmt: skip
            recorder.write_block(*helpers.block_args(source, 0, 777))  # all still in the open chunk
            raise ZeroDivisionError("solver blew up")
    replayed = mcaplog.read_run(path)
    assert replayed.summary is None and not replayed.complete
    assert any("ZeroDivisionError" in p for p in replayed.problems)
    assert "ZeroDivisionError" in replayed.result.message
    assert_prefix(replayed.result, source, 777)
    assert mcaplog.summarize(replayed)["status"] == "incomplete"
    with open(path, "rb") as f:  # closed properly: the seeking reader works
        assert make_reader(f).get_summary().statistics.message_count == 777


class FullDisk:
    """A binary stream that takes ``budget`` bytes, writes them to ``path``, then fails like a full disk."""

    def __init__(self, path, budget):
        self.file = open(path, "wb")
        self.budget = budget
        self.written = 0

    def write(self, data):
        room = self.budget - self.written
        if room < len(data):
            self.file.write(bytes(data[: max(room, 0)]))
            self.written = self.budget
            raise OSError(errno.ENOSPC, "No space left on device")
        self.file.write(data)
        self.written += len(data)
        return len(data)

    def tell(self):
        return self.written

    def flush(self):
        self.file.flush()


def test_full_disk_raises_a_clear_error_and_leaves_a_readable_file(source, complete_file, tmp_path):
    _, data, chunks = complete_file
    budget = len(data) * 6 // 10
    path = tmp_path / "full.mcap"
    stream = FullDisk(path, budget)
    with pytest.raises(mcaplog.RecordingError) as caught:
        with mcaplog.RunRecorder(
            stream, nodes=source.nodes, bearing_nodes=source.bearing_nodes,
            metadata={"rotorsim_version": "test"}, scenario_name="synthetic.toml",
            scenario_text=helpers.SCENARIO, flush_every_s=0.1,
        ) as recorder:  # fmt: skip
            for start in range(0, SAMPLES, 50):
                recorder.write_block(*helpers.block_args(source, start, start + 50))
            recorder.finish({"status": "ok"})
    stream.file.close()
    error = caught.value
    assert isinstance(error, OSError) and error.errno == errno.ENOSPC
    assert "No space left on device" in str(error) and "read_run" in str(error)
    replayed = mcaplog.read_run(path)
    assert not replayed.complete
    whole = [c for c in chunks if c.chunk_start_offset + c.chunk_length <= budget]
    assert_prefix(replayed.result, source, samples_through(source, whole[-1].message_end_time))
