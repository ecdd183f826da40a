"""A file written by RunRecorder, read by the mcap project's own readers (not rotorsim code).

Reference: ``mcap.reader.make_reader`` (seeking reader using the summary section) with
``mcap_protobuf.decoder.DecoderFactory`` (the official protobuf runtime), and
``mcap.stream_reader.StreamReader`` with CRC validation. Values must match the arrays given
to the recorder exactly; for non-zero values the official encoder must also produce the very
bytes rotorsim's vectorised encoder wrote.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.records import DataEnd, Footer
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory

from rotorsim import mcaplog
from rotorsim.results import BEARING_VARIABLES, NODE_VARIABLES

_spec = importlib.util.spec_from_file_location("mcap_crash_writer", Path(__file__).with_name("mcap_crash_writer.py"))
helpers = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(helpers)

SAMPLES = 1500


def record(path, result, summary=None):
    with mcaplog.RunRecorder(
        path,
        nodes=result.nodes,
        bearing_nodes=result.bearing_nodes,
        metadata={"rotorsim_version": "test"},
        scenario_name="independent.toml",
        scenario_text=helpers.SCENARIO,
        flush_every_s=0.25,
    ) as recorder:
        for start in range(0, result.samples, 100):
            recorder.write_block(*helpers.block_args(result, start, min(start + 100, result.samples)))
        recorder.finish(summary or {"status": "ok", "samples": result.samples})


@pytest.fixture(scope="module")
def source():
    # Values hashed from the sample index: all finite and non-zero, t = i·1 ms.
    result = helpers.indexed_run(1, SAMPLES + 1)
    assert np.all(result.stationary.y != 0)
    return result


@pytest.fixture(scope="module")
def path(source, tmp_path_factory):
    out = tmp_path_factory.mktemp("independent") / "run.mcap"
    record(out, source)
    return out


def decoded(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])  # a fresh decoder per file
        summary = reader.get_summary()
        header = reader.get_header()
        messages = list(reader.iter_decoded_messages(log_time_order=True))
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        attachments = list(reader.iter_attachments())
    return header, summary, messages, metadata, attachments


def test_schema_channel_and_counts(path):
    header, summary, messages, _, _ = decoded(path)
    assert header.library.startswith("rotorsim")
    (schema,) = summary.schemas.values()
    assert schema.name == "rotorsim.RotorState" and schema.encoding == "protobuf"
    (channel,) = summary.channels.values()
    assert channel.topic == "/rotor/state" and channel.message_encoding == "protobuf"
    assert channel.schema_id == schema.id
    assert summary.statistics.message_count == SAMPLES
    assert len(messages) == SAMPLES
    assert all(m[1].topic == "/rotor/state" for m in messages)


def test_times_sequence_and_values(source, path):
    _, _, messages, _, _ = decoded(path)
    log_time = np.array([m[2].log_time for m in messages])
    assert np.all(np.diff(log_time) > 0)
    assert [m[2].publish_time for m in messages] == log_time.tolist()
    assert [m[2].sequence for m in messages] == list(range(SAMPLES))
    np.testing.assert_array_equal(log_time, [round(t * 1e9) for t in source.t])
    states = [m[3] for m in messages]
    np.testing.assert_array_equal([s.t for s in states], source.t)
    np.testing.assert_array_equal([s.speed for s in states], source.speed)
    np.testing.assert_array_equal([s.angle for s in states], source.angle)
    np.testing.assert_array_equal([s.acceleration for s in states], source.acceleration)
    for k, node in enumerate(source.nodes):
        assert {s.nodes[k].node for s in states} == {node}
        for name in NODE_VARIABLES:
            np.testing.assert_array_equal([getattr(s.nodes[k], name) for s in states], getattr(source.stationary, name)[:, k])
            np.testing.assert_array_equal(
                [getattr(s.nodes[k], name + "_rot") for s in states], getattr(source.rotating, name)[:, k]
            )
    for k, node in enumerate(source.bearing_nodes):
        assert {s.bearings[k].node for s in states} == {node}
        for name in BEARING_VARIABLES:
            np.testing.assert_array_equal(
                [getattr(s.bearings[k], name) for s in states], getattr(source, "bearing_" + name)[:, k]
            )


def test_official_encoder_writes_the_same_bytes(path):
    """With every value non-zero, protobuf's own serialization is the fixed layout."""
    _, _, messages, _, _ = decoded(path)
    for _, _, message, state in messages[::97]:
        assert state.SerializeToString() == message.data


def test_metadata_and_attachment(path):
    _, _, _, metadata, attachments = decoded(path)
    assert set(metadata) == {"rotorsim.run", "rotorsim.summary"}
    assert metadata["rotorsim.run"]["rotorsim_version"] == "test"
    assert metadata["rotorsim.run"]["topic"] == "/rotor/state"
    assert metadata["rotorsim.summary"]["status"] == '"ok"'
    (attachment,) = attachments
    assert attachment.name == "independent.toml" and attachment.media_type == "application/toml"
    assert attachment.data.decode() == helpers.SCENARIO


def test_stream_reader_validates_every_crc(path):
    with open(path, "rb") as f:
        records = list(StreamReader(f, validate_crcs=True).records)
    assert isinstance(records[-1], Footer)
    data_end = next(r for r in records if isinstance(r, DataEnd))
    assert data_end.data_section_crc != 0  # the data-section CRC is on, and it matched


def test_wide_node_numbers_decode(tmp_path):
    """Node numbers of several varint bytes are padded to one width; protobuf still reads them."""
    nodes, bearings = (3, 200, 70000), (1, 70000)
    source = helpers.indexed_run(0, 50, nodes=nodes, bearing_nodes=bearings)
    out = tmp_path / "wide.mcap"
    record(out, source)
    _, _, messages, _, _ = decoded(out)
    assert [n.node for n in messages[7][3].nodes] == list(nodes)
    assert [b.node for b in messages[7][3].bearings] == list(bearings)
    assert messages[7][3].nodes[2].beta_rot == source.rotating.beta[7, 2]
    replayed = mcaplog.read_run(out)
    assert replayed.complete and replayed.result.nodes == nodes
    np.testing.assert_array_equal(replayed.result.rotating.beta, source.rotating.beta)


def test_foxglove_layout_paths_exist_in_the_schema():
    """Every message path of scenarios/foxglove-layout.json names a field of rotorsim.RotorState."""
    import json
    import re

    from google.protobuf import descriptor_pb2, descriptor_pool

    pool = descriptor_pool.DescriptorPool()
    for fd in descriptor_pb2.FileDescriptorSet.FromString(mcaplog.descriptor_set()).file:
        pool.Add(fd)
    state = pool.FindMessageTypeByName(mcaplog.SCHEMA_NAME)
    layout = json.loads((Path(__file__).resolve().parents[1] / "scenarios" / "foxglove-layout.json").read_text())
    paths = [p["value"] for c in layout["configById"].values() for p in c.get("paths", [])]
    paths += [c["xAxisPath"]["value"] for c in layout["configById"].values() if "xAxisPath" in c]
    ours = [p for p in paths if p.startswith(mcaplog.TOPIC + ".")]
    assert len(ours) >= 7
    for path in ours:
        message = state
        for part in path[len(mcaplog.TOPIC) + 1 :].split("."):
            name = re.fullmatch(r"(\w+)(\[\d+\])?", part).group(1)
            assert name in message.fields_by_name, path
            message = message.fields_by_name[name].message_type or message
    script = layout["userNodes"]["rotorsim-speed-rpm"]["sourceCode"]
    assert '"/rotor/state"' in script and "event.message.speed" in script and "speed" in state.fields_by_name
    assert any(p == "/studio_script/speed_rpm.speed_rpm" for p in paths)


def test_message_indexes_point_at_their_messages(path):
    """The recorder writes message indexes itself (vectorised): mcap's reader parses them, and each
    entry names the offset of a message record with that log time in its chunk."""
    import struct

    from mcap.opcode import Opcode
    from mcap.records import Chunk, MessageIndex
    from mcap.stream_reader import breakup_chunk, get_chunk_data_stream

    with open(path, "rb") as f:
        records = list(StreamReader(f, validate_crcs=True, emit_chunks=True).records)
    chunks = [r for r in records if isinstance(r, Chunk)]
    indexes = [r for r in records if isinstance(r, MessageIndex)]
    assert len(chunks) == len(indexes) > 1
    total = 0
    for chunk, index in zip(chunks, indexes):
        stream, size = get_chunk_data_stream(chunk, validate_crc=True)
        data = stream.read(size)
        messages = breakup_chunk(chunk, validate_crc=True)
        assert [lt for lt, _ in index.records] == [m.log_time for m in messages]
        for log_time, offset in index.records:
            opcode, _, channel, _, at = struct.unpack_from("<BQHIQ", data, offset)
            assert (opcode, channel, at) == (Opcode.MESSAGE, index.channel_id, log_time)
        total += len(index.records)
    assert total == SAMPLES
