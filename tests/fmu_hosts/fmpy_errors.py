"""FMPy feeds the rotor FMU bad calls: each must fail with a logged message, the process must live on.

usage: fmpy_errors.py ROTOR.fmu   (prints one JSON object: case -> [raised?, messages])
"""

import json
import math
import sys

from fmpy_tools import MESSAGES, Slave

path = sys.argv[1]
report = {}


def case(name, setup, action):
    MESSAGES.clear()
    s = Slave(path, name)
    raised = None
    try:
        setup(s)
        action(s)
    except Exception as exc:  # FMPy raises FMICallException on a status >= error
        raised = f"{type(exc).__name__}: {exc}"
    report[name] = {"raised": raised, "messages": [m[2] for m in MESSAGES]}
    s.fmu.freeInstance()  # after a failed call the importer may still free the instance


none = lambda s: None  # noqa: E731
case("bad_drive", lambda s: s.set(drive="turbine"), lambda s: (s.fmu.enterInitializationMode(), s.fmu.exitInitializationMode()))
case("bad_modes", lambda s: s.set(modes=999), lambda s: (s.fmu.enterInitializationMode(), s.fmu.exitInitializationMode()))
case(
    "bad_scenario",
    lambda s: s.set(scenario="/nonexistent/rotor.toml"),
    lambda s: (s.fmu.enterInitializationMode(), s.fmu.exitInitializationMode()),
)
case("nan_input", lambda s: s.init(), lambda s: s.set(drive_torque=math.nan))
case("nan_force", lambda s: s.init(), lambda s: s.set(node4__force_y=math.inf))
case("negative_step", lambda s: s.init(), lambda s: s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=-1e-3))
case("step_before_init", none, lambda s: s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3))
case("wrong_time", lambda s: s.init(), lambda s: s.fmu.doStep(currentCommunicationPoint=5.0, communicationStepSize=1e-3))
case("parameter_after_init", lambda s: s.init(), lambda s: s.set(modes=2))

# The process is still usable: a fresh instance runs normally.
ok = Slave(path, "ok")
ok.init()
ok.step(1e-3)
report["after"] = ok.get("spin_speed")[0]
ok.close()
print(json.dumps(report))
