"""Cost of MCAP logging per sample: encoding, writing, file size and reading.

A run of 10,000 samples (10 s at 1 kHz) with 8 nodes and 2 bearings, given to
:class:`rotorsim.mcaplog.RunRecorder` in blocks of 100 samples (a solver output interval).
The data are smooth orbits of a run-up with solver-like round-off, so compression sees
what it would see in practice (float64 mantissas hardly compress).

Measured, each the median of ``--runs`` runs:

* ``encode``: the vectorised fixed-layout protobuf encoding alone;
* ``protobuf_objects``: building and serializing protobuf message objects one by one
  (the alternative rejected in the module docstring), on 1,000 samples;
* ``writer_only``: ``mcap.Writer.add_message`` with zstd on pre-encoded messages (how the
  recorder wrote until it built whole records itself, for interrupt safety);
* ``recorder``: the whole ``RunRecorder`` (open, metadata, attachment, write, flush, finish);
* ``read_run``: reading the intact file back (mcap's stream reader, CRCs on, then the decoder);
* ``read_run_unfinished``: the same file without its last 3000 bytes (no footer), which
  ``read_run`` reads with rotorsim's record scanner;
* ``independent_reader``: ``mcap.reader.make_reader`` with ``mcap_protobuf``'s decoder.

Run ``python benchmarks/mcap_encode.py``; results are printed and written to
``benchmarks/mcap_encode.json``. The machine is shared, so medians, not minima, are reported.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rotorsim import mcaplog  # noqa: E402
from rotorsim.mcaplog.schema import CHUNK_SIZE, Layout  # noqa: E402
from rotorsim.results import NODE_VARIABLES, NodeMotion  # noqa: E402

SAMPLES = 10_000
DT = 1e-3
NODES = (1, 3, 5, 7, 9, 11, 13, 15)
BEARING_NODES = (1, 15)
BLOCK = 100


def synthetic_run(samples: int = SAMPLES):
    """Arrays of a run-up from 0 to 6000 rpm with an unbalance orbit at every node."""
    rng = np.random.default_rng(7)
    t = np.arange(samples) * DT
    acceleration = np.full(samples, 2 * np.pi * 100 / 60 / (samples * DT) * 60)
    speed = acceleration * t
    angle = 0.5 * acceleration * t**2
    k = np.arange(len(NODES))
    shape = np.sin(np.pi * (k + 1) / (len(NODES) + 1))
    amplitude = 1e-4 * shape[None, :] * (1 + (speed[:, None] / 300) ** 2)
    phase = angle[:, None] + 0.3 * k[None, :]
    wobble = 1 + 1e-9 * rng.standard_normal((samples, len(NODES)))  # solver round-off

    def frame(theta):
        y = amplitude * np.cos(phase - theta) * wobble
        z = amplitude * np.sin(phase - theta) * wobble
        return NodeMotion(y, z, 1e-2 * y, 1e-2 * z)

    stationary = frame(0.0)
    rotating = frame(angle[:, None])
    fy = -1e6 * stationary.y[:, [0, -1]]
    fz = -1e6 * stationary.z[:, [0, -1]]
    return t, speed, angle, acceleration, stationary, rotating, fy, fz


def blocks(arrays, size: int = BLOCK):
    t, speed, angle, acceleration, stationary, rotating, fy, fz = arrays
    for i in range(0, t.shape[0], size):
        s = slice(i, i + size)
        yield (
            t[s],
            speed[s],
            angle[s],
            acceleration[s],
            NodeMotion(*(getattr(stationary, n)[s] for n in NODE_VARIABLES)),
            NodeMotion(*(getattr(rotating, n)[s] for n in NODE_VARIABLES)),
            fy[s],
            fz[s],
        )


def median_time(fn, runs: int) -> float:
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--output", type=Path, default=Path(__file__).with_suffix(".json"))
    args = parser.parse_args()

    arrays = synthetic_run()
    parts = list(blocks(arrays))
    layout = Layout(NODES, BEARING_NODES)
    tmp = Path(tempfile.mkdtemp())
    path = tmp / "bench.mcap"
    out: dict = {
        "samples": SAMPLES,
        "nodes": len(NODES),
        "bearings": len(BEARING_NODES),
        "block": BLOCK,
        "runs": args.runs,
        "message_bytes": layout.size,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "load_average_before": round(os.getloadavg()[0], 2),  # the machine is shared: compare ratios within one run
    }

    def encode():
        for part in parts:
            layout.encode(layout.values(*part))

    out["encode_us_per_sample"] = median_time(encode, args.runs) / SAMPLES * 1e6

    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    pool = descriptor_pool.DescriptorPool()
    for fd in descriptor_pb2.FileDescriptorSet.FromString(mcaplog.descriptor_set()).file:
        pool.Add(fd)
    state_cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(mcaplog.SCHEMA_NAME))
    t, speed, angle, acceleration, stationary, rotating, fy, fz = arrays
    n_obj = 1000

    def objects():
        for i in range(n_obj):
            msg = state_cls(t=t[i], speed=speed[i], angle=angle[i], acceleration=acceleration[i])
            for k, node in enumerate(NODES):
                fields = {n: float(getattr(stationary, n)[i, k]) for n in NODE_VARIABLES}
                fields.update({n + "_rot": float(getattr(rotating, n)[i, k]) for n in NODE_VARIABLES})
                msg.nodes.add(node=node, **fields)
            for k, node in enumerate(BEARING_NODES):
                msg.bearings.add(node=node, fy=fy[i, k], fz=fz[i, k])
            msg.SerializeToString()

    out["protobuf_objects_us_per_sample"] = median_time(objects, args.runs) / n_obj * 1e6

    from mcap.writer import CompressionType, Writer

    encoded = b"".join(layout.encode(layout.values(*part)) for part in parts)
    log_times = np.rint(t * 1e9).astype(np.int64).tolist()

    def writer_only():
        with open(path, "wb") as f:
            w = Writer(f, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD)
            w.start()
            channel = w.register_channel("/x", "protobuf", w.register_schema("x", "protobuf", b""))
            view = memoryview(encoded)
            size = layout.size
            for i, lt in enumerate(log_times):
                w.add_message(channel, lt, view[i * size : (i + 1) * size], lt, i)
                if i % 500 == 499:
                    w.flush()
            w.finish()

    out["writer_only_us_per_sample"] = median_time(writer_only, args.runs) / SAMPLES * 1e6

    def record():
        with mcaplog.RunRecorder(
            path,
            nodes=NODES,
            bearing_nodes=BEARING_NODES,
            metadata={"rotorsim_version": "bench"},
            scenario_name="bench.toml",
            scenario_text="[rotor]\n" * 50,
        ) as rec:
            for part in parts:
                rec.write_block(*part)
            rec.finish({"status": "ok", "samples": SAMPLES})

    recorder_s = median_time(record, args.runs)
    out["recorder_us_per_sample"] = recorder_s / SAMPLES * 1e6
    out["recorder_s_for_run"] = recorder_s
    out["file_bytes"] = path.stat().st_size
    out["uncompressed_message_bytes"] = SAMPLES * (layout.size + 31)

    out["read_run_s"] = median_time(lambda: mcaplog.read_run(path), args.runs)
    replayed = mcaplog.read_run(path)
    assert replayed.complete and np.array_equal(replayed.result.stationary.y, stationary.y)
    unfinished = tmp / "unfinished.mcap"
    unfinished.write_bytes(path.read_bytes()[:-3000])
    out["read_run_unfinished_s"] = median_time(lambda: mcaplog.read_run(unfinished), args.runs)
    assert not mcaplog.read_run(unfinished).complete
    unfinished.unlink()

    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    def independent():
        with open(path, "rb") as f:
            for _ in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
                pass

    out["independent_reader_s"] = median_time(independent, max(1, args.runs // 2))
    path.unlink()
    tmp.rmdir()
    out["load_average_after"] = round(os.getloadavg()[0], 2)
    out["recorder_over_writer_only"] = out["recorder_us_per_sample"] / out["writer_only_us_per_sample"]
    out["read_run_over_unfinished"] = out["read_run_s"] / out["read_run_unfinished_s"]

    for key, value in out.items():
        print(f"{key:34s} {value:.4g}" if isinstance(value, float) else f"{key:34s} {value}")
    args.output.write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
