"""FMPy runs the rotor FMU's DefaultExperiment (no inputs set): prints the outputs as JSON.

usage: fmpy_default.py ROTOR.fmu
"""

import json
import sys

import fmpy

path = sys.argv[1]
names = ["node1.y", "node1.z", "node4.y", "node8.z", "node2.bearing_fy", "node7.bearing_fz", "spin_speed", "spin_angle"]
messages = []
result = fmpy.simulate_fmu(path, output_interval=1e-3, output=names, debug_logging=True, logger=lambda *a: messages.append(a))
print(json.dumps({"time": result["time"].tolist(), **{n: result[n].tolist() for n in names}}))
