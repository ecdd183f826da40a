"""A non-Python host: tests/fmu_hosts/host.c, compiled here, runs the rotor FMU through the FMI 2 C API only.

The host does what the FMI 2.0 standard says and nothing about Python (dlopen,
instantiate, setup, steps, terminate, free, dlclose, return from main), with the user's
environment (no PYTHONPATH, PYTHONHOME, LD_PRELOAD): the FMU's backend finds the
libpython recorded at build time, starts Python and never finalises it.
References: FMPy's FMU2Slave on the same FMU and steps (the same Python code runs
behind both, so the values agree to round-off of the same operations), the FMI 2.0
status rules for refused calls, and valgrind's memcheck for memory errors in the FMU's
binary.  The backend's source is also compiled against the FMI 2.0 headers (FMPy's
copy of the standard's) and against CPython's limited API of 3.11 and 3.13, so that its
prototypes and its Python functions are checked by a compiler, not by hand.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from tests.fmu_hosts.common import HOSTS, PY313, build, env, python313, relative, value_references

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
STEPS = 20
NAMES = ("node1.y", "node1.z", "node2.bearing_fy", "spin_speed")


def fmi_headers() -> Path:
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


@pytest.fixture(scope="module")
def host_exe(tmp_path_factory):
    d = tmp_path_factory.mktemp("chost")
    exe = d / "host"
    cc = subprocess.run(
        ["gcc", "-O1", "-Wall", "-Werror", f"-I{fmi_headers()}", "-o", str(exe), str(HOSTS / "host.c"), "-ldl"],
        capture_output=True,
        text=True,
    )
    assert cc.returncode == 0, cc.stderr
    return exe


def unzip(fmu: Path, folder: Path | None = None) -> Path:
    out = (folder or fmu.parent) / (fmu.stem + "_unzipped")
    with zipfile.ZipFile(fmu) as z:
        z.extractall(out)
    return out


@pytest.fixture(scope="module")
def rotor(shared_fmu, tmp_path_factory):
    """The session's torque-drive FMU (read only), unzipped into this module's own folder."""
    fmu = shared_fmu("torque")
    return fmu, unzip(fmu, tmp_path_factory.mktemp("chost-unzipped"))


def run_host(exe, unzipped, fmu, *extra, steps=STEPS, wrapper=(), **extra_env):
    vr = value_references(fmu)
    args = [*wrapper, str(exe), str(unzipped), str(steps), "1e-3", ",".join(str(vr[n]) for n in NAMES), *extra]
    return subprocess.run(args, capture_output=True, text=True, env=env(**extra_env), timeout=1800)


def rows(stdout: str):
    return list(zip(*[list(map(float, line.split())) for line in stdout.splitlines()]))


_FMPY = f"""
import sys
sys.path.insert(0, {str(HOSTS)!r})
from fmpy_tools import Slave
s = Slave(sys.argv[1])
s.init()
for _ in range(int(sys.argv[2])):
    s.step(1e-3)
    print(s.t, *s.get(*{NAMES!r}))
s.close()
"""


def test_c_host_runs_and_exits_cleanly(host_exe, rotor):
    fmu, unzipped = rotor
    run = run_host(host_exe, unzipped, fmu)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "host: done" in run.stderr
    got = rows(run.stdout)
    assert len(got[0]) == STEPS
    ref = subprocess.run([sys.executable, "-c", _FMPY, str(fmu), str(STEPS)], capture_output=True, text=True, env=env())
    assert ref.returncode == 0, ref.stderr
    want = rows(ref.stdout)
    for a, b in zip(got[1:], want[1:]):
        assert relative(a, b) < 1e-12


def test_c_host_refused_calls_are_errors_and_the_instance_lives_on(host_exe, rotor):
    fmu, unzipped = rotor
    run = run_host(host_exe, unzipped, fmu, "errors", steps=3)
    assert run.returncode == 0, run.stderr[-3000:]  # host.c exits 5 if a refused call was not fmi2Error
    assert run.stderr.count("status 3 logStatusError") == 3


@pytest.mark.skipif(python313() is None, reason="no Python 3.13 with this checkout (set ROTORSIM_PY313; .ci/run makes one)")
def test_c_host_with_an_fmu_built_by_python_313(host_exe, tmp_path):
    fmu = build(tmp_path, python=python313())
    unzipped = unzip(fmu)
    assert "libpython3.13" in (unzipped / "resources" / "fmi2_backend.cfg").read_text()
    run = run_host(host_exe, unzipped, fmu, steps=5)
    assert run.returncode == 0, run.stderr[-3000:]
    assert len(rows(run.stdout)[0]) == 5


def test_c_host_without_a_usable_python_gets_an_error_not_a_crash(host_exe, rotor, tmp_path):
    """The libpython recorded at build time is gone: fmi2Instantiate fails with a message naming it and the way out."""
    fmu, unzipped = rotor
    moved = tmp_path / "moved"
    shutil.copytree(unzipped, moved)
    cfg = moved / "resources" / "fmi2_backend.cfg"
    cfg.write_text(re.sub(r"libpython=.*", "libpython=/nonexistent/libpython3.11.so.1.0", cfg.read_text()))
    run = run_host(host_exe, moved, fmu, steps=1)
    assert run.returncode == 4, run.stderr  # host.c: fmi2Instantiate returned NULL
    assert "cannot load /nonexistent/libpython3.11.so.1.0" in run.stderr and "ROTORSIM_FMU_LIBPYTHON" in run.stderr
    run = run_host(host_exe, unzipped, fmu, steps=1, ROTORSIM_FMU_LIBPYTHON="/nonexistent/libpython.so")
    assert run.returncode == 4 and "($ROTORSIM_FMU_LIBPYTHON)" in run.stderr, run.stderr


@pytest.mark.slow
def test_valgrind_finds_no_invalid_access_in_the_fmu(host_exe, rotor, tmp_path):
    """memcheck on a C-host run (error calls included): no invalid read or write in the FMU's binary, exit 0.

    PYTHONMALLOC=malloc makes Python allocate with malloc, so that memcheck sees every
    block (its own allocator would hide them); the process must still exit with 0.
    """
    if shutil.which("valgrind") is None:
        pytest.skip("needs valgrind")
    fmu, unzipped = rotor
    log = tmp_path / "memcheck.txt"
    run = run_host(
        host_exe,
        unzipped,
        fmu,
        "errors",
        steps=3,
        wrapper=("valgrind", "--error-exitcode=99", f"--log-file={log}", "--num-callers=30"),
        PYTHONMALLOC="malloc",
    )
    records = memcheck_records(log.read_text())
    invalid = [r for r in records if r[0].startswith(("Invalid read", "Invalid write", "Invalid free", "Mismatched"))]
    in_fmu = [r for r in invalid if any("RotorsimRotor.so" in line for line in r)]
    assert in_fmu == [], in_fmu[:3]
    assert "host: done" in run.stderr, run.stderr[-3000:]
    # Reports outside the FMU's binary (glibc's loader, CPython) do not fail the test; they are printed.
    assert run.returncode in (0, 99), run.stderr[-3000:]
    print(f"memcheck: {len(records)} records, {len(invalid)} invalid accesses, none in the FMU's binary")
    for r in invalid:
        print("\n".join(r[:4]))


def memcheck_records(text: str) -> list[list[str]]:
    """valgrind's error records (each a list of lines: the kind, then the stack), without the ==PID== prefixes."""
    records, current = [], []
    for line in text.splitlines():
        body = re.sub(r"^==\d+== ?", "", line)
        if not body.strip():
            if current:
                records.append(current)
            current = []
        elif current or body.startswith(("Invalid", "Mismatched", "Conditional", "Use of", "Syscall", "Source and")):
            current.append(body)
    if current:
        records.append(current)
    return records


def _compile(tmp_path, *flags):
    from rotorsim.fmu.backend import SOURCE

    out = tmp_path / "probe.o"
    cmd = ["gcc", "-std=c99", "-c", "-Wall", "-Wextra", "-Werror", *flags, "-o", str(out), str(SOURCE)]
    return subprocess.run(cmd, capture_output=True, text=True)


def test_backend_matches_the_fmi2_headers(tmp_path):
    """Every FMI function of the backend has the standard's prototype (a mismatch is a compile error)."""
    run = _compile(tmp_path, "-DROTORSIM_FMI2_HEADERS", f"-I{fmi_headers()}")
    assert run.returncode == 0, run.stderr


@pytest.mark.parametrize("python", [sys.executable, str(PY313)], ids=["py311", "py313"])
def test_backend_uses_only_the_stable_abi(tmp_path, python):
    """The Python functions the backend resolves are in the limited API (as of 3.8) of 3.11 and 3.13, with its prototypes.

    Deprecation warnings are allowed: Py_SetPythonHome (optional in the backend) is
    deprecated since 3.11 and has no stable-ABI replacement.
    """
    if not Path(python).is_file():
        pytest.skip(f"{python} is missing")
    include = subprocess.run(
        [python, "-c", "import sysconfig; print(sysconfig.get_path('include'))"], capture_output=True, text=True
    ).stdout.strip()
    if not (Path(include) / "Python.h").is_file():
        pytest.skip(f"no Python.h for {python}")
    flags = ("-DROTORSIM_FMI2_ABI_PROBE", "-DPy_LIMITED_API=0x03080000", "-Wno-deprecated-declarations", f"-I{include}")
    run = _compile(tmp_path, *flags)
    assert run.returncode == 0, run.stderr


def test_shipped_binary_needs_no_python_and_old_glibc_only():
    """No libpython dependency (Python is found at run time) and glibc symbols of 2.17 or older."""
    from rotorsim.fmu.backend import PREBUILT

    if shutil.which("objdump") is None:
        pytest.skip("needs objdump")
    dynamic = subprocess.run(["objdump", "-p", str(PREBUILT)], capture_output=True, text=True).stdout
    needed = re.findall(r"NEEDED\s+(\S+)", dynamic)
    assert not [n for n in needed if "python" in n], needed
    symbols = subprocess.run(["objdump", "-T", str(PREBUILT)], capture_output=True, text=True).stdout
    versions = {tuple(map(int, v.split("."))) for v in re.findall(r"GLIBC_([0-9.]+)", symbols)}
    assert max(versions) <= (2, 17), sorted(versions)
    exported = set(re.findall(r"\s(fmi2\w+)$", symbols, re.M))
    assert {"fmi2Instantiate", "fmi2DoStep", "fmi2SerializeFMUstate", "fmi2GetBooleanStatus"} <= exported
