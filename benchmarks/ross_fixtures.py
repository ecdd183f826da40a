"""Make the ROSS fixtures of ``rotorsim import-ross`` (tests/data/ross/): saved rotors and ROSS's results.

Runs inside the ROSS venv of ``setup_ross_env.sh`` (ROSS 3.1.0, Python 3.13)::

    ~/.cache/rotorsim-ross-venv/bin/python benchmarks/ross_fixtures.py

For each rotor below it writes ``tests/data/ross/NAME.toml`` with ROSS's own
``Rotor.save`` and records in ``tests/data/ross/references.json``:

- ``modal``: at each speed of ``MODAL_SPEEDS_RPM``, the first lateral modes of
  ``rotor.run_modal(speed, num_modes, sparse=False)`` (damped whirl speed ``wd`` in rad/s,
  ``log_dec``, ``whirl``), non-lateral (axial, torsional) modes dropped by their share of
  v^H M v in the x, y, alpha, beta DOFs (as benchmarks/ross_side.py);
- ``critical``: ``rotor.run_critical_speed(num_modes, rtol=1e-10)``: the speeds where the
  i-th damped whirl speed equals the spin speed (``wd``, rad/s), with ``is_lateral`` from
  the mode at that speed (ROSS lists torsional modes too).

The rotors: ROSS's ``rotor_example()`` and ``compressor_example()``; Friswell et al.,
*Dynamics of Rotating Machines* (2010), examples 5.9.1 (isotropic bearings), 5.9.4
(cross-coupled kxy only) and 5.9.5 (damped bearings) as ROSS's tests/test_examples.py
builds them (6 elements); a variant of ``rotor_example`` with a point mass and a
speed-tabulated, cross-coupled bearing (``point_mass_table``); and, for the refusal
test only, ``rotor_example_with_damping()`` (global proportional damping).
"""

import json
import os
import sys
from pathlib import Path

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

HERE = Path(__file__).resolve().parent
OUT = HERE.parent / "tests" / "data" / "ross"
LATERAL_DIRECTIONS = (0, 1, 3, 4)  # x, y, alpha, beta of ROSS's 6 DOF per node
RPM = 30.0 / 3.141592653589793


def friswell(rs, example):
    """Friswell's examples 5.9.1, 5.9.4, 5.9.5 as ROSS's tests/test_examples.py (n_el = 6)."""
    steel = rs.materials.steel
    n_el = 6
    shaft = [rs.ShaftElement(L=1.5 / n_el, material=steel, n=i, idl=0, odl=0.05) for i in range(n_el)]
    disks = [
        rs.DiskElement.from_geometry(n=2, material=steel, width=0.07, i_d=0.05, o_d=0.28),
        rs.DiskElement.from_geometry(n=4, material=steel, width=0.07, i_d=0.05, o_d=0.35),
    ]
    bearing = {
        "5.9.1": {"kxx": 1e6, "kyy": 1e6, "cxx": 0, "cyy": 0},
        "5.9.4": {"kxx": 1e6, "kyy": 1e6, "cxx": 0, "kxy": 5e5, "cyy": 0},
        "5.9.5": {"kxx": 1e6, "kyy": 1e6, "cxx": 3e3, "cyy": 3e3},
    }[example]
    bearings = [rs.BearingElement(n=0, **bearing), rs.BearingElement(n=n_el, **bearing)]
    return rs.Rotor(shaft, disks, bearings)


def point_mass_table(rs, np):
    """rotor_example's shaft and disks, a point mass at node 3, a tabulated cross-coupled bearing."""
    base = rs.rotor_example()
    speeds = np.array([0.0, 200.0, 400.0, 600.0])  # rad/s
    table = rs.BearingElement(
        n=0,
        kxx=np.array([1.0e6, 1.1e6, 1.25e6, 1.3e6]),
        kyy=np.array([0.8e6, 0.85e6, 0.95e6, 1.0e6]),
        kxy=np.array([0.0, 5e4, 1.2e5, 1.5e5]),
        kyx=np.array([0.0, -3e4, -8e4, -1.0e5]),
        cxx=np.array([300.0, 320.0, 350.0, 360.0]),
        cyy=np.array([250.0, 260.0, 300.0, 310.0]),
        cxy=np.array([0.0, 10.0, 20.0, 25.0]),
        cyx=np.array([0.0, -5.0, -15.0, -20.0]),
        speed=speeds,
        interpolation="linear",
    )
    constant = rs.BearingElement(n=6, kxx=1e6, kyy=0.8e6, kxy=2e4, kyx=-1e4, cxx=200.0, cyy=150.0, cxy=5.0, cyx=-3.0)
    saved = rs.Rotor(base.shaft_elements, base.disk_elements, [table, constant], point_mass_elements=[rs.PointMass(n=3, m=4.0)])
    # ROSS 3.1 counts a point mass's DOFs as a new node even when it sits on a shaft node (its
    # M is then singular: 3 DOFs without mass), so the references come from the same rotor
    # with the point mass as a disk without inertia, which is what the point mass adds.
    disk = rs.DiskElement(n=3, m=4.0, Id=0.0, Ip=0.0)
    analysed = rs.Rotor(base.shaft_elements, [*base.disk_elements, disk], [table, constant])
    return saved, analysed


ROTORS = {
    # name: (builder, modal speeds (rpm), modes to keep, num_modes for ROSS)
    "rotor_example": (lambda rs, np: rs.rotor_example(), (0.0, 2000.0, 4000.0, 8000.0), 8, 24),
    "compressor_example": (lambda rs, np: rs.compressor_example(), (0.0, 5000.0, 8000.0, 11000.0), 8, 24),
    "friswell_5_9_1": (lambda rs, np: friswell(rs, "5.9.1"), (0.0, 4000.0), 6, 16),
    "friswell_5_9_4": (lambda rs, np: friswell(rs, "5.9.4"), (0.0, 4000.0), 6, 16),
    "friswell_5_9_5": (lambda rs, np: friswell(rs, "5.9.5"), (0.0, 4000.0), 6, 16),
    "point_mass_table": (point_mass_table, (0.0, 1500.0, 3000.0, 5000.0), 8, 24),
}
REFUSED = {"rotor_example_with_damping": lambda rs, np: rs.rotor_example_with_damping()}


def lateral_mask(np, rotor):
    lateral = np.zeros(rotor.ndof, dtype=bool)
    for direction in LATERAL_DIRECTIONS:
        lateral[direction :: rotor.number_dof] = True
    return lateral


def lateral_share(np, rotor, vector):
    lateral = lateral_mask(np, rotor)
    M = rotor.M()
    total = np.real(np.conj(vector) @ M @ vector)
    part = np.real(np.conj(vector[lateral]) @ M[np.ix_(lateral, lateral)] @ vector[lateral])
    return float(part / total)


def modal_record(np, rotor, speed, keep, num_modes):
    modal = rotor.run_modal(speed, num_modes=num_modes, sparse=False)
    rows = []
    for i in range(len(modal.wd)):
        if lateral_share(np, rotor, modal.evectors[: rotor.ndof, i]) > 0.5:
            rows.append((float(modal.wd[i]), float(modal.log_dec[i]), modal.shapes[i].whirl))
    rows = rows[:keep]
    if len(rows) < keep:
        raise SystemExit(f"only {len(rows)} lateral modes at {speed} rad/s; raise num_modes")
    return {
        "speed_rad_s": float(speed),
        "wd_rad_s": [r[0] for r in rows],
        "log_dec": [r[1] for r in rows],
        "whirl": [r[2] for r in rows],
    }


def critical_record(np, rotor, num_modes):
    crit = rotor.run_critical_speed(num_modes=num_modes, rtol=1e-10)
    lateral = []
    for s in crit.wd():
        modal = rotor.run_modal(float(s), num_modes=num_modes)
        # the mode whose damped whirl speed is the critical speed
        i = int(np.argmin(np.abs(modal.wd - s)))
        lateral.append(lateral_share(np, rotor, modal.evectors[: rotor.ndof, i]) > 0.5)
    return {
        "ross_call": f"rotor.run_critical_speed(num_modes={num_modes}, rtol=1e-10)",
        "wd_rad_s": [float(v) for v in crit.wd()],
        "whirl": [None if w is None else str(w) for w in crit.whirl_direction],
        "is_lateral": lateral,
    }


def main():
    import numpy as np
    import ross as rs

    OUT.mkdir(parents=True, exist_ok=True)
    refs = {
        "ross_version": rs.__version__,
        "numpy_version": np.__version__,
        "script": "benchmarks/ross_fixtures.py",
        "rotors": {},
    }
    names = sys.argv[1:] or list(ROTORS)
    old = OUT / "references.json"
    if sys.argv[1:] and old.exists():  # redo only the rotors named on the command line
        refs["rotors"] = json.loads(old.read_text())["rotors"]
    for name in names:
        build, speeds_rpm, keep, num_modes = ROTORS[name]
        print(f"{name} ...", file=sys.stderr, flush=True)
        rotor = build(rs, np)
        saved, analysed = rotor if isinstance(rotor, tuple) else (rotor, None)
        path = OUT / f"{name}.toml"
        path.unlink(missing_ok=True)
        saved.save(path)
        # analyse the rotor as ROSS reads it back, so that the references are those of the file
        rotor = analysed or rs.Rotor.load(path)
        refs["rotors"][name] = {
            "file": path.name,
            "analysed_as": "the file's rotor" if analysed is None else "the point mass as a DiskElement(m, Id=0, Ip=0)",
            "modal_num_modes": num_modes,
            "modal": [modal_record(np, rotor, s / RPM, keep, num_modes) for s in speeds_rpm],
            "critical": critical_record(np, rotor, num_modes),
        }
    for name, build in REFUSED.items():
        path = OUT / f"{name}.toml"
        path.unlink(missing_ok=True)
        build(rs, np).save(path)
    refs["rotors"] = {k: refs["rotors"][k] for k in ROTORS if k in refs["rotors"]}
    (OUT / "references.json").write_text(json.dumps(refs, indent=1) + "\n")
    print(f"wrote {OUT}", file=sys.stderr)


if __name__ == "__main__":
    main()
