"""Round trip through rotorsim.mcaplog: what RunRecorder writes, read_run returns bit for bit.

Reference: the input arrays themselves (an invariant, no tolerance). Values include ±inf,
nan, -0.0 and subnormals, compared as bit patterns, so a lossy or sign-dropping encoding
fails. Blocks of irregular sizes exercise the flush logic at block boundaries.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from rotorsim import mcaplog
from rotorsim.mcaplog.schema import Layout
from rotorsim.results import BEARING_VARIABLES, NODE_VARIABLES, VARIABLES

_spec = importlib.util.spec_from_file_location("mcap_crash_writer", Path(__file__).with_name("mcap_crash_writer.py"))
helpers = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(helpers)

NODES = (1, 4, 7)
BEARING_NODES = (1, 7)
SAMPLES = 2000
METADATA = {"rotorsim_version": "0.0-test", "scenario_sha256": "ab" * 32, "solver": "Radau rtol=1e-8"}
SCENARIO_TEXT = '# test scenario\n[rotor]\nname = "rig ü"\n'
SUMMARY = {
    "status": "ok",
    "samples": SAMPLES,
    "peaks": [{"node": 4, "amplitude_m": 1.5e-4}],
    "peak": np.float64(2.5),
}


def write(path, result, *, flush_every_s=0.5, summary=SUMMARY, seed=1):
    """Write ``result`` in blocks of random sizes (1 to 300 samples)."""
    rng = np.random.default_rng(seed)
    with mcaplog.RunRecorder(
        path,
        nodes=result.nodes,
        bearing_nodes=result.bearing_nodes,
        metadata=METADATA,
        scenario_name="test.toml",
        scenario_text=SCENARIO_TEXT,
        flush_every_s=flush_every_s,
    ) as recorder:
        start = 0
        while start < result.samples:
            stop = min(result.samples, start + int(rng.integers(1, 300)))
            recorder.write_block(*helpers.block_args(result, start, stop))
            start = stop
        recorder.finish(summary)


def arrays(result):
    out = {name: getattr(result, name) for name in VARIABLES}
    for frame in ("stationary", "rotating"):
        out.update({f"{frame}.{n}": getattr(getattr(result, frame), n) for n in NODE_VARIABLES})
    out.update({f"bearing_{n}": getattr(result, f"bearing_{n}") for n in BEARING_VARIABLES})
    return out


@pytest.fixture(scope="module")
def source():
    return helpers.random_run(SAMPLES, NODES, BEARING_NODES, seed=3)


@pytest.fixture(scope="module")
def recorded(source, tmp_path_factory):
    path = tmp_path_factory.mktemp("roundtrip") / "run.mcap"
    write(path, source)
    return path


def test_round_trip_is_exact(source, recorded):
    replayed = mcaplog.read_run(recorded)
    assert replayed.complete, replayed.problems
    assert replayed.problems == []
    result = replayed.result
    assert result.nodes == NODES and result.bearing_nodes == BEARING_NODES
    assert result.samples == SAMPLES
    for name, expected in arrays(source).items():
        got = arrays(result)[name]
        assert got.shape == expected.shape and got.dtype == expected.dtype, name
        assert got.flags.c_contiguous and got.flags.writeable, name
        np.testing.assert_array_equal(got.view(np.uint64), expected.view(np.uint64), err_msg=name)


def test_metadata_summary_and_scenario(recorded):
    replayed = mcaplog.read_run(recorded)
    assert replayed.scenario_name == "test.toml"
    assert replayed.scenario_text == SCENARIO_TEXT
    for key, value in METADATA.items():
        assert replayed.metadata[key] == value
    assert json.loads(replayed.metadata["nodes"]) == list(NODES)
    units = json.loads(replayed.metadata["units"])
    assert units["t"] == "s" and units["nodes[].gamma_rot"] == "rad" and units["bearings[].fy"] == "N"
    assert "frame R" in replayed.metadata["conventions"] and "_rot" in replayed.metadata["conventions"]
    expected = json.loads(json.dumps({**SUMMARY, "peak": 2.5}))
    assert replayed.summary == {**expected, "recorded_samples": SAMPLES}
    assert replayed.result.status == "ok"


def test_summarize(recorded):
    info = mcaplog.summarize(mcaplog.read_run(recorded))
    assert info["scenario_name"] == "test.toml"
    assert info["status"] == "ok" and info["complete"] is True and info["problems"] == []
    assert info["samples"] == SAMPLES
    assert info["t_start"] > 0 and info["t_end"] > info["t_start"]


def test_export_csv_reads_back_exactly(tmp_path):
    result = helpers.random_run(40, NODES, BEARING_NODES, seed=5)
    path = tmp_path / "run.csv"
    mcaplog.export_csv(result, path)
    lines = path.read_text().splitlines()
    assert lines[0].split(",") == mcaplog.csv_columns(NODES, BEARING_NODES)
    assert lines[0].startswith("t,speed,angle,acceleration,y_1,z_1,gamma_1,beta_1,y_4,")
    assert "y_rot_1" in lines[0] and lines[0].endswith("fy_1,fz_1,fy_7,fz_7")
    assert len(lines) == 41
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    header = lines[0].split(",")
    np.testing.assert_array_equal(table[:, header.index("t")], result.t)
    np.testing.assert_array_equal(table[:, header.index("z_rot_4")], result.rotating.z[:, 1])
    np.testing.assert_array_equal(table[:, header.index("fz_7")], result.bearing_fz[:, 1])


def test_chunks_are_flushed_every_half_second_of_simulated_time(source, tmp_path):
    """The SIGKILL guarantee rests on this: no chunk holds more than flush_every_s of samples."""
    path = tmp_path / "run.mcap"
    write(path, source, flush_every_s=0.2)
    with open(path, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    spans = [(c.message_end_time - c.message_start_time) / 1e9 for c in chunks]
    assert len(chunks) >= source.t[-1] / 0.2
    assert max(spans) <= 0.2


def test_refuses_a_message_of_another_layout(source, tmp_path):
    """A message that passes the CRC but not the layout check is an error, not data."""
    layout = Layout(NODES, BEARING_NODES)
    good = layout.encode(layout.values(*helpers.block_args(source, 0, 3)))
    bad = bytearray(good[layout.size : 2 * layout.size])
    bad[0] = 0x0A  # the tag of field t turned into a length-delimited field 1
    path = tmp_path / "foreign.mcap"
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start()
        writer.add_metadata(mcaplog.RUN_METADATA, {"nodes": json.dumps(NODES), "bearing_nodes": json.dumps(BEARING_NODES)})
        schema = writer.register_schema(mcaplog.SCHEMA_NAME, "protobuf", mcaplog.descriptor_set())
        channel = writer.register_channel(mcaplog.TOPIC, "protobuf", schema)
        writer.add_message(channel, 1, good[: layout.size], 1, 0)
        writer.add_message(channel, 2, bytes(bad), 2, 1)
        writer.finish()
    with pytest.raises(mcaplog.RunFormatError, match="message 1 .* does not have the RotorState layout.*byte 0"):
        mcaplog.read_run(path)


def test_refuses_a_message_of_another_length(source, tmp_path):
    layout = Layout(NODES, BEARING_NODES)
    good = layout.encode(layout.values(*helpers.block_args(source, 0, 1)))
    path = tmp_path / "short.mcap"
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start()
        writer.add_metadata(mcaplog.RUN_METADATA, {"nodes": json.dumps(NODES), "bearing_nodes": json.dumps(BEARING_NODES)})
        schema = writer.register_schema(mcaplog.SCHEMA_NAME, "protobuf", mcaplog.descriptor_set())
        channel = writer.register_channel(mcaplog.TOPIC, "protobuf", schema)
        writer.add_message(channel, 1, good[:-9], 1, 0)  # as if a zero field had been left out
        writer.finish()
    with pytest.raises(mcaplog.RunFormatError, match=f"is {layout.size - 9} bytes long"):
        mcaplog.read_run(path)


def test_writer_rejects_bad_input(source, tmp_path):
    with pytest.raises(ValueError, match="filled in by the recorder"):
        mcaplog.RunRecorder(
            tmp_path / "a.mcap", nodes=NODES, bearing_nodes=BEARING_NODES, metadata={"units": "SI"},
            scenario_name="a.toml", scenario_text="",
        )  # fmt: skip
    with mcaplog.RunRecorder(
        tmp_path / "b.mcap", nodes=NODES, bearing_nodes=BEARING_NODES, metadata={},
        scenario_name="b.toml", scenario_text="",
    ) as recorder:  # fmt: skip
        recorder.write_block(*helpers.block_args(source, 0, 10))
        with pytest.raises(ValueError, match="increase strictly"):
            recorder.write_block(*helpers.block_args(source, 5, 15))
        args = list(helpers.block_args(source, 10, 20))
        args[6] = args[6][:, :1]
        with pytest.raises(ValueError, match=r"bearing_fy has shape \(10, 1\), expected \(10, 2\)"):
            recorder.write_block(*args)
        recorder.finish({"status": "ok"})
    replayed = mcaplog.read_run(tmp_path / "b.mcap")
    assert replayed.complete and replayed.result.samples == 10
