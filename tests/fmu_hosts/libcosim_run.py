"""libcosim (libcosimpy) runs the rotor FMU alone: its default (torque-driven) run-up, 1 ms steps.

usage: libcosim_run.py ROTOR.fmu STOP_S   (prints the sampled outputs as JSON)
Times and steps are integer nanoseconds in libcosim (a step of 1e-3 would truncate to 0).
"""

import json
import sys

from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

path, stop = sys.argv[1], float(sys.argv[2])
log_output_level(CosimLogLevel.WARNING)
step_ns = 1_000_000
count = int(round(stop * 1e9 / step_ns))
execution = CosimExecution.from_step_size(step_size=step_ns)
index = execution.add_local_slave(CosimLocalSlave(fmu_path=path, instance_name="rotor"))
refs = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
names = ["node1.y", "node4.z", "node8.y", "node2.bearing_fy", "node7.bearing_fz", "spin_speed"]
observer = CosimObserver.create_time_series(buffer_size=count + 10)
execution.add_observer(observer)
for n in names:
    observer.start_time_series(index, refs[n], CosimVariableType.REAL)
ok = execution.simulate_until(target_time=count * step_ns)
out = {"ok": ok}
for n in names:
    times, steps, values = observer.time_series_real_samples(index, refs[n], from_step=0, sample_count=count + 5)
    out[n] = list(values)
    out["time"] = [t * 1e-9 for t in times]
print(json.dumps(out))
