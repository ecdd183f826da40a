"""FMPy drives the rotor FMU through lifecycle misuse: many instantiate/free cycles, reset and
re-initialise, zero and out-of-order steps. Prints one JSON object with what happened.

usage: fmpy_misuse.py KINEMATIC.fmu   (the rotor FMU built with the kinematic drive)
"""

import json
import resource
import sys

from fmpy_tools import MESSAGES, Slave

path = sys.argv[1]
out = {}


def rss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


# 1. Repeated instantiate / initialise / step / free: resident memory must not keep growing.
first = Slave(path, "warm")
first.init()
first.step(1e-3)
first.close()
marks = []
for cycle in range(40):
    s = Slave(path, f"cycle{cycle}")
    s.init()
    s.step(1e-3)
    s.close()
    if cycle in (9, 39):
        marks.append(rss_mb())
out["rss_after_10_cycles_mb"], out["rss_after_40_cycles_mb"] = marks

# 2. Reset and re-initialise gives the same step as a fresh instance.
s = Slave(path, "reset")
s.init(speed=300.0, acceleration=0.0)
s.step(1e-3)
before = s.get("node1.y", "node1.z")
s.fmu.reset()
s.t = 0.0
s.init(speed=300.0, acceleration=0.0)
s.step(1e-3)
after = s.get("node1.y", "node1.z")
out["reset_same"] = list(before) == list(after)
s.close()

# 3. Out-of-order and zero-length calls: each refused (an exception from FMPy) with a message.
for name, action in {
    "zero_step": lambda s: (s.init(), s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.0)),
    "exit_without_enter": lambda s: s.fmu.exitInitializationMode(),
    "step_at_wrong_time": lambda s: (s.init(), s.fmu.doStep(currentCommunicationPoint=5.0, communicationStepSize=1e-3)),
}.items():
    MESSAGES.clear()
    s = Slave(path, name)
    try:
        action(s)
        raised, status = None, 0
    except Exception as exc:
        raised, status = type(exc).__name__, getattr(exc, "status", None)
    out[name] = {"raised": raised, "status": status, "messages": [m[2] for m in MESSAGES if m[1] >= 3]}
    s.fmu.freeInstance()

# 4. After all that, a fresh instance still runs.
s = Slave(path, "after")
s.init()
for _ in range(5):
    s.step(1e-3)
out["fresh_after_misuse"] = s.get("spin_speed")[0]
s.close()
print(json.dumps(out))
