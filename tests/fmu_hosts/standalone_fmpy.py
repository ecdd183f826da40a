"""FMPy (FMU2Slave) drives the standalone rotor FMU: a run, or the rollback / instances / errors checks.

usage: standalone_fmpy.py run CASE.json     -> {"time": [...], name: [...]} (t = 0 included)
       standalone_fmpy.py checks ROTOR.fmu  -> one JSON object of measured differences and messages
CASE.json: {"fmu": path, "params": {name: value}, "steps": N, "h": s, "ramp": A or null,
"outputs": [names]}; with "ramp", the speed input follows speed(t) = speed + A t with
acceleration A, set before every step.  Nothing from rotorsim is imported here.
"""

import json
import math
import sys

from fmpy_tools import MESSAGES, Slave


def run(case):
    s = Slave(case["fmu"], "run")
    s.init(**case["params"])
    names = case["outputs"]
    rows = [[0.0, *s.get(*names)]]
    h, ramp = case["h"], case.get("ramp")
    speed0 = case["params"].get("speed", 0.0)
    for k in range(case["steps"]):
        if ramp is not None:
            s.set(speed=speed0 + ramp * k * h, acceleration=ramp)
        s.step(h)
        rows.append([(k + 1) * h, *s.get(*names)])
    s.close()
    cols = list(zip(*rows))
    out = {"time": list(cols[0]), **{n: list(c) for n, c in zip(names, cols[1:])}}
    out["errors"] = [m for m in MESSAGES if m[1] >= 3]
    return out


def checks(path):
    out = ["node1.y", "node4.z", "node8.y", "node2.bearing_fy", "node7.bearing_fz", "spin_speed", "spin_angle"]
    report = {}
    # 1. get/set state: a step repeated from a saved state gives the same outputs, bit for bit (past a basis refresh).
    a = Slave(path, "a")
    a.init()
    for _ in range(150):
        a.step(1e-3)
    state = a.fmu.getFMUstate()
    t_saved = a.t
    a.set(drive_torque=800.0, node4__force_y=250.0)
    a.step(1e-3)
    first = a.get(*out)
    for _ in range(40):
        a.step(2e-3)
    a.fmu.setFMUstate(state)
    a.t = t_saved
    a.set(drive_torque=800.0, node4__force_y=250.0)
    a.step(1e-3)
    report["restore_max_abs"] = max(abs(x - y) for x, y in zip(first, a.get(*out)))
    # 2. serialised into a fresh instance.
    blob = a.fmu.serializeFMUstate(state)
    report["serialized_bytes"] = len(blob)
    b = Slave(path, "b")
    b.init()
    restored = b.fmu.deSerializeFMUstate(blob)
    b.fmu.setFMUstate(restored)
    b.t = t_saved
    b.set(drive_torque=800.0, node4__force_y=250.0)
    b.step(1e-3)
    report["serialized_max_abs"] = max(abs(x - y) for x, y in zip(first, b.get(*out)))
    a.fmu.freeFMUstate(state)
    b.fmu.freeFMUstate(restored)
    # 3. a damaged serialised state is refused
    MESSAGES.clear()
    try:
        b.fmu.deSerializeFMUstate(blob[:-8])
        report["damaged"] = None
    except Exception as exc:  # FMPy raises on fmi2Error
        report["damaged"] = str(exc)
    report["damaged_messages"] = [m[2] for m in MESSAGES]
    # 4. two instances, different parameters (modes and gravity too: the compiled model reduces itself)
    c, d = Slave(path, "c"), Slave(path, "d")
    c.init()
    d.init(modes=4, gravity=False, unbalance_scale=2.0)
    for _ in range(50):
        c.step(1e-3)
        d.step(1e-3)
    report["two"] = [c.get(*out), d.get(*out)]
    for s in (a, b, c, d):
        s.close()

    # 5. refused calls: fmi2Error with a message, the process lives on
    def case(name, setup, action):
        MESSAGES.clear()
        s = Slave(path, name)
        raised = None
        try:
            setup(s)
            action(s)
        except Exception as exc:
            raised = f"{type(exc).__name__}: {exc}"
        report[name] = {"raised": raised, "messages": [m[2] for m in MESSAGES], "statuses": [m[1] for m in MESSAGES]}
        s.fmu.freeInstance()

    init = lambda s: (s.fmu.enterInitializationMode(), s.fmu.exitInitializationMode())  # noqa: E731
    case("scenario_parameter", lambda s: s.set(scenario="other.toml"), init)
    case("bad_modes", lambda s: s.set(modes=999), init)
    case("bad_initial", lambda s: s.set(initial="spinning"), init)
    case("nan_input", lambda s: s.init(), lambda s: s.set(drive_torque=math.nan))
    case("negative_step", lambda s: s.init(), lambda s: s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=-1e-3))
    case("step_before_init", lambda s: None, lambda s: s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3))
    case("wrong_time", lambda s: s.init(), lambda s: s.fmu.doStep(currentCommunicationPoint=5.0, communicationStepSize=1e-3))
    case("parameter_after_init", lambda s: s.init(), lambda s: s.set(modes=2))
    case("set_output", lambda s: s.init(), lambda s: s.fmu.setReal([s.vr["spin_speed"]], [1.0]))
    ok = Slave(path, "ok")
    ok.init()
    ok.step(1e-3)
    report["after"] = ok.get("spin_speed")[0]
    ok.close()
    return report


if __name__ == "__main__":
    if sys.argv[1] == "run":
        with open(sys.argv[2], encoding="utf-8") as fh:
            print(json.dumps(run(json.load(fh))))
    else:
        print(json.dumps(checks(sys.argv[2])))
