"""The standalone FMU (rotor compiled to C) against simulate(), the pythonfmu stepper and real importers.

References
----------
* :func:`rotorsim.simulate.simulate` with solve_ivp (DOP853) at rtol 1e-11: the reference
  integrator of the same equations.  Bound: 1e-6 of each channel's range (the issue's).
* :class:`rotorsim.stepper.RotorStepper`, the pythonfmu FMU's engine: the same propagators
  (exact at constant speed, fourth-order Magnus sub-steps while the speed changes), so the two
  agree to the tabulated transitions' interpolation error, measured below 3e-8; bound 1e-7.
* scipy's expm and eigh for the C linear algebra (to rounding: 1e-12 relative).
Each FMU run happens in a subprocess (FMPy, libcosim, the plain C host).
"""

from __future__ import annotations

import ctypes
import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from rotorsim.profiles import SpeedTable, TorqueDrive
from tests.fmu_hosts.common import HOSTS, ROOT, SCENARIO, env, reference, relative, run_host

pytestmark = pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None, reason="needs a C compiler")
OUTPUTS = ["node1.y", "node1.z", "node4.y", "node8.z", "node2.bearing_fy", "node7.bearing_fz", "spin_speed", "spin_angle"]


def build(directory: Path, *args: str, scenario: Path = SCENARIO, name: str = "Rotor.fmu") -> Path:
    """`rotorsim fmu SCENARIO --standalone ...` in a subprocess, as a user runs it."""
    out = Path(directory) / name
    run = subprocess.run(
        [sys.executable, "-m", "rotorsim.cli", "fmu", str(scenario), "--standalone", *args, "-o", str(out)],
        capture_output=True,
        text=True,
        env=env(),
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    return out


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("standalone")
    return {"torque": build(d, name="Torque.fmu"), "kinematic": build(d, "--drive", "kinematic", name="Kinematic.fmu")}


def run_case(fmu: Path, tmp: Path, params: dict, steps: int, h: float = 1e-3, ramp=None) -> dict:
    case = tmp / f"case_{abs(hash((str(fmu), json.dumps(params), steps, ramp)))}.json"
    case.write_text(json.dumps({"fmu": str(fmu), "params": params, "steps": steps, "h": h, "ramp": ramp, "outputs": OUTPUTS}))
    got = run_host("standalone_fmpy.py", "run", case, timeout=300)
    assert got["errors"] == [], got["errors"]
    return got


# (drive, FMU parameters, kinematics of simulate(), ramp of the speed input)
CASES = {
    "constant": ("kinematic", {"speed": 300.0, "acceleration": 0.0}, SpeedTable.constant(300.0), None),
    "runup": ("kinematic", {"speed": 250.0, "acceleration": 500.0}, SpeedTable((0.0, 1.0), (250.0, 750.0)), 500.0),
    "torque": (
        "torque",
        {"initial_speed": 100.0, "drive_torque": 1200.0},
        TorqueDrive(1200.0, 0.0, 1.0, 0.0, initial_speed=100.0),
        None,
    ),
}


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("modes, duration", [(6, 0.3), (0, 0.05)])
def test_outputs_equal_simulate(fmus, tmp_path, case, modes, duration):
    """Gravity on, a force in at node 4; the reduced runs cross basis checks (t = 0.1, 0.2 s).

    The run-up passes the first pair of critical speeds (2556/2558 rpm = 268 rad/s) and the
    second (3792/3802 rpm = 398 rad/s) within its 0.3 s.
    """
    from rotorsim.assembly import assemble
    from rotorsim.scenario import load
    from rotorsim.simulate import Force, Loads, SolverSettings, simulate

    drive, params, kin, ramp = CASES[case]
    steps = int(round(duration / 1e-3))
    got = run_case(
        fmus[drive], tmp_path, {**params, "modes": modes, "node4.force_y": 150.0, "node4.force_z": -80.0}, steps, ramp=ramp
    )
    sc = load(SCENARIO)
    loads = Loads(gravity=sc.gravity, forces=(Force(4, 150.0, -80.0),))
    ref = simulate(
        assemble(sc.rotor), kin, duration, modes=modes, loads=loads, solver=SolverSettings(rtol=1e-11), nodes=(1, 4, 8)
    )
    picks = {
        "node1.y": ref.stationary.y[:, 0],
        "node1.z": ref.stationary.z[:, 0],
        "node4.y": ref.stationary.y[:, 1],
        "node8.z": ref.stationary.z[:, 2],
        "node2.bearing_fy": ref.bearing_fy[:, 0],
        "node7.bearing_fz": ref.bearing_fz[:, 1],
    }
    for name, want in picks.items():
        assert relative(got[name], want) < 1e-6, name
    assert relative(got["spin_speed"], ref.speed) < 1e-12 if case != "constant" else np.all(np.array(got["spin_speed"]) == 300.0)
    assert relative(got["spin_angle"][1:], ref.angle[1:]) < 1e-12


@pytest.mark.parametrize("case", CASES)
def test_outputs_equal_the_pythonfmu_stepper(fmus, tmp_path, case):
    """Same propagators as rotorsim.stepper: they differ by the interpolation of the tabulated transitions."""
    from rotorsim.assembly import assemble
    from rotorsim.scenario import load
    from rotorsim.simulate import Force, Loads
    from rotorsim.stepper import RotorStepper

    drive, params, kin, ramp = CASES[case]
    steps = 400
    got = run_case(fmus[drive], tmp_path, {**params, "node4.force_y": 150.0}, steps, ramp=ramp)
    sc = load(SCENARIO)
    st = RotorStepper(
        assemble(sc.rotor),
        modes=6,
        loads=Loads(gravity=sc.gravity, forces=(Force(4, 150.0, 0.0),)),
        drive=drive,
        load_viscous=1.0 if drive == "torque" else 0.0,
        sensor_nodes=(1, 4, 8),
    )
    if drive == "torque":
        st.reset(params["initial_speed"], drive_torque=params["drive_torque"])
    else:
        st.reset(params["speed"], acceleration=params["acceleration"])
    rows = []
    for k in range(steps + 1):
        o = st.outputs()
        rows.append([o["y"][0], o["z"][0], o["y"][1], o["z"][2], o["bearing_fy"][0], o["bearing_fz"][1]])
        if k < steps:
            if drive == "torque":
                st.step(1e-3, drive_torque=params["drive_torque"])
            else:
                a = ramp or 0.0
                st.step(1e-3, speed=params["speed"] + a * k * 1e-3, acceleration=a)
    want = np.array(rows)
    for j, name in enumerate(OUTPUTS[:6]):
        assert relative(got[name], want[:, j]) < 1e-7, name


def test_default_experiment_equals_simulate(fmus):
    """FMPy's simulate_fmu runs the DefaultExperiment: the embedded scenario's torque-driven run-up."""
    got = run_host("fmpy_default.py", fmus["torque"], timeout=300)
    ref = reference()
    assert got["time"][-1] == pytest.approx(2.5)
    np.testing.assert_allclose(got["time"], ref.t, atol=1e-9)
    for name, pick in {
        "node1.y": ref.stationary.y[:, 0],
        "node4.y": ref.stationary.y[:, 1],
        "node8.z": ref.stationary.z[:, 2],
        "node2.bearing_fy": ref.bearing_fy[:, 0],
        "node7.bearing_fz": ref.bearing_fz[:, 1],
        "spin_speed": ref.speed,
    }.items():
        assert relative(got[name], pick) < 1e-6, name


def test_rollback_instances_and_errors(fmus):
    r = run_host("standalone_fmpy.py", "checks", fmus["torque"], timeout=300)
    assert r["restore_max_abs"] == 0.0  # the step after setFMUstate is bit-identical
    assert r["serialized_max_abs"] == 0.0 and r["serialized_bytes"] > 0
    assert r["damaged"] and any("damaged" in m or "truncated" in m or "bytes" in m for m in r["damaged_messages"])
    c, d = r["two"]
    assert relative(c[:5], d[:5]) > 0.1  # modes 4, no gravity, twice the unbalance: another motion
    expected = {
        "scenario_parameter": "cannot read another scenario",
        "bad_modes": "modes must be 0 (full model) .. 16",
        "bad_initial": "initial must be 'steady', 'sag' or 'rest'",
        "nan_input": "drive_torque must be finite",
        "negative_step": "positive finite",
        "step_before_init": "call exitInitializationMode first",
        "wrong_time": "restore a state first",
        "parameter_after_init": "after initialisation",
        "set_output": "it is an output",
    }
    for case, text in expected.items():
        assert r[case]["raised"], case
        assert 3 in r[case]["statuses"], (case, r[case])  # fmi2Error, not fmi2Fatal
        assert any(text in m for m in r[case]["messages"]), (case, r[case]["messages"])
    assert r["after"] > 0


def test_fmpy_validate(fmus):
    for fmu in fmus.values():
        run = subprocess.run([sys.executable, "-m", "fmpy.cli", "validate", str(fmu)], capture_output=True, text=True, env=env())
        assert run.returncode == 0 and "No problems found" in run.stdout, run.stdout + run.stderr


def test_plain_c_host_without_python(fmus, tmp_path):
    """tests/fmu_hosts/standalone_host.c, compiled against the FMI standard's headers (FMPy's copy):
    the same outputs as FMPy, and no libpython in the process or in the binary's dependencies."""
    import fmpy

    exe = tmp_path / "host"
    cc = subprocess.run(
        [
            "gcc",
            "-O2",
            "-Wall",
            "-Werror",
            f"-I{Path(fmpy.__file__).parent / 'c-code'}",
            "-o",
            str(exe),
            str(HOSTS / "standalone_host.c"),
            "-ldl",
            "-lm",
        ],
        capture_output=True,
        text=True,
    )
    assert cc.returncode == 0, cc.stderr
    unzipped = tmp_path / "fmu"
    with zipfile.ZipFile(fmus["torque"]) as z:
        z.extractall(unzipped)
    binary = next((unzipped / "binaries" / "linux64").glob("*.so"))
    ldd = subprocess.run(["ldd", str(binary)], capture_output=True, text=True).stdout
    assert "python" not in ldd, ldd
    clean = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    run = subprocess.run(
        [str(exe), "run", str(unzipped), "200", "1e-3", "node4.force_y=150"],
        capture_output=True,
        text=True,
        env=clean,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert "no libpython mapped" in run.stderr
    rows = np.array([[float(v) for v in line.split()] for line in run.stdout.splitlines()])
    got = run_case(fmus["torque"], tmp_path, {"node4.force_y": 150.0}, 200)
    # host columns: t, then the outputs in value-reference order (node1.y, node1.z, node4.y, node4.z, ...)
    assert relative(rows[:, 1], got["node1.y"][1:]) < 1e-15
    assert relative(rows[:, -3], got["spin_speed"][1:]) < 1e-15


def test_libcosim(fmus):
    got = run_host("libcosim_run.py", fmus["torque"], 0.5, timeout=300)
    assert got["ok"]
    ref = reference()
    n = len(got["time"])
    assert n == 500
    for name, pick in {"node1.y": ref.stationary.y[:, 0], "node4.z": ref.stationary.z[:, 1], "spin_speed": ref.speed}.items():
        assert relative(got[name], pick[:n]) < 1e-6, name


@pytest.mark.skipif(shutil.which("cmake") is None, reason="FMPy's compile path needs cmake")
def test_fmpy_compiles_the_sources(fmus, tmp_path):
    """`fmpy compile` rebuilds the binary from the FMU's sources/ (CMake, its own flags): same outputs."""
    src = tmp_path / "SourcesOnly.fmu"
    with zipfile.ZipFile(fmus["torque"]) as zin, zipfile.ZipFile(src, "w") as zout:
        for item in zin.infolist():
            if not item.filename.startswith("binaries/"):
                zout.writestr(item, zin.read(item))
    run = subprocess.run(
        [sys.executable, "-m", "fmpy.cli", "compile", str(src)], capture_output=True, text=True, env=env(), timeout=600
    )
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    with zipfile.ZipFile(src) as z:
        assert any(n.startswith("binaries/linux64/") for n in z.namelist())
    a = run_case(fmus["torque"], tmp_path, {}, 300)
    b = run_case(src, tmp_path, {}, 300)
    for name in OUTPUTS:
        assert relative(b[name], a[name]) < 1e-12, name  # other flags, other rounding; nothing more


def test_model_description_equals_the_pythonfmu_fmus(fmus, shared_fmu):
    """Variable by variable (rotorsim.fmuspec): an importer can swap one FMU for the other.

    The pythonfmu FMUs are the session's (tests/conftest.py shared_fmu: ``rotorsim fmu`` of the
    same scenario, its [fmu].drive torque, and ``--drive kinematic``)."""
    from fmpy import read_model_description

    for drive, fmu in fmus.items():
        py = shared_fmu(drive)
        a, b = read_model_description(str(fmu)), read_model_description(str(py))
        assert len(a.modelVariables) == len(b.modelVariables)
        for va, vb in zip(a.modelVariables, b.modelVariables):
            for attr in ("name", "valueReference", "type", "causality", "variability", "unit", "displayUnit", "description"):
                assert getattr(va, attr) == getattr(vb, attr), (va.name, attr)
            if va.causality != "output":
                sa, sb = va.start, vb.start
                if va.type == "Real":
                    sa, sb = float(sa), float(sb)
                assert sa == sb, (va.name, sa, sb)
        ea, eb = a.defaultExperiment, b.defaultExperiment
        assert (float(ea.startTime), float(ea.stopTime), float(ea.stepSize)) == (
            float(eb.startTime),
            float(eb.stopTime),
            float(eb.stepSize),
        )
        assert {u.name for u in a.unitDefinitions} == {u.name for u in b.unitDefinitions}


def test_build_errors(tmp_path, monkeypatch):
    from rotorsim.standalone import BuildError, build_standalone_fmu

    monkeypatch.setenv("CC", "no-such-compiler-xyz")
    with pytest.raises(BuildError, match="no-such-compiler-xyz"):
        build_standalone_fmu(SCENARIO, tmp_path / "A.fmu")
    monkeypatch.delenv("CC")
    aniso = tmp_path / "aniso.toml"
    text = SCENARIO.read_text().replace("modes = 6", "modes = 0")
    aniso.write_text(
        text.replace("k = 0.33e8      # N/m\nc = 0.18e4      # N s/m", "kyy = 0.33e8\nkzz = 0.2e8\ncyy = 0.18e4\nczz = 0.18e4", 1)
    )
    with pytest.raises(ValueError, match="anisotropic"):
        build_standalone_fmu(aniso, tmp_path / "B.fmu")
    with pytest.raises(ValueError, match="modes"):
        build_standalone_fmu(SCENARIO, tmp_path / "C.fmu", modes=99)
    import importlib.util

    if importlib.util.find_spec("ziglang") is None:
        with pytest.raises(BuildError, match="ziglang"):
            build_standalone_fmu(SCENARIO, tmp_path / "D.fmu", targets=("windows",))
    assert not list(tmp_path.glob("*.fmu"))  # nothing half-written


@pytest.fixture(scope="module")
def linalg(tmp_path_factory):
    d = tmp_path_factory.mktemp("linalg")
    lib = d / "rs_linalg.so"
    c_dir = ROOT / "rotorsim" / "standalone" / "c"
    cc = subprocess.run(
        ["gcc", "-O2", "-std=c99", "-fPIC", "-shared", "-o", str(lib), str(c_dir / "rs_linalg.c"), "-lm"],
        capture_output=True,
        text=True,
    )
    assert cc.returncode == 0, cc.stderr
    return ctypes.CDLL(str(lib))


def _ptr(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


@pytest.mark.parametrize("size, norm", [(9, 0.3), (33, 8.7), (73, 40.0)])
def test_c_expm_equals_scipy(linalg, size, norm):
    """rs_expm against scipy.linalg.expm on stable random matrices the size of the step's augmented matrices."""
    import scipy.linalg

    rng = np.random.default_rng(size)
    A = rng.standard_normal((size, size))
    A -= 1.5 * np.abs(np.linalg.eigvals(A).real).max() * np.eye(size)
    A *= norm / np.abs(A).sum(axis=0).max()
    A = np.ascontiguousarray(A)
    E = np.zeros_like(A)
    work = np.zeros(5 * size * size)
    linalg.rs_expm(size, _ptr(A), _ptr(E), _ptr(work))
    want = scipy.linalg.expm(A)
    assert np.abs(E - want).max() / np.abs(want).max() < 1e-12


def test_c_symmetric_eigen_equals_numpy(linalg):
    rng = np.random.default_rng(3)
    B = rng.standard_normal((16, 16))
    A = np.ascontiguousarray(B + B.T)
    w, V = np.zeros(16), np.zeros((16, 16))
    linalg.rs_symmetric_eigen(16, _ptr(A.copy()), _ptr(w), _ptr(V))
    want = np.linalg.eigvalsh(B + B.T)
    assert np.abs(w - want).max() < 1e-12 * np.abs(want).max()
    np.testing.assert_allclose(V.T @ V, np.eye(16), atol=1e-13)
    np.testing.assert_allclose((B + B.T) @ V, V * w, atol=1e-12 * np.abs(want).max())
