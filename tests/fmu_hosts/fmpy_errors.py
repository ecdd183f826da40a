"""FMPy feeds the rotor FMU bad calls: each must answer fmi2Error with one logged message, and the
instance (where FMI allows) and the process must live on.

usage: fmpy_errors.py ROTOR.fmu WORKDIR   (a torque-drive FMU; prints one JSON object: case -> result)

Every case records the FMI status of the refused call, the error messages logged for it,
and whether the same instance then accepts a corrected call.
"""

import json
import math
import os
import sys

from fmpy.fmi1 import FMICallException
from fmpy_tools import MESSAGES, Slave

path, work = sys.argv[1], sys.argv[2]
report = {}


def case(name, setup, action, retry=None):
    """Run ``action`` on a fresh instance after ``setup``; ``retry`` is the corrected call on the same instance."""
    s = Slave(path, name)
    setup(s)
    MESSAGES.clear()
    status, raised = 0, None
    try:
        action(s)
    except FMICallException as exc:
        status, raised = exc.status, str(exc)
    out = {
        "status": status,
        "raised": raised,
        "errors": [m[2] for m in MESSAGES if m[1] >= 3],
    }
    if retry is not None:
        try:
            retry(s)
            out["retry"] = "ok"
        except FMICallException as exc:
            out["retry"] = str(exc)
    report[name] = out
    s.fmu.freeInstance()  # after a refused call the importer may free the instance


def init(s):
    s.fmu.enterInitializationMode()
    s.fmu.exitInitializationMode()


def exit_init(s):
    s.fmu.exitInitializationMode()


def enter(s):
    s.fmu.enterInitializationMode()


def step(s):
    s.step(1e-3)


none = lambda s: None  # noqa: E731

# Files the scenario parameter must refuse quickly: a FIFO without writer (would block),
# devices (endless), a 1.5 GB sparse file (too big), a directory, not UTF-8.
fifo = os.path.join(work, "fifo.toml")
os.mkfifo(fifo)
sparse = os.path.join(work, "sparse.toml")
with open(sparse, "wb") as fh:
    fh.truncate(1_500_000_000)
binary = os.path.join(work, "binary.toml")
with open(binary, "wb") as fh:
    fh.write(b"\xff\xfe title = 1\n")
link = os.path.join(work, "zero.toml")
os.symlink("/dev/zero", link)

# Parameters refused when set, and at initialisation (the instance then takes a good value).
case("bad_initial", none, lambda s: s.set(initial="hot"), retry=lambda s: (s.set(initial="sag"), init(s), step(s)))
case("negative_load", none, lambda s: s.set(load_viscous=-1.0), retry=lambda s: (s.set(load_viscous=2.0), init(s)))
case("bad_modes", lambda s: (s.set(modes=999), enter(s)), exit_init, retry=lambda s: (s.set(modes=4), exit_init(s), step(s)))
for label, bad in (
    ("missing", "/nonexistent/rotor.toml"),
    ("fifo", fifo),
    ("dev_zero", "/dev/zero"),
    ("dev_urandom", "/dev/urandom"),
    ("symlink_to_dev_zero", link),
    ("sparse_1_5_GB", sparse),
    ("directory", work),
    ("not_utf8", binary),
    ("bad_toml_text", "title = \n[[elements]\n"),
):
    case(
        f"scenario_{label}",
        lambda s, bad=bad: (s.set(scenario=bad), enter(s)),
        exit_init,
        retry=lambda s: (s.set(scenario=""), exit_init(s), step(s)),
    )
# Inputs, steps and the calling sequence.
case("nan_input", init, lambda s: s.set(drive_torque=math.nan), retry=lambda s: (s.set(drive_torque=10.0), step(s)))
case("inf_force", init, lambda s: s.set(node4__force_y=math.inf), retry=step)
case("negative_step", init, lambda s: s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=-1e-3), retry=step)
case("zero_step", init, lambda s: s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.0), retry=step)
case("step_before_init", none, lambda s: s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3))
case("wrong_time", init, lambda s: s.fmu.doStep(currentCommunicationPoint=5.0, communicationStepSize=1e-3), retry=step)
case("parameter_after_init", init, lambda s: s.set(modes=2), retry=step)
case("exit_without_enter", none, exit_init, retry=init)
case("set_output", init, lambda s: s.fmu.setReal([s.vr["spin_speed"]], [1.0]), retry=step)
case("unknown_vr", init, lambda s: s.fmu.getReal([100000]), retry=step)
case("wrong_type", init, lambda s: s.fmu.getReal([s.vr["scenario"]]), retry=step)
case("unknown_category", none, lambda s: s.fmu.setDebugLogging(True, ["logNoSuchThing"]), retry=init)
case("foreign_state", init, lambda s: s.fmu.deSerializeFMUstate(b"rotorsim-fmu-state 1 Other 123\n{}"), retry=step)

# The process is still usable: a fresh instance runs normally.
ok = Slave(path, "ok")
ok.init()
ok.step(1e-3)
report["after"] = ok.get("spin_speed")[0]
ok.close()
print(json.dumps(report))
