"""A non-Python host: tests/fmu_hosts/host.c, compiled here with gcc, runs the rotor FMU through the FMI 2 C API.

Reference: FMPy's FMU2Slave on the same FMU and steps (its values must be equal: the
same Python code runs behind both).  The host makes libpython's symbols global
(pythonfmu's binary does not link libpython) and owns the interpreter: it initialises
Python before loading the FMU and finalises it before main returns.  When pythonfmu
owns it instead, it finalises Python from a static destructor during exit(), after
the extension modules' own static destructors, and numpy/scipy FMUs crash there
(docs/fmu.md, "C hosts"); that mode is exercised as an expected failure.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from tests.fmu_hosts.common import HOSTS, build, env, relative

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
LIBPYTHON = Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("INSTSONAME") or "")
STEPS = 20


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    import fmpy

    d = tmp_path_factory.mktemp("chost")
    fmu = build(d)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(d / "fmu")
    exe = d / "host"
    headers = Path(fmpy.__file__).parent / "c-code"
    cc = subprocess.run(
        ["gcc", "-O1", "-Wall", "-Werror", f"-I{headers}", "-o", str(exe), str(HOSTS / "host.c"), "-ldl"],
        capture_output=True,
        text=True,
    )
    assert cc.returncode == 0, cc.stderr
    return exe, d / "fmu", fmu


def _run(host, mode):
    exe, unzipped, _ = host
    e = env()
    e["PYTHONHOME"] = sys.base_prefix  # the embedded interpreter's stdlib; PYTHONPATH (env()) adds rotorsim
    e["PYTHONPATH"] = os.pathsep.join([e["PYTHONPATH"], *[p for p in sys.path if p.endswith("site-packages")]])
    # value references 15, 16, 21, 25: node1.y, node1.z, node2.bearing_fy, spin_speed
    args = [str(exe), str(unzipped), "RotorsimRotor", str(LIBPYTHON), str(STEPS), "1e-3", "15,16,21,25", mode]
    return subprocess.run(args, capture_output=True, text=True, env=e, timeout=120)


@pytest.mark.skipif(not LIBPYTHON.is_file(), reason="needs a shared libpython")
def test_c_host_runs_and_exits_cleanly(host):
    run = _run(host, "host")
    assert run.returncode == 0, run.stderr[-2000:]
    assert "host: done" in run.stderr
    rows = [list(map(float, line.split())) for line in run.stdout.splitlines()]
    assert len(rows) == STEPS
    got = list(zip(*rows))
    ref = subprocess.run(
        [sys.executable, "-c", _FMPY, str(host[2]), str(STEPS)], capture_output=True, text=True, env=env(), timeout=120
    )
    assert ref.returncode == 0, ref.stderr
    want = list(zip(*[list(map(float, line.split())) for line in ref.stdout.splitlines()]))
    for a, b in zip(got[1:], want[1:]):
        assert relative(a, b) < 1e-15


@pytest.mark.skipif(not LIBPYTHON.is_file(), reason="needs a shared libpython")
@pytest.mark.xfail(
    reason="pythonfmu finalises Python during exit(), after scipy's C++ static destructors (docs/fmu.md)", strict=False
)
def test_c_host_when_pythonfmu_owns_the_interpreter(host):
    run = _run(host, "fmu")
    assert "host: done" in run.stderr  # the simulation itself works
    assert run.returncode == 0  # but the process may crash in Py_Finalize at exit


_FMPY = f"""
import sys
sys.path.insert(0, {str(HOSTS)!r})
from fmpy_tools import Slave
s = Slave(sys.argv[1])
s.init()
for _ in range(int(sys.argv[2])):
    s.step(1e-3)
    print(s.t, *s.get("node1.y", "node1.z", "node2.bearing_fy", "spin_speed"))
s.close()
"""
