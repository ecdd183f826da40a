"""The standalone FMU where it is meant to run: under valgrind, and from a venv without rotorsim (slow).

* valgrind (memcheck) on the plain C host over 1000 instantiate / step / free cycles: no
  error and nothing lost; the host's peak resident memory after 1000 cycles equals that after
  50 (within 1 MiB): nothing grows from one instance to the next.
* A fresh venv with FMPy only (pip install fmpy): the newcomer's path of the README,
  `rotorsim fmu scenarios/runup_general_rotor.toml --standalone -o R.fmu` run with FMPy's
  simulate_fmu on a speed ramp; reference `rotorsim simulate` of the same scenario (6 modes
  per plane as its [fmu] table, rtol 1e-10), bound 1e-6 of each channel's range.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from tests.fmu_hosts.common import HOSTS, ROOT, env, relative

pytestmark = [pytest.mark.slow, pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")]
RUNUP = ROOT / "scenarios" / "runup_general_rotor.toml"


def _build(tmp: Path, scenario: Path, name: str, *extra: str) -> Path:
    out = tmp / name
    run = subprocess.run(
        [sys.executable, "-m", "rotorsim.cli", "fmu", str(scenario), "--standalone", *extra, "-o", str(out)],
        capture_output=True,
        text=True,
        env=env(),
        timeout=3600,  # a first cross-compile builds zig's C library
    )
    assert run.returncode == 0, run.stderr
    return out


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="needs valgrind")
def test_valgrind_1000_cycles_clean_and_flat(tmp_path):
    import fmpy

    fmu = _build(tmp_path, ROOT / "fmu" / "scenarios" / "general_rotor_runup.toml", "Rotor.fmu")
    unz = tmp_path / "fmu"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unz)
    exe = tmp_path / "host"
    cc = subprocess.run(
        [
            "gcc",
            "-O1",
            "-g",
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
    args = [str(exe), "cycles", str(unz)]
    peak = {}
    for cycles in (50, 1000):
        run = subprocess.run([*args, str(cycles), "3"], capture_output=True, text=True, timeout=600)
        assert run.returncode == 0, run.stderr
        peak[cycles] = int(run.stdout.split()[-1])
    assert peak[1000] - peak[50] < 1024, peak  # kB
    vg = subprocess.run(
        ["valgrind", "--error-exitcode=9", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect", *args, "1000", "3"],
        capture_output=True,
        text=True,
        timeout=3000,
    )
    assert vg.returncode == 0, vg.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in vg.stderr
    assert "definitely lost: 0 bytes" in vg.stderr or "All heap blocks were freed" in vg.stderr


def test_fresh_venv_without_rotorsim_runs_the_newcomer_fmu(tmp_path):
    from rotorsim.simulate import SolverSettings
    from tests.fmu_hosts.common import reference

    fmu = _build(tmp_path, RUNUP, "R.fmu")
    venv = tmp_path / "fresh"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    py = venv / "bin" / "python"
    pip = subprocess.run([str(py), "-m", "pip", "install", "-q", "fmpy"], capture_output=True, text=True, timeout=1200)
    assert pip.returncode == 0, pip.stderr[-2000:]
    code = (
        "import json, sys, importlib.util\n"
        "import numpy as np\n"
        "from fmpy import simulate_fmu\n"
        "assert importlib.util.find_spec('rotorsim') is None\n"
        "rpm = np.pi / 30\n"
        "ramp = np.array([(0.0, 0.0, 10000 * rpm), (2.0, 20000 * rpm, 10000 * rpm)],\n"
        "                dtype=[('time', float), ('speed', float), ('acceleration', float)])\n"
        "r = simulate_fmu(sys.argv[1], stop_time=0.35, output_interval=5e-4, input=ramp,\n"
        "                 start_values={'initial': 'sag'})\n"
        "print(json.dumps({n: r[n].tolist() for n in r.dtype.names}))\n"
    )
    clean = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    # -I and another folder: not even the source tree in the working directory is importable
    run = subprocess.run(
        [str(py), "-I", "-c", code, str(fmu)], capture_output=True, text=True, env=clean, cwd=tmp_path, timeout=600
    )
    assert run.returncode == 0, run.stderr[-3000:]
    got = json.loads(run.stdout.strip().splitlines()[-1])
    # The FMU's default experiment starts from the steady state at its start values (rotorsim.fmuspec);
    # the scenario's run starts from the sag at rest, so the host asks for it (initial = "sag").
    # 0.35 s, not 0.3: a run of simulate() that ends on a basis check (every 0.1 s) records its last
    # sample before the refresh that the step-by-step engines make after the step that reaches it
    ref = reference(RUNUP, duration=0.35, modes=6, solver=SolverSettings(rtol=1e-10))
    assert len(got["time"]) == len(ref.t)
    for name, want in {
        "node1.y": ref.stationary.y[:, 0],
        "node1.z": ref.stationary.z[:, 0],
        "node4.y": ref.stationary.y[:, 1],
        "node8.z": ref.stationary.z[:, 2],
        "node2.bearing_fy": ref.bearing_fy[:, 0],
        "node7.bearing_fz": ref.bearing_fz[:, 1],
    }.items():
        assert relative(np.array(got[name]), want) < 1e-6, name


def _pe_exports(path: Path) -> list[str]:
    """Names in the export table of a PE (Windows) DLL."""
    import struct

    d = path.read_bytes()
    pe = struct.unpack_from("<I", d, 0x3C)[0]
    nsec, opt = struct.unpack_from("<H", d, pe + 6)[0], struct.unpack_from("<H", d, pe + 20)[0]
    exp_rva = struct.unpack_from("<I", d, pe + 24 + 112)[0]
    secs = [struct.unpack_from("<8sIIII", d, pe + 24 + opt + 40 * i) for i in range(nsec)]

    def off(rva):
        return next(rva - va + raw for _, vsize, va, rsize, raw in secs if va <= rva < va + max(vsize, rsize))

    n_names, names_rva = struct.unpack_from("<I", d, off(exp_rva) + 24)[0], struct.unpack_from("<I", d, off(exp_rva) + 32)[0]
    return [d[off(struct.unpack_from("<I", d, off(names_rva) + 4 * i)[0]) :].split(b"\0")[0].decode() for i in range(n_names)]


@pytest.mark.skipif(__import__("importlib").util.find_spec("ziglang") is None, reason="cross-compiling needs the ziglang package")
def test_cross_compiled_windows_binary_exports_fmi2(tmp_path):
    """--target windows: a PE32+ DLL in binaries/win64 exporting the FMI 2 functions (built, not run: no Windows here).
    zig builds its C library on first use, which takes minutes."""
    fmu = _build(tmp_path, ROOT / "fmu" / "scenarios" / "general_rotor_runup.toml", "Cross.fmu", "--target", "windows")
    with zipfile.ZipFile(fmu) as z:
        z.extract("binaries/win64/RotorsimStandalone.dll", tmp_path)
    dll = tmp_path / "binaries" / "win64" / "RotorsimStandalone.dll"
    assert dll.read_bytes()[:2] == b"MZ"
    names = set(_pe_exports(dll))
    for f in ("fmi2Instantiate", "fmi2DoStep", "fmi2GetFMUstate", "fmi2SerializeFMUstate", "fmi2FreeInstance"):
        assert f in names
