"""Building the rotor FMU: the [fmu] table, the drive chosen at build time, the modelDescription, the
DefaultExperiment, `fmpy validate`, the backend binary, and building from a wheel install.

References: the FMI 2.0 standard (modelDescription schema and rules, checked by FMPy's
validator), rotorsim.fmuspec (the one variable list of every rotor FMU), and for the
DefaultExperiment of a speed-profile scenario built with a torque drive the closed form
of a constant torque on a free spin, Ω(t) = Ω(0) + T t / Ip (no load torque: exact to
the stepper's RK4 on a constant right-hand side, so to round-off).  Builds run in
subprocesses through the CLI, as users run them.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest

from rotorsim.fmubuild import default_sensor_nodes, fmu_settings
from rotorsim.fmuspec import variables
from rotorsim.scenario import ScenarioError, load, loads
from tests.fmu_hosts.common import ROOT, SCENARIO, build, env, run_host

GENERAL = ROOT / "scenarios" / "jei_lee_general_rotor.toml"
DEMO = ROOT / "rotorsim" / "data" / "demo.toml"
RPM = math.pi / 30


@pytest.fixture(scope="module")
def fmus(shared_fmu):
    """The session's FMUs (tests/conftest.py shared_fmu): these tests read them only."""
    return {kind: shared_fmu(kind) for kind in ("torque", "kinematic", "drive")}


def _with_fmu(table: str):
    return loads(SCENARIO.read_text().split("\n[fmu]\n")[0] + "\n[fmu]\n" + table, "s.toml")


def _description(fmu: Path):
    with zipfile.ZipFile(fmu) as z:
        return ElementTree.fromstring(z.read("modelDescription.xml")), set(z.namelist())


def test_settings_from_the_fmu_table():
    s = fmu_settings(load(SCENARIO))
    assert (s.sensor_nodes, s.force_nodes, s.bearing_nodes) == ((1, 4, 8), (4,), (2, 7))
    assert (s.drive, s.modes, s.step, s.stop_time, s.load_viscous, s.drive_torque) == ("torque", 6, 1e-3, 2.5, 1.0, 1200.0)


def test_defaults_without_fmu_or_simulation_tables():
    """No [fmu]: every disk node and mid-span as sensors (documented), no forces, kinematic, full model."""
    sc = load(GENERAL)
    s = fmu_settings(sc)
    assert s.sensor_nodes == default_sensor_nodes(sc) == (1, 4, 8)
    assert (s.force_nodes, s.drive, s.modes, s.step, s.stop_time) == ((), "kinematic", 0, 1e-3, 1.0)
    assert fmu_settings(sc, "torque").drive == "torque"


def test_default_experiment_start_values_of_a_speed_ramp():
    """The demo's ramp (0 -> 5500 rpm at 1500 rpm/s): no saw-tooth (a held acceleration with a held speed).

    Kinematic: constant speed at the ramp's end speed, from its steady state.  Torque: the
    torque Ip (Ω(T) − Ω(0)) / T that reaches the same end speed at the stop time T.
    """
    from rotorsim.assembly import assemble
    from rotorsim.scenario import run_settings

    sc = load(DEMO)
    rs = run_settings(sc)
    end_speed = rs.kinematics.state(rs.duration)[0]
    assert end_speed > 0 and rs.kinematics.state(0.0)[0] == 0.0  # the demo is a ramp from rest
    kin = fmu_settings(sc)
    assert kin.drive == "kinematic"
    assert (kin.initial_speed, kin.acceleration, kin.initial) == (pytest.approx(end_speed), 0.0, "steady")
    tq = fmu_settings(sc, "torque")
    ip = assemble(sc.rotor).polar_inertia
    assert tq.stop_time == pytest.approx(rs.duration)
    assert tq.drive_torque == pytest.approx(ip * end_speed / rs.duration, rel=1e-12)
    assert (tq.initial_speed, tq.load_torque, tq.load_viscous, tq.load_quadratic) == (0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    "table, key, text",
    [
        ("sensor_nodz = [1]\n", "fmu.sensor_nodz", "unknown key"),
        ("sensor_nodes = [1, 99]\n", "fmu.sensor_nodes[2]", "does not exist"),
        ("force_nodes = [4, 4]\n", "fmu.force_nodes[2]", "listed twice"),
        ('drive = "electric"\n', "fmu.drive", "must be one of"),
        ("modes = 99\n", "fmu.modes", "0 (full model) .. 16"),
        ("step = -1.0\n", "fmu.step", "must be > 0"),
        ("step = 5.0\nstop_time = 1.0\n", "fmu.step", "longer than stop_time"),
        ('sensor_nodes = "all"\n', "fmu.sensor_nodes", "list of 1-based node numbers"),
    ],
)
def test_fmu_table_errors(table, key, text):
    with pytest.raises(ScenarioError) as err:
        fmu_settings(_with_fmu(table))
    assert err.value.key == key and text in str(err.value)


def _cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "rotorsim.fmubuild", *map(str, args)], capture_output=True, text=True, env=env(), cwd=cwd
    )


def test_cli_reports_errors_in_one_line_and_keeps_the_old_fmu(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(SCENARIO.read_text().replace("modes = 6\nstep", "modes = 99\nstep"))
    out = tmp_path / "x.fmu"
    out.write_bytes(b"previous FMU")
    run = _cli(bad, "-o", out)
    assert run.returncode == 2 and "fmu.modes" in run.stderr and len(run.stderr.strip().splitlines()) == 1
    assert out.read_bytes() == b"previous FMU"  # nothing already written is lost
    assert {p.name for p in tmp_path.iterdir()} == {"bad.toml", "x.fmu"}  # no partial file left behind
    run = _cli(SCENARIO, "--drive", "electric", "-o", out)
    assert run.returncode == 2 and "invalid choice: 'electric'" in run.stderr
    run = _cli(SCENARIO, "--drive-example", "-o", out)
    assert run.returncode == 2 and "takes no SCENARIO" in run.stderr


def test_fmpy_validate_passes(fmus):
    for fmu in fmus.values():
        run = subprocess.run(
            [sys.executable, "-c", "import sys; from fmpy.cli import main; main()", "validate", str(fmu)],
            capture_output=True,
            text=True,
            env=env(),
        )
        assert run.returncode == 0 and "No problems found" in run.stdout, run.stdout + run.stderr


def test_model_description_follows_fmuspec(fmus):
    for drive in ("torque", "kinematic"):
        root, names = _description(fmus[drive])
        assert {"resources/scenario.toml", "resources/rotorsim_fmu.json", "binaries/linux64/RotorsimRotor.so"} <= names
        assert not [n for n in names if n.startswith("binaries/") and "linux64" not in n]  # Linux x86_64 only
        with zipfile.ZipFile(fmus[drive]) as z:
            spec = json.loads(z.read("resources/rotorsim_fmu.json"))
        want = variables(spec)
        got = list(root.find("ModelVariables"))
        assert [v.get("name") for v in got] == [w.name for w in want]  # value reference = list index
        for sv, w in zip(got, want):
            assert int(sv.get("valueReference")) == want.index(w)
            assert (sv.get("causality"), sv.get("variability"), sv.get("description")) == (
                w.causality,
                w.variability,
                w.description,
            )
            element = sv.find(w.type)
            assert element is not None, w.name
            if w.unit:
                assert element.get("unit") == w.unit and element.get("displayUnit") == w.display_unit
            if w.causality != "output":
                start = element.get("start")
                if w.type == "Real":
                    assert float(start) == w.start, w.name
                elif w.type == "Boolean":
                    assert start == str(w.start).lower(), w.name
                else:
                    assert start == str(w.start), w.name
        inputs = {v.get("name") for v in got if v.get("causality") == "input"}
        forces = {"node4.force_y", "node4.force_z"}
        assert inputs == ({"drive_torque"} | forces if drive == "torque" else {"speed", "acceleration"} | forces)
        assert "drive" not in {v.get("name") for v in got}  # fixed at build time


def test_model_description_header_units_and_structure(fmus):
    root, _ = _description(fmus["torque"])
    import rotorsim

    assert root.get("version") == rotorsim.__version__ and root.get("license") == "MIT"
    assert root.get("author") and "rotorsim" in root.get("copyright")
    assert root.get("generationTool").startswith("rotorsim ")
    tags = [e.tag for e in root]
    assert tags.index("UnitDefinitions") == tags.index("CoSimulation") + 1  # FMI 2 schema order
    cosim = root.find("CoSimulation")
    assert cosim.get("modelIdentifier") == "RotorsimRotor"
    assert (cosim.get("canSerializeFMUstate"), cosim.get("needsExecutionTool")) == ("true", "false")
    exp = root.find("DefaultExperiment")
    assert (float(exp.get("stopTime")), float(exp.get("stepSize"))) == (2.5, 1e-3)
    rpm = root.find("UnitDefinitions/Unit[@name='rad/s']/DisplayUnit")
    assert rpm.get("name") == "rpm" and abs(float(rpm.get("factor")) - 30 / math.pi) < 1e-12
    index = [v.get("name") for v in root.find("ModelVariables")]
    outputs = {v.get("name") for v in root.find("ModelVariables") if v.get("causality") == "output"}
    initial = {index[int(u.get("index")) - 1] for u in root.find("ModelStructure/InitialUnknowns")}
    assert initial == outputs
    droot, _ = _description(fmus["drive"])
    assert droot.get("license") == "MIT" and droot.find("CoSimulation").get("modelIdentifier") == "RotorsimDrive"


def test_one_module_name_per_build(tmp_path, fmus):
    """FMUs of different scenarios must not share a model module name (they load side by side in one process).

    SCENARIO's build is the session's (fmus["torque"], built by the same CLI); the other is built here."""
    other = tmp_path / "other.toml"
    other.write_text(SCENARIO.read_text().replace("sensor_nodes = [1, 4, 8]", "sensor_nodes = [1, 8]"))
    names = []
    for fmu in (fmus["torque"], build(tmp_path, other, name="other.fmu")):
        with zipfile.ZipFile(fmu) as z:
            names.append(json.loads(z.read("resources/fmi2_build.json"))["module"])
    assert names[0] != names[1] and all(n.startswith("rotorsim_rotor_") for n in names)


def test_demo_default_experiments_are_runs_of_the_scenario(tmp_path):
    """`fmpy simulate` of the demo scenario's FMUs (the first second of each): constant at the
    ramp's end speed (kinematic), a run-up from rest reaching it at the stop time (torque)."""
    from rotorsim.scenario import run_settings

    rs = run_settings(load(DEMO))
    end_speed, stop = rs.kinematics.state(rs.duration)[0], rs.duration
    kin = build(tmp_path, DEMO, name="Kinematic.fmu")
    tq = build(tmp_path, DEMO, name="Torque.fmu", drive="torque")
    r = run_host("fmpy_plain.py", kin, 1.0)
    assert r["t_end"] == pytest.approx(1.0) and r["spin_speed"] == pytest.approx(end_speed, rel=1e-12)
    r = run_host("fmpy_plain.py", tq, 1.0)
    assert r["t_end"] == pytest.approx(1.0)
    # Ω(t) = T_drive t / Ip with T_drive = Ip Ω(T) / T: the closed form of a start-up without load
    assert r["spin_speed"] == pytest.approx(end_speed * 1.0 / stop, rel=1e-9)


def test_shipped_backend_binary_is_built_from_the_shipped_source():
    from rotorsim.fmu.backend import PREBUILT, embedded_sha256, main, source_sha256

    assert embedded_sha256(PREBUILT) == source_sha256()
    assert main(["--check"]) == 0


def test_backend_compiles_from_source_and_runs(tmp_path):
    """`rotorsim fmu --compile-backend`: the FMU's binary compiled now with cc (-Werror) from the shipped source."""
    from rotorsim.fmu.backend import compiler

    if compiler() is None:
        pytest.skip("needs a C compiler")
    fmu = build(tmp_path, extra=("--compile-backend",))
    with zipfile.ZipFile(fmu) as z:
        assert json.loads(z.read("resources/fmi2_build.json"))["backend"]["binary"] == "compiled at FMU build time"
    r = run_host("fmpy_plain.py", fmu, 0.01)
    assert r["samples"] == 11


README_BLOCK = re.compile(r"```python\n(# README FMPy example.*?)```", re.S)


def test_readme_fmpy_snippet_prints_what_it_says(tmp_path):
    """The README's FMPy example, run as written from the repository root: it builds its FMU and prints the number it states."""
    text = (ROOT / "README.md").read_text()
    code = README_BLOCK.search(text).group(1)
    promised = re.search(r"# prints: (.+)", code).group(1).strip()
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios")  # "run from the repository root", without writing there
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env(), cwd=tmp_path, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    assert run.stdout.strip().splitlines()[-1] == promised


@pytest.mark.slow
def test_wheel_install_builds_and_runs_fmus(tmp_path):
    """`pip wheel .`, a fresh venv, and from an empty folder: `rotorsim fmu`, `--drive-example`, `rotorsim demo`.

    First the venv has FMPy but not rotorsim: the FMU must refuse with one message naming
    the Python, what it lacks and the pip command (fmi2Error from fmi2Instantiate, exit 0).
    """
    wheels, venv, work = tmp_path / "wheels", tmp_path / "venv", tmp_path / "empty"
    work.mkdir()
    quiet = ["--quiet", "--disable-pip-version-check"]
    pip = [str(venv / "bin" / "python"), "-m", "pip", *quiet]

    def ok(cmd, **kw):
        run = subprocess.run(list(map(str, cmd)), capture_output=True, text=True, env=env(), timeout=1800, **kw)
        assert run.returncode == 0, f"{cmd}\n{run.stdout[-2000:]}\n{run.stderr[-3000:]}"
        return run

    ok([sys.executable, "-m", "pip", "wheel", *quiet, "--no-deps", "-w", wheels, ROOT])
    wheel = next(wheels.glob("rotorsim-*.whl"))
    with zipfile.ZipFile(wheel) as z:
        shipped = set(z.namelist())
    assert {
        "rotorsim/fmu/rotorsim_rotor.py",
        "rotorsim/fmu/fmi2_backend.c",
        "rotorsim/fmu/binaries/linux64/rotorsim_fmi2.so",
    } <= shipped
    ok([sys.executable, "-m", "venv", venv])
    fmu = build(tmp_path)  # built by the test's Python, run below by a Python without rotorsim
    ok([*pip, "install", "fmpy"])
    host = ROOT / "tests" / "fmu_hosts" / "fmpy_plain.py"
    code = (
        "import sys, fmpy\nmsgs = []\nlog = lambda env, name, status, cat, msg: msgs.append(msg.decode())\n"
        "try:\n    fmpy.simulate_fmu(sys.argv[1], stop_time=0.01, logger=log)\nexcept Exception as e:\n    print(e)\n"
        "print('\\n'.join(msgs))\n"
    )
    run = ok([venv / "bin" / "python", "-c", code, fmu], cwd=work)
    assert "Failed to instantiate model" in run.stdout
    assert f"this FMU runs inside the importing program's Python {sys.version.split()[0]}" in run.stdout
    assert "lacks rotorsim (the FMU was built with" in run.stdout and "-m pip install" in run.stdout
    ok([*pip, "install", wheel])
    rotorsim = venv / "bin" / "rotorsim"
    ok([rotorsim, "fmu", SCENARIO, "-o", "R.fmu"], cwd=work)
    ok([rotorsim, "fmu", "--drive-example", "-o", "D.fmu"], cwd=work)
    ok([rotorsim, "demo", "--out", "demo", "--quiet"], cwd=work)
    assert (work / "demo" / "Rotor.fmu").is_file()
    for f in (work / "R.fmu", work / "D.fmu", work / "demo" / "Rotor.fmu"):
        with zipfile.ZipFile(f) as z:
            assert json.loads(z.read("resources/fmi2_build.json"))["backend"]["binary"] == "shipped with rotorsim"
    r = json.loads(ok([venv / "bin" / "python", host, work / "R.fmu", 0.05], cwd=work).stdout.splitlines()[-1])
    assert r["samples"] == 51
    assert os.listdir(work) and not list(work.glob("*.partial"))
