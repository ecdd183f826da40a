"""What a new user writes: FMPy simulates the FMU's default experiment with every output, no logger, then exits.

usage: fmpy_plain.py ROTOR.fmu [STOP_S]   (prints one JSON line; the test checks the exit status too)
"""

import json
import sys

import fmpy

path = sys.argv[1]
stop = float(sys.argv[2]) if len(sys.argv) > 2 else 0.2
md = fmpy.read_model_description(path)
outputs = [v.name for v in md.modelVariables if v.causality == "output"]
result = fmpy.simulate_fmu(path, stop_time=stop, output_interval=1e-3, output=outputs)
print(json.dumps({"samples": len(result), "t_end": float(result["time"][-1]), "spin_speed": float(result["spin_speed"][-1])}))
