"""Logging overhead of a real run: simulation alone vs simulation recorded to MCAP.

A 10 s run at 1 kHz samples (10,001 samples): the Table 3 rotor run up from 0 to 20000 rpm
in 10 s with unbalance and gravity, 9 modes per plane, all 8 nodes and both bearings
recorded. Both variants run in this process, alternating, --repeats times; CPU time
(process_time) medians and their ratio are printed and written to
benchmarks/mcap_overhead.json.

    python benchmarks/mcap_overhead.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rotorsim.assembly import assemble  # noqa: E402
from rotorsim.mcaplog import RunRecorder, run_metadata  # noqa: E402
from rotorsim.profiles import SpeedTable  # noqa: E402
from rotorsim.scenario import load, run_settings  # noqa: E402
from rotorsim.simulate import simulate  # noqa: E402

RPM = math.pi / 30


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    scenario = load(ROOT / "scenarios" / "runup_general_rotor.toml")
    rs = run_settings(scenario)
    system = assemble(scenario.rotor)
    profile = SpeedTable.ramp(0.0, 20000 * RPM, 2000 * RPM)
    kw = dict(sample_rate=1000.0, modes=9, loads=rs.loads, initial="sag")
    bare, logged, size = [], [], 0
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeats):
            t0 = time.process_time()
            result = simulate(system, profile, 10.0, **kw)
            bare.append(time.process_time() - t0)
            path = Path(tmp) / f"run{i}.mcap"
            t0 = time.process_time()
            with RunRecorder(
                path,
                nodes=system.user_nodes,
                bearing_nodes=tuple(b.node for b in system.bearings),
                metadata=run_metadata(scenario, rs, 9),
                scenario_name="runup_general_rotor.toml",
                scenario_text=scenario.text,
            ) as rec:
                logged_result = simulate(
                    system,
                    profile,
                    10.0,
                    sink=lambda b: rec.write_block(
                        b.t, b.speed, b.angle, b.acceleration, b.stationary, b.rotating, b.bearing_fy, b.bearing_fz
                    ),
                    **kw,
                )
                rec.finish({"status": logged_result.status, "samples": logged_result.samples})
            logged.append(time.process_time() - t0)
            size = path.stat().st_size
    out = {
        "samples": result.samples,
        "nodes": len(system.user_nodes),
        "bearings": len(system.bearings),
        "simulation_cpu_s": bare,
        "logged_cpu_s": logged,
        "simulation_median_s": statistics.median(bare),
        "logged_median_s": statistics.median(logged),
        "overhead": statistics.median(logged) / statistics.median(bare) - 1,
        "file_bytes": size,
    }
    print(json.dumps(out, indent=1))
    (ROOT / "benchmarks" / "mcap_overhead.json").write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
