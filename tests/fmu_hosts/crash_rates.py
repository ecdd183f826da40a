"""Crash rates of rotor FMUs in real hosts: how often the host process does not exit with status 0.

    python tests/fmu_hosts/crash_rates.py NEW.fmu [--before OLD.fmu] [--runs 20] [--py313 PYTHON] [--out FILE.json]

Each configuration runs ``--runs`` fresh processes with the user's environment (BLAS
threads not pinned unless the configuration says so) and counts the exits that are not
0 (a negative code is the signal that killed the process).  docs/fmu.md quotes the
result for an FMU built by this branch and one built with pythonfmu 0.7.0's binary
(rotorsim before its own backend).  For the pythonfmu FMU the C host gets the recipe that
FMU needed (libpython preloaded, PYTHONHOME/PYTHONPATH set); the rotorsim FMU gets none.
"""

from __future__ import annotations

import argparse
import json
import os
import site
import subprocess
import sys
import sysconfig
import tempfile
import time
import zipfile
from pathlib import Path

HOSTS = Path(__file__).resolve().parent


def c_host(tmp: Path) -> Path:
    import fmpy

    exe = tmp / "host"
    headers = Path(fmpy.__file__).parent / "c-code"
    subprocess.run(["gcc", "-O1", f"-I{headers}", "-o", str(exe), str(HOSTS / "host.c"), "-ldl"], check=True)
    return exe


def configurations(fmu: Path, stock: bool, py313: str | None, exe: Path, unzipped: Path):
    """(name, argv, extra environment) of every run."""
    py = sys.executable
    refused = ("drive", "bogus") if stock else ("initial", "bogus")
    yield "FMPy, Python 3.11", [py, str(HOSTS / "fmpy_plain.py"), str(fmu), "0.2"], {}
    yield (
        "FMPy, Python 3.11, OPENBLAS_NUM_THREADS=1",
        [py, str(HOSTS / "fmpy_plain.py"), str(fmu), "0.2"],
        {"OPENBLAS_NUM_THREADS": "1"},
    )
    yield "FMPy + logger, refused parameter, 3.11", [py, str(HOSTS / "fmpy_refused.py"), str(fmu), *refused], {}
    if py313:
        yield "FMPy, Python 3.13", [py313, str(HOSTS / "fmpy_plain.py"), str(fmu), "0.2"], {}
        yield "FMPy + logger, refused parameter, 3.13", [py313, str(HOSTS / "fmpy_refused.py"), str(fmu), *refused], {}
    yield "libcosim (libcosimpy), Python 3.11", [py, str(HOSTS / "libcosim_run.py"), str(fmu), "0.2"], {}
    recipe = {}
    if stock:  # what pythonfmu's binary needs in a C host (it does not link libpython)
        libpython = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
        recipe = {
            "LD_PRELOAD": str(libpython),
            "PYTHONHOME": sys.base_prefix,
            "PYTHONPATH": os.pathsep.join(site.getsitepackages()),
        }
    from fmpy import read_model_description

    vr = {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}
    outputs = ",".join(str(vr[n]) for n in ("node1.y", "spin_speed"))
    yield "C host (FMI calls only)", [str(exe), str(unzipped), "200", "1e-3", outputs], recipe


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("fmu", type=Path)
    p.add_argument("--before", type=Path, help="the same rotor FMU built with pythonfmu 0.7.0's binary")
    p.add_argument("--runs", type=int, default=20)
    p.add_argument("--py313", help="a Python 3.13 with rotorsim and fmpy")
    p.add_argument("--out", type=Path)
    args = p.parse_args(argv)
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        exe = c_host(tmp)
        for label, fmu, stock in (("rotorsim backend", args.fmu, False), ("pythonfmu 0.7.0", args.before, True)):
            if fmu is None:
                continue
            unzipped = tmp / label.replace(" ", "_")
            with zipfile.ZipFile(fmu) as z:
                z.extractall(unzipped)
            for name, cmd, extra in configurations(fmu, stock, args.py313, exe, unzipped):
                codes, t0 = [], time.perf_counter()
                for _ in range(args.runs):
                    run = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, **extra}, timeout=600)
                    codes.append(run.returncode)
                bad = [c for c in codes if c != 0]
                row = {"binary": label, "host": name, "runs": len(codes), "failed": len(bad), "codes": sorted(set(bad))}
                row["seconds"] = round(time.perf_counter() - t0, 1)
                results.append(row)
                print(json.dumps(row), flush=True)
    if args.out:
        args.out.write_text(json.dumps(results, indent=1) + "\n")
    print("\n| host | " + " | ".join(dict.fromkeys(r["binary"] for r in results)) + " |")
    for host in dict.fromkeys(r["host"] for r in results):
        cells = [
            f"{r['failed']}/{r['runs']}" + (f" (exit {r['codes']})" if r["codes"] else "") for r in results if r["host"] == host
        ]
        print(f"| {host} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
