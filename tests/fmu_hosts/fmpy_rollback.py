"""FMPy drives the rotor FMU step by step: rollback, serialisation, variable steps, two instances.

usage: fmpy_rollback.py TORQUE.fmu KINEMATIC.fmu   (the rotor FMU built with each drive;
prints one JSON object of the measured differences)
"""

import json
import sys

import numpy as np
from fmpy_tools import MESSAGES, Slave

path, kinematic = sys.argv[1], sys.argv[2]
out = ["node1.y", "node4.z", "node8.y", "node2.bearing_fy", "node7.bearing_fz", "spin_speed", "spin_angle"]
report = {}

# 1. get/set state: a step repeated from a saved state gives the same outputs, bit for bit.
a = Slave(path, "a")
a.init()
for _ in range(150):  # past the first basis check (t = 0.1 s)
    a.step(1e-3)
state = a.fmu.getFMUstate()
t_saved = a.t
a.set(drive_torque=800.0, node4__force_y=250.0)
a.step(1e-3)
first = a.get(*out)
for _ in range(5):
    a.step(2e-3)
a.fmu.setFMUstate(state)  # the state holds the inputs as they were: set them again
a.t = t_saved
a.set(drive_torque=800.0, node4__force_y=250.0)
a.step(1e-3)
again = a.get(*out)
report["restore_max_abs"] = float(np.max(np.abs(np.subtract(first, again))))
report["restore_values"] = first

# 2. serialise, de-serialise into a fresh instance (same FMU): the same step again.
blob = a.fmu.serializeFMUstate(state)
report["serialized_bytes"] = len(blob)
b = Slave(path, "b")
b.init()
restored = b.fmu.deSerializeFMUstate(blob)
b.fmu.setFMUstate(restored)
b.t = t_saved
b.set(drive_torque=800.0, node4__force_y=250.0)
b.step(1e-3)
report["serialized_max_abs"] = float(np.max(np.abs(np.subtract(first, b.get(*out)))))
a.fmu.freeFMUstate(state)
b.fmu.freeFMUstate(restored)

# 3. variable communication steps: 0.5 + 1 + 2.5 ms ends where 4 steps of 1 ms end (exact at constant speed).
runs = []
for steps in ((0.5e-3, 1e-3, 2.5e-3), (1e-3,) * 4):
    s = Slave(kinematic, "k")
    s.init(speed=300.0, acceleration=0.0, node4__force_z=100.0)
    for h in steps:
        s.step(h)
    runs.append(s.get(*out))
    s.close()
report["variable_steps_max_rel"] = float(np.max(np.abs(np.subtract(*runs))) / np.max(np.abs(runs[1][:5])))

# 4. two instances with different parameters in one process, stepped alternately.
c = Slave(kinematic, "c")
d = Slave(kinematic, "d")
c.init(speed=300.0)
d.init(speed=300.0, modes=4, gravity=False, unbalance_scale=2.0)
yc, yd = [], []
for _ in range(50):
    c.step(1e-3)
    d.step(1e-3)
    yc.append(c.get(*out))
    yd.append(d.get(*out))
report["two_c"], report["two_d"] = yc[-1], yd[-1]

# The same runs with the stepper directly, in this process (rotorsim is the host's).
from rotorsim.assembly import assemble  # noqa: E402 (after the FMUs are loaded)
from rotorsim.scenario import load  # noqa: E402 (after the FMUs are loaded)
from rotorsim.simulate import Force, Loads  # noqa: E402 (after the FMUs are loaded)
from rotorsim.stepper import RotorStepper  # noqa: E402 (after the FMUs are loaded)

sc = load(f"{c.dir}/resources/scenario.toml")
system = assemble(sc.rotor)
for key, modes, gravity, scale, ys in (("c", 6, sc.gravity, 1.0, yc), ("d", 4, (0.0, 0.0), 2.0, yd)):
    st = RotorStepper(
        system, modes=modes, loads=Loads(gravity=gravity, forces=(Force(4),)), sensor_nodes=(1, 4, 8), unbalance_scale=scale
    )
    st.reset(300.0)
    ref = []
    for _ in range(50):
        st.step(1e-3, speed=300.0)
        o = st.outputs()
        ref.append([o["y"][0], o["z"][1], o["y"][2], o["bearing_fy"][0], o["bearing_fz"][1], o["speed"], o["angle"]])
    report[f"direct_{key}_max_rel"] = float(np.max(np.abs(np.subtract(ys, ref))[:, :5]) / np.max(np.abs(ref)[:, :5]))
for s in (a, b, c, d):
    s.close()
report["errors_logged"] = [m for m in MESSAGES if m[1] >= 3]
print(json.dumps(report))
