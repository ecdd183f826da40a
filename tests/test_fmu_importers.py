"""The rotor FMU in two independent importers (FMPy, libcosim), on Python 3.11 and 3.13, each in its own subprocess.

References: `rotorsim simulate` of the embedded scenario (its [simulation] table: a
torque-driven run-up, reduced model, solve_ivp at rtol 1e-10) and the stepper run
directly.  The FMU adds no physics, so its outputs must equal the simulator's to the
simulator's accuracy: 1e-6 relative to each channel's range (the issue's bound).
Errors: the FMI 2.0 standard (a refused call answers fmi2Error; the instance may then be
reset, restored or freed) and the issue's list of bad inputs.  Every host runs with the
user's environment (BLAS threads not pinned) and its exit status is asserted: the
crash this guards against happened at process exit, after the results were printed.
OMSimulator is the third importer the issue names: its PyPI package downloads its
binaries while installing, which cannot work here (see docs/fmu.md).
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys

import numpy as np
import pytest

from tests.fmu_hosts.common import HOSTS, env, python313, reference, relative, run_host

CHANNELS = {
    "node1.y": lambda r: r.stationary.y[:, 0],
    "node1.z": lambda r: r.stationary.z[:, 0],
    "node4.y": lambda r: r.stationary.y[:, 1],
    "node8.z": lambda r: r.stationary.z[:, 2],
    "node2.bearing_fy": lambda r: r.bearing_fy[:, 0],
    "node7.bearing_fz": lambda r: r.bearing_fz[:, 1],
    "spin_speed": lambda r: r.speed,
}
PY313 = python313()
needs_313 = pytest.mark.skipif(
    PY313 is None, reason="no Python 3.13 with this checkout installed (set ROTORSIM_PY313; .ci/run makes one)"
)
PYTHONS = [pytest.param(sys.executable, id="py311"), pytest.param(PY313, id="py313", marks=needs_313)]


@pytest.fixture(scope="module")
def rotor_fmu(shared_fmu):
    return shared_fmu("torque")  # torque drive: the scenario's [fmu].drive; the session's build (read only)


@pytest.fixture(scope="module")
def kinematic_fmu(shared_fmu):
    return shared_fmu("kinematic")


@pytest.fixture(scope="module")
def simulated():
    return reference()


@pytest.mark.parametrize("python", PYTHONS)
def test_fmpy_default_experiment_matches_simulate(rotor_fmu, simulated, python):
    got = run_host("fmpy_default.py", rotor_fmu, python=python)
    assert got["time"][-1] == pytest.approx(2.5)  # a discarded step would end the run early, silently
    np.testing.assert_allclose(got["time"], simulated.t, atol=1e-9)
    for name, pick in CHANNELS.items():
        assert relative(got[name], pick(simulated)) < 1e-6, name


@pytest.mark.parametrize("python", PYTHONS)
def test_plain_fmpy_script_exits_cleanly(rotor_fmu, python):
    """The issue's script: all outputs, no logger, default BLAS threading; exit status 0 (run_host asserts it)."""
    got = run_host("fmpy_plain.py", rotor_fmu, 0.2, python=python)
    assert got["samples"] == 201 and got["t_end"] == pytest.approx(0.2)


@pytest.mark.slow
def test_twenty_consecutive_plain_fmpy_runs_exit_0(rotor_fmu):
    """Unpinned, 20 runs in a row: pythonfmu 0.7.0's binary crashed at exit in some of them (docs/fmu.md)."""
    codes = []
    for _ in range(20):
        run = subprocess.run(
            [sys.executable, str(HOSTS / "fmpy_plain.py"), str(rotor_fmu)],
            capture_output=True,
            text=True,
            env=env(),
            timeout=300,
        )
        codes.append(run.returncode)
    assert codes == [0] * 20, codes


def test_fmpy_rollback_variable_steps_and_two_instances(rotor_fmu, kinematic_fmu):
    r = run_host("fmpy_rollback.py", rotor_fmu, kinematic_fmu)
    assert r["restore_max_abs"] == 0.0  # getFMUstate / setFMUstate: the step is reproduced bit for bit
    assert r["serialized_max_abs"] == 0.0  # serialised into another instance
    assert r["serialized_bytes"] > 0
    assert r["variable_steps_max_rel"] < 1e-12  # exact at constant speed, whatever the step sizes
    # Two instances in one process, different parameters: each equals its own direct stepper run.
    assert r["direct_c_max_rel"] < 1e-14 and r["direct_d_max_rel"] < 1e-14
    assert relative(r["two_c"][:5], r["two_d"][:5]) > 0.1
    assert r["errors_logged"] == []


ERRORS = {
    "bad_initial": "parameter initial must be 'steady', 'sag' or 'rest', got 'hot'",
    "negative_load": "parameter load_viscous must be >= 0",
    "bad_modes": "parameter modes must be 0 (full model) .. 16",
    "scenario_missing": "cannot read the file '/nonexistent/rotor.toml'",
    "scenario_fifo": "is a FIFO",
    "scenario_dev_zero": "'/dev/zero' is a character device",
    "scenario_dev_urandom": "'/dev/urandom' is a character device",
    "scenario_symlink_to_dev_zero": "is a character device",
    "scenario_sparse_1_5_GB": "is longer than 1048576 bytes",
    "scenario_directory": "is a directory",
    "scenario_not_utf8": "is not UTF-8 text",
    "scenario_bad_toml_text": "is not valid TOML",
    "nan_input": "drive_torque must be finite",
    "inf_force": "node4.force_y must be finite",
    "negative_step": "positive finite",
    "zero_step": "positive finite",
    "step_before_init": "call exitInitializationMode first",
    "wrong_time": "restore a state first",
    "parameter_after_init": "cannot set parameter modes after initialisation",
    "exit_without_enter": "call enterInitializationMode first",
    "set_output": "spin_speed is an output: only parameters and inputs can be set",
    "unknown_vr": "value reference 100000 does not exist",
    "wrong_type": "value reference 0 is scenario, a String variable, not Real",
    "unknown_category": "unknown log category 'logNoSuchThing'",
    "foreign_state": "serialised by another FMU",
}


@pytest.mark.parametrize("python", PYTHONS)
def test_fmpy_errors_are_fmi2Error_with_one_message(rotor_fmu, tmp_path, python):
    """Each refused call: fmi2Error, one message, the same instance then takes the corrected call.

    A FIFO without writer would block exitInitializationMode and /dev/zero would be read
    until memory runs out: the host's timeout (run_host) fails the test if either happens.
    """
    r = run_host("fmpy_errors.py", rotor_fmu, tmp_path, python=python)
    for case, text in ERRORS.items():
        got = r[case]
        assert got["status"] == 3, (case, got)  # fmi2Error, not fmi2Fatal
        assert len(got["errors"]) == 1 and text in got["errors"][0], (case, got["errors"])
        if "retry" in got:
            assert got["retry"] == "ok", (case, got["retry"])  # the same instance takes the corrected call
    assert r["after"] > 0  # the importer lives on and runs a new instance


@pytest.mark.parametrize("python", PYTHONS)
def test_libcosim_matches_simulate(rotor_fmu, simulated, python):
    got = run_host("libcosim_run.py", rotor_fmu, 0.5, python=python)
    assert got["ok"]
    n = len(got["time"])
    assert n == 500 and got["time"][-1] == pytest.approx(0.499)
    for name in ("node1.y", "node4.z", "node8.y", "node2.bearing_fy", "node7.bearing_fz", "spin_speed"):
        pick = {"node4.z": lambda r: r.stationary.z[:, 1], "node8.y": lambda r: r.stationary.y[:, 2]}.get(
            name, CHANNELS.get(name)
        )
        assert relative(got[name], pick(simulated)[:n]) < 1e-6, name


def test_missing_packages_get_one_clear_message(tmp_path):
    """The loader's requirement check (fmi2_loader.py) for a package this Python lacks: which Python, what, the pip command.

    The end-to-end case (an importer's venv with FMPy but without rotorsim) is in
    tests/test_fmu_build.py::test_wheel_install_builds_and_runs_fmus.
    """
    import runpy

    from rotorsim.fmu.backend import LOADER

    loader = runpy.run_path(str(LOADER))
    info = {
        "python": {"executable": "/opt/build/bin/python", "version": "3.11.7"},
        "requires": {
            "numpy": {"version": np.__version__, "install": "numpy"},
            "rotorsim_absent_pkg": {"version": "9.9", "install": "-e /src/absent"},
        },
    }
    with pytest.raises(loader["Refusal"]) as err:
        loader["check_requirements"](info, embedded=False)
    text = str(err.value)
    assert f"({sys.executable})" in text and f"Python {sys.version.split()[0]}" in text
    assert "lacks rotorsim_absent_pkg (the FMU was built with 9.9)" in text and "numpy" not in text.split("lacks")[1]
    assert f'"{sys.executable}" -m pip install -e /src/absent' in text
    assert "/opt/build/bin/python (Python 3.11.7)" in text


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
    run = subprocess.run([sys.executable, "-c", code, str(rotor_fmu)], capture_output=True, text=True, env=env(), timeout=120)
    assert run.returncode == 0, run.stderr
