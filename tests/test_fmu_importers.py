"""The rotor FMU in two independent importers (FMPy, libcosim), each in its own subprocess.

References: `rotorsim simulate` of the embedded scenario (its [simulation] table: a
torque-driven run-up, reduced model, solve_ivp at rtol 1e-10) and the stepper run
directly.  The FMU adds no physics, so its outputs must equal the simulator's to the
simulator's accuracy: 1e-6 relative to each channel's range (the issue's bound).
OMSimulator is the third importer the issue names: its PyPI package downloads its
binaries while installing, which cannot work here (see docs/fmu.md).
"""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from tests.fmu_hosts.common import build, reference, relative, run_host

CHANNELS = {
    "node1.y": lambda r: r.stationary.y[:, 0],
    "node1.z": lambda r: r.stationary.z[:, 0],
    "node4.y": lambda r: r.stationary.y[:, 1],
    "node8.z": lambda r: r.stationary.z[:, 2],
    "node2.bearing_fy": lambda r: r.bearing_fy[:, 0],
    "node7.bearing_fz": lambda r: r.bearing_fz[:, 1],
    "spin_speed": lambda r: r.speed,
}


@pytest.fixture(scope="module")
def rotor_fmu(tmp_path_factory):
    return build(tmp_path_factory.mktemp("fmu"))


@pytest.fixture(scope="module")
def simulated():
    return reference()


def test_fmpy_default_experiment_matches_simulate(rotor_fmu, simulated):
    got = run_host("fmpy_default.py", rotor_fmu)
    assert got["time"][-1] == pytest.approx(2.5)  # a discarded step would end the run early, silently
    np.testing.assert_allclose(got["time"], simulated.t, atol=1e-9)
    for name, pick in CHANNELS.items():
        assert relative(got[name], pick(simulated)) < 1e-6, name


def test_fmpy_rollback_variable_steps_and_two_instances(rotor_fmu):
    r = run_host("fmpy_rollback.py", rotor_fmu)
    assert r["restore_max_abs"] == 0.0  # getFMUstate / setFMUstate: the step is reproduced bit for bit
    assert r["serialized_max_abs"] == 0.0  # serialised into another instance
    assert r["serialized_bytes"] > 0
    assert r["variable_steps_max_rel"] < 1e-12  # exact at constant speed, whatever the step sizes
    # Two instances in one process, different parameters: each equals its own direct stepper run.
    assert r["direct_c_max_rel"] < 1e-14 and r["direct_d_max_rel"] < 1e-14
    assert relative(r["two_c"][:5], r["two_d"][:5]) > 0.1
    assert r["errors_logged"] == []


def test_fmpy_errors_are_reported_and_survived(rotor_fmu):
    r = run_host("fmpy_errors.py", rotor_fmu)
    expected = {
        "bad_drive": "drive must be 'kinematic' or 'torque'",
        "bad_modes": "modes must be 0 (full model) .. 16",
        "bad_scenario": "cannot read the file",
        "nan_input": "drive_torque must be finite",
        "nan_force": "node4.force_y must be finite",
        "negative_step": "positive finite",
        "step_before_init": "call exitInitializationMode first",
        "wrong_time": "restore a state first",
        "parameter_after_init": "after initialisation",
    }
    for case, text in expected.items():
        assert r[case]["raised"] and "failed with status" in r[case]["raised"], case
        assert any(text in m for m in r[case]["messages"]), (case, r[case]["messages"])
    assert r["after"] > 0  # the importer lives on and runs a new instance


def test_libcosim_matches_simulate(rotor_fmu, simulated):
    got = run_host("libcosim_run.py", rotor_fmu, 0.5)
    assert got["ok"]
    n = len(got["time"])
    assert n == 500 and got["time"][-1] == pytest.approx(0.499)
    for name in ("node1.y", "node4.z", "node8.y", "node2.bearing_fy", "node7.bearing_fz", "spin_speed"):
        pick = {"node4.z": lambda r: r.stationary.z[:, 1], "node8.y": lambda r: r.stationary.y[:, 2]}.get(
            name, CHANNELS.get(name)
        )
        assert relative(got[name], pick(simulated)[:n]) < 1e-6, name


@pytest.mark.skipif(
    importlib.util.find_spec("OMSimulator") is None,
    reason="OMSimulator is not installed: its PyPI package (3.0.0.post198, an sdist) downloads its binaries from "
    "build.openmodelica.org while building, which this machine cannot reach (docs/fmu.md)",
)
def test_omsimulator(rotor_fmu):  # pragma: no cover - runs only where OMSimulator installs
    code = (
        "import sys; from OMSimulator import OMSimulator; oms = OMSimulator(); "
        "oms.newModel('m'); oms.addSystem('m.root', oms.system_wc); oms.addSubModel('m.root.rotor', sys.argv[1]); "
        "oms.setStopTime('m', 0.1); oms.setFixedStepSize('m.root', 1e-3); oms.instantiate('m'); oms.initialize('m'); "
        "oms.simulate('m'); v, s = oms.getReal('m.root.rotor.spin_speed'); print('{\"speed\": %r}' % v)"
    )
    import subprocess
    import sys

    from tests.fmu_hosts.common import env

    run = subprocess.run([sys.executable, "-c", code, str(rotor_fmu)], capture_output=True, text=True, env=env(), timeout=120)
    assert run.returncode == 0, run.stderr
