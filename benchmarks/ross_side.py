"""ROSS (peer) side of the rotorsim side-by-side benchmark.

Builds in ROSS the general rotor of Jei & Lee, Table 3 (reconstructed in
shared/PAPER-NOTES.md), with the asymmetric elements 3 and 4 made round, runs
the analyses listed below, measures their CPU time and writes everything to a
JSON file.

Run it inside the venv made by ``benchmarks/setup_ross_env.sh`` (ROSS 3.x needs
Python >= 3.13)::

    bash benchmarks/setup_ross_env.sh
    ~/.cache/rotorsim-ross-venv/bin/python benchmarks/ross_side.py
    ~/.cache/rotorsim-ross-venv/bin/python benchmarks/ross_side.py --quick

Analyses (ROSS call in brackets):

1. ``modal``: damped whirl speeds and log decrements at 20000 rpm, lateral
   modes only (``Rotor.run_modal``).
2. ``critical_speeds``: ROSS's critical speeds (``Rotor.run_critical_speed``).
3. ``campbell``: 31 speeds from 0 to 20000 rpm (``Rotor.run_campbell``).
4. ``unbalance_response``: 200 speeds from 0 to 20000 rpm, 1e-4 kg m at the big
   disk (``Rotor.run_unbalance_response``).
5. ``time_response``: 1 s at a constant 20000 rpm with that unbalance
   (``Rotor.run_time_response``, scipy ``lsim``; Newmark as a second method).
6. ``run_up``: 0 -> 20000 rpm in 2 s with that unbalance
   (``Rotor.run_time_response`` with a speed array, ROSS's Newmark).
7. ``cold_start``: a fresh process from ``import ross`` to the first modal
   result.

Nodes are 0-based, as in ROSS: the paper's nodes 1..8 are ROSS's 0..7.
All quantities are SI (rad/s inside); keys ending in ``_rpm`` are in rpm.
CPU times are ``time.process_time()`` of this process (all threads).
"""

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# ROSS's dense linear algebra runs on a tiny (48-DOF) model: a multi-threaded
# BLAS only adds spin-waiting CPU on this 2-core machine, so the default is one
# thread. It has to be set before numpy is first imported.
_BLAS_THREAD_VARIABLES = (
    "OPENBLAS_NUM_THREADS",
    "OMP_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMBA_NUM_THREADS",
)

# Model data: Jei & Lee Table 3 as reconstructed in shared/PAPER-NOTES.md.
YOUNG_MODULUS = 2.078e11  # E, Pa
DENSITY = 7806.0  # rho, kg/m^3
POISSON = 0.3  # nu
SHEAR_MODULUS = YOUNG_MODULUS / (2 * (1 + POISSON))  # G, Pa
ELEMENT_LENGTHS = (0.26, 0.20, 0.44, 0.44, 0.20, 0.16, 0.30)  # m
# Element outer diameters (solid sections). Elements 3 and 4 (1-based) are the
# paper's asymmetric section, A = 0.0314159 m^2, Iy = 6.545e-5, Iz = 9.163e-5
# m^4. A solid round of radius 0.1 m has A = pi * 0.1**2 = 0.0314159 m^2 and
# I = pi * 0.1**4 / 4 = 7.854e-5 m^4 = (Iy + Iz) / 2 exactly (Iy, Iz are 5/6
# and 7/6 of it), so the round substitute is a plain ROSS ShaftElement with
# odl = 0.2 m.
ELEMENT_OUTER_DIAMETERS = (0.10, 0.10, 0.20, 0.20, 0.15, 0.10, 0.10)  # m
ASYMMETRIC_AREA = 0.0314159  # m^2
ASYMMETRIC_MEAN_SECOND_MOMENT = (6.545e-5 + 9.163e-5) / 2  # m^4
DISKS = (  # 0-based node, mass (kg), polar Ip and diametral Id (kg m^2)
    {"node": 0, "mass": 196.2, "Ip": 3.9237, "Id": 2.6158},
    {"node": 7, "mass": 55.18, "Ip": 0.6207, "Id": 0.3564},
)
BEARINGS = (  # 0-based node, isotropic stiffness (N/m) and damping (N s/m)
    {"node": 1, "k": 0.33e8, "c": 0.18e4},
    {"node": 6, "k": 0.33e8, "c": 0.18e4},
)
UNBALANCE_NODE = 0  # the big disk (paper's node 1)
UNBALANCE_MAGNITUDE = 1e-4  # kg m
UNBALANCE_PHASE = 0.0  # rad
RESPONSE_NODES = (0, 7)  # paper's nodes 1 and 8
MAX_SPEED_RPM = 20000.0
NUM_LATERAL_MODES = 8
LATERAL_DIRECTIONS = (0, 1, 3, 4)  # x, y, alpha, beta within ROSS's 6 DOF/node
COLD_START_MARKER = "COLD_START_RESULT "


def rpm_to_rad_s(speed_rpm):
    return speed_rpm * 3.141592653589793 / 30.0


def rad_s_to_rpm(speed):
    return speed * 30.0 / 3.141592653589793


def parse_args(argv=None):
    here = Path(__file__).resolve().parent
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="JSON output (default benchmarks/ross_results.json; with --quick "
        "ross_results_quick.json in the temporary directory, so a smoke run "
        "never overwrites the real results)",
    )
    parser.add_argument("--repeats", type=int, default=5, help="repeats of the fast analyses (default 5)")
    parser.add_argument(
        "--slow-repeats",
        type=int,
        default=3,
        help="repeats of the time responses and the cold start (default 3)",
    )
    parser.add_argument(
        "--dt",
        type=float,
        default=1e-5,
        help="internal time step of the time responses, s (default 1e-5)",
    )
    parser.add_argument(
        "--blas-threads",
        type=int,
        default=1,
        help="BLAS/OpenMP threads, 0 leaves the environment alone (default 1)",
    )
    parser.add_argument("--quick", action="store_true", help="smoke run: 1 repeat, short and coarse")
    parser.add_argument("--cold-start-child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.out is None:
        if args.quick:
            args.out = Path(tempfile.gettempdir()) / "ross_results_quick.json"
        else:
            args.out = here / "ross_results.json"
    if args.quick:
        args.repeats = 1
        args.slow_repeats = 1
        args.dt = max(args.dt, 1e-4)
    return args


def set_blas_threads(threads):
    if threads > 0:
        for variable in _BLAS_THREAD_VARIABLES:
            os.environ[variable] = str(threads)


# --------------------------------------------------------------------------
# Model
# --------------------------------------------------------------------------


def build_rotor(rs):
    """The Table 3 rotor in ROSS, elements 3 and 4 round (see module notes)."""
    material = rs.Material(name="JeiLee_steel", rho=DENSITY, E=YOUNG_MODULUS, G_s=SHEAR_MODULUS)
    shaft = [
        rs.ShaftElement(
            L=length,
            idl=0.0,
            odl=diameter,
            material=material,
            shear_effects=True,
            rotary_inertia=True,
            gyroscopic=True,
        )
        for length, diameter in zip(ELEMENT_LENGTHS, ELEMENT_OUTER_DIAMETERS, strict=True)
    ]
    disks = [rs.DiskElement(n=d["node"], m=d["mass"], Id=d["Id"], Ip=d["Ip"]) for d in DISKS]
    bearings = [rs.BearingElement(n=b["node"], kxx=b["k"], kyy=b["k"], cxx=b["c"], cyy=b["c"]) for b in BEARINGS]
    return rs.Rotor(shaft, disks, bearings)


def describe_model(rotor):
    elements = []
    for number, element in enumerate(rotor.shaft_elements, start=1):
        elements.append(
            {
                "element_1based": number,
                "L_m": element.L,
                "outer_diameter_m": element.odl,
                "A_m2": element.A,
                "I_m4": element.Ie,
                "shear_factor_kappa": element.kappa,
                "shear_method": element.shear_method_calc,
                "phi_shear_parameter": element.phi,
                "mass_kg": element.m,
            }
        )
    return {
        "description": "Jei & Lee Table 3 general rotor, elements 3 and 4 round",
        "material": {
            "E_Pa": YOUNG_MODULUS,
            "rho_kg_m3": DENSITY,
            "nu": POISSON,
            "G_Pa": SHEAR_MODULUS,
        },
        "shaft_elements": elements,
        "disks_0based": list(DISKS),
        "bearings_0based": list(BEARINGS),
        "ndof": int(rotor.ndof),
        "dof_per_node": int(rotor.number_dof),
        "dof_order_per_node": ["x", "y", "z", "alpha", "beta", "theta"],
        "nodes_0based": [int(n) for n in rotor.nodes],
        "total_mass_kg": float(rotor.m),
        "asymmetric_elements_replacement": (
            "Elements 3 and 4 (1-based) are ROSS ShaftElement(L=0.44, idl=0, "
            "odl=0.2): a solid round of radius 0.1 m, whose A = pi r^2 = "
            f"{ASYMMETRIC_AREA} m^2 and I = pi r^4/4 = "
            f"{ASYMMETRIC_MEAN_SECOND_MOMENT:.6g} m^4 are exactly the paper's A and "
            "the mean (Iy + Iz)/2 (the paper's Iy, Iz are 5/6 and 7/6 of it). No "
            "custom element was needed. ROSS gives this section its own round "
            "shear factor (Cowper, 6(1+nu)/(7+6nu) = 7.8/8.8 = 0.886), not the "
            "paper's rectangular 13.0/15.3 = 0.850; its mass (rho A) and rotary "
            "inertia (rho I) are those of the same round."
        ),
        "gravity": "off",
        "shear_rotary_inertia_gyroscopic": "on (ROSS ShaftElement defaults)",
    }


# --------------------------------------------------------------------------
# Timing
# --------------------------------------------------------------------------


def measure(rs, analysis, repeats):
    """Run ``analysis(rotor)`` ``repeats`` times on a fresh rotor each time.

    A fresh rotor per repeat matters: ROSS memoises ``run_modal`` and the
    frequency response per rotor instance (methodtools ``lru_cache``), so a
    repeat on the same rotor would time a cache hit. Building the rotor is not
    in the timed region.
    """
    cpu, wall = [], []
    result = None
    for _ in range(repeats):
        rotor = build_rotor(rs)
        cpu_start, wall_start = time.process_time(), time.perf_counter()
        result = analysis(rotor)
        cpu.append(time.process_time() - cpu_start)
        wall.append(time.perf_counter() - wall_start)
    return result, timing_record(cpu, wall)


def timing_record(cpu, wall):
    return {
        "repeats": len(cpu),
        "cpu_s": cpu,
        "cpu_median_s": statistics.median(cpu),
        "wall_s": wall,
        "wall_median_s": statistics.median(wall),
    }


def progress(message):
    print(f"[ross_side] {message}", file=sys.stderr, flush=True)


# --------------------------------------------------------------------------
# Mode classification
# --------------------------------------------------------------------------


def classify_modes(np, rotor, modal):
    """Classify each mode of a ModalResults as lateral or not.

    Two independent criteria, both recorded:

    * ROSS's own ``Shape.mode_type`` ("Lateral", "Axial", "Torsional"): a
      mode is axial (torsional) when more than 90 % of the eigenvector entries
      above 8 % of its norm are z (theta) DOFs.
    * the share of the mode's kinetic-energy norm v^H M v carried by the
      lateral DOFs (x, y, alpha, beta). In this straight, unloaded rotor the
      lateral, axial and torsional blocks of M, K, C, G are uncoupled, so the
      share is 1 or 0 to rounding.
    """
    number_dof = rotor.number_dof
    lateral = np.zeros(rotor.ndof, dtype=bool)
    for direction in LATERAL_DIRECTIONS:
        lateral[direction::number_dof] = True
    mass = rotor.M()
    mass_lateral = mass[np.ix_(lateral, lateral)]
    rows = []
    for index in range(len(modal.wd)):
        vector = modal.evectors[: rotor.ndof, index]
        total = np.real(np.conj(vector) @ mass @ vector)
        part = np.real(np.conj(vector[lateral]) @ mass_lateral @ vector[lateral])
        share = float(part / total)
        rows.append(
            {
                "ross_mode_type": modal.shapes[index].mode_type,
                "lateral_energy_share": share,
                "is_lateral": share > 0.5,
                "whirl": modal.shapes[index].whirl,
            }
        )
    return rows


def modal_table(np, rotor, modal):
    rows = classify_modes(np, rotor, modal)
    for index, row in enumerate(rows):
        row.update(
            {
                "index": index,
                "wd_rad_s": float(modal.wd[index]),
                "wd_rpm": float(rad_s_to_rpm(modal.wd[index])),
                "wn_rpm": float(rad_s_to_rpm(modal.wn[index])),
                "log_dec": float(modal.log_dec[index]),
                "damping_ratio": float(modal.damping_ratio[index]),
            }
        )
    return rows


def lateral_columns(rows, count):
    chosen = [row for row in rows if row["is_lateral"]][:count]
    keys = ("wd_rad_s", "wd_rpm", "wn_rpm", "log_dec", "damping_ratio", "whirl")
    return {key: [row[key] for row in chosen] for key in keys}


# --------------------------------------------------------------------------
# Analyses
# --------------------------------------------------------------------------


def run_modal_analysis(np, rs, repeats):
    speed = rpm_to_rad_s(MAX_SPEED_RPM)
    num_modes = 24  # ROSS returns num_modes // 2 = 12 modes, >= 8 lateral here
    modal, timing = measure(rs, lambda rotor: rotor.run_modal(speed, num_modes=num_modes), repeats)
    rotor = build_rotor(rs)
    rows = modal_table(np, rotor, modal)
    agree = all((row["ross_mode_type"] == "Lateral") == row["is_lateral"] for row in rows)
    dense, dense_timing = measure(
        rs,
        lambda rotor: rotor.run_modal(speed, num_modes=num_modes, sparse=False),
        repeats,
    )
    dense_difference = float(np.max(np.abs(dense.wd[: len(modal.wd)] - modal.wd) / modal.wd))
    return {
        "ross_call": f"rotor.run_modal(speed={speed!r}, num_modes={num_modes})",
        "speed_rpm": MAX_SPEED_RPM,
        **timing,
        "lateral_first8": lateral_columns(rows, NUM_LATERAL_MODES),
        "all_modes": rows,
        "classification_methods_agree": agree,
        "dense_eig": {
            "ross_call": "rotor.run_modal(speed, num_modes=24, sparse=False)",
            **dense_timing,
            "max_relative_wd_difference_to_sparse": dense_difference,
        },
        "notes": (
            "Stationary-frame damped whirl speeds wd = Im(lambda) of the 96-state "
            "first-order model (48 DOF = 8 nodes x 6), log_dec = 2 pi zeta / "
            "sqrt(1 - zeta^2) with zeta = -Re(lambda)/|lambda|, i.e. "
            "-2 pi Re/Im. Default sparse=True uses ARPACK (scipy eigs, "
            "shift sigma=1) for 2*num_modes eigenvalues; eigenvalues with "
            "|lambda| <= 0.1 (the free axial and torsional rigid-body modes: "
            "no axial bearing stiffness) are dropped, the rest sorted by wd. "
            "Lateral modes picked by the lateral kinetic-energy share "
            "(cross-checked against ROSS's Shape.mode_type). whirl is ROSS's "
            "orbit-based Forward/Backward."
        ),
    }


def run_critical_speed_analysis(np, rs, repeats):
    num_modes = 20  # 10 mode indices, the lowest 8 lateral ones among them
    results = {}
    for label, rtol in (("tight_rtol", 1e-6), ("default_rtol", 0.005)):
        critical, timing = measure(
            rs,
            lambda rotor, rtol=rtol: rotor.run_critical_speed(num_modes=num_modes, rtol=rtol),
            repeats,
        )
        whirl = [None if w is None else str(w) for w in critical.whirl_direction]
        wn_rpm = [float(v) for v in critical.wn("RPM")]
        wd_rpm = [float(v) for v in critical.wd("RPM")]
        lateral = [w in ("Forward", "Backward", "Mixed") for w in whirl]
        results[label] = {
            "ross_call": f"rotor.run_critical_speed(num_modes={num_modes}, rtol={rtol})",
            **timing,
            "wn_rpm": wn_rpm,
            "wd_rpm": wd_rpm,
            "log_dec": [float(v) for v in critical.log_dec],
            "whirl": whirl,
            "is_lateral": lateral,
            "lateral_wd_rpm": [v for v, keep in zip(wd_rpm, lateral, strict=True) if keep],
            "forward_wd_rpm": [v for v, w in zip(wd_rpm, whirl, strict=True) if w == "Forward"],
            "backward_wd_rpm": [v for v, w in zip(wd_rpm, whirl, strict=True) if w == "Backward"],
        }
    results["notes"] = (
        "ROSS's definition: for mode index i (modes sorted by wd at each speed, "
        "lateral, axial and torsional alike) the speed s with s = wn_i(s) "
        "(wn_rpm, undamped |lambda|) or s = wd_i(s) (wd_rpm, damped Im lambda), "
        "found by scipy.optimize.newton (secant, no derivative) started from "
        "the i-th frequency at speed 0; i.e. the intersections of the 1X line "
        "with the sorted Campbell curves, forward and backward alike. log_dec "
        "and whirl are those of mode i at s = wd. Entries with whirl None are "
        "the torsional mode (ROSS's classification), kept by ROSS, dropped in "
        "lateral_wd_rpm. Only forward ones are excited by unbalance on this "
        "isotropic rotor. ROSS's default rtol (0.5 %) is loose; tight_rtol "
        "(1e-6) is the one to compare."
    )
    return results


def one_x_crossings(np, speeds_rpm, frequencies_rpm, whirls):
    """Speeds where sorted lateral curve j crosses the 1X line (linear interp)."""
    crossings = []
    speeds_rpm = np.asarray(speeds_rpm)
    for column in range(frequencies_rpm.shape[1]):
        gap = frequencies_rpm[:, column] - speeds_rpm
        for k in range(len(gap) - 1):
            if gap[k] > 0 >= gap[k + 1]:
                fraction = gap[k] / (gap[k] - gap[k + 1])
                speed = speeds_rpm[k] + fraction * (speeds_rpm[k + 1] - speeds_rpm[k])
                crossings.append(
                    {
                        "sorted_lateral_mode": column,
                        "speed_rpm": float(speed),
                        "whirl_after": whirls[k + 1][column],
                    }
                )
    return crossings


def run_campbell_analysis(np, rs, repeats, num_speeds):
    speeds = np.linspace(0.0, rpm_to_rad_s(MAX_SPEED_RPM), num_speeds)
    frequencies = 12  # ROSS tracks 12 modes (8 lateral + torsional + spare)
    campbell, timing = measure(rs, lambda rotor: rotor.run_campbell(speeds, frequencies=frequencies), repeats)
    rotor = build_rotor(rs)
    tracked_types = [[campbell.modal_results[w].shapes[j].mode_type for j in range(frequencies)] for w in speeds]
    sorted_rows = []
    for w in speeds:
        modal = campbell.modal_results[w]
        rows = sorted(modal_table(np, rotor, modal), key=lambda row: row["wd_rad_s"])
        sorted_rows.append(lateral_columns(rows, NUM_LATERAL_MODES))
    wd_rpm = np.array([row["wd_rpm"] for row in sorted_rows])
    whirls = [row["whirl"] for row in sorted_rows]
    speeds_rpm = rad_s_to_rpm(speeds)
    return {
        "ross_call": f"rotor.run_campbell(speed_range, frequencies={frequencies})",
        **timing,
        "speeds_rpm": speeds_rpm.tolist(),
        "lateral_sorted": {
            "description": ("first 8 lateral modes at each speed, sorted by wd (rows: speeds)"),
            "wd_rpm": wd_rpm.tolist(),
            "log_dec": [row["log_dec"] for row in sorted_rows],
            "whirl": whirls,
        },
        "ross_tracked": {
            "description": (
                "ROSS's own output: 12 curves tracked by MAC > 0.9 between "
                "consecutive speeds, all mode types; whirl 0 forward, 1 "
                "backward, 0.5 mixed, NaN (null) not lateral"
            ),
            "wd_rpm": rad_s_to_rpm(campbell.wd).tolist(),
            "log_dec": campbell.log_dec.tolist(),
            "whirl_values": [[None if np.isnan(v) else float(v) for v in row] for row in campbell.whirl_values],
            "mode_type": tracked_types,
        },
        "one_x_crossings_from_lateral_sorted": one_x_crossings(np, speeds_rpm, wd_rpm, whirls),
        "notes": (
            "Each speed is a full run_modal(num_modes=2*(frequencies+2)=28). "
            "The 1X crossings are a coarse (31-point, linear) check on the "
            "critical speeds."
        ),
    }


def orbit_axes(np, x_amplitude, y_amplitude):
    """Semi-major and semi-minor axes of the orbit x = Re(X e^jwt), y = Re(Y e^jwt)."""
    forward = np.abs(x_amplitude + 1j * y_amplitude) / 2
    backward = np.abs(x_amplitude - 1j * y_amplitude) / 2
    return forward + backward, np.abs(forward - backward)


def run_unbalance_analysis(np, rs, repeats, num_speeds):
    speeds = np.linspace(0.0, rpm_to_rad_s(MAX_SPEED_RPM), num_speeds)
    response, timing = measure(
        rs,
        lambda rotor: rotor.run_unbalance_response(UNBALANCE_NODE, UNBALANCE_MAGNITUDE, UNBALANCE_PHASE, speeds),
        repeats,
    )
    number_dof = 6
    nodes = {}
    speeds_rpm = rad_s_to_rpm(speeds)
    for node in RESPONSE_NODES:
        x = response.forced_resp[number_dof * node + 0]
        y = response.forced_resp[number_dof * node + 1]
        major, minor = orbit_axes(np, x, y)
        peak = int(np.argmax(major))
        nodes[f"node{node}"] = {
            "abs_x_m": np.abs(x).tolist(),
            "abs_y_m": np.abs(y).tolist(),
            "phase_x_rad": np.angle(x).tolist(),
            "orbit_semi_major_m": major.tolist(),
            "max_orbit_semi_minor_m": float(np.max(minor)),
            "peak_semi_major_m": float(major[peak]),
            "peak_speed_rpm": float(speeds_rpm[peak]),
            "at_max_speed_semi_major_m": float(major[-1]),
        }
    return {
        "ross_call": ("rotor.run_unbalance_response(node=0, unbalance_magnitude=1e-4, unbalance_phase=0, speed_range)"),
        **timing,
        "speeds_rpm": speeds_rpm.tolist(),
        "nodes_0based": nodes,
        "notes": (
            "ROSS solves, per speed, the full 48x48 complex dynamic stiffness "
            "-w^2 M + jw(C + w G) + K by LU and forms the whole receptance "
            "matrix H (lu_solve against the identity), then H @ F. Unbalance "
            "force: F_x = m e w^2 e^{j phase}, F_y = -j F_x (forward, x -> y). "
            "Response amplitude = orbit semi-major axis (circular here: |x| = "
            "|y|); the 200-point grid (100.5 rpm step) only samples the "
            "resonance peaks."
        ),
    }


def steady_state_radius(np, rotor, speed, node):
    """Harmonic steady-state orbit radius at ``node`` (for the time checks)."""
    receptance = rotor.transfer_matrix(speed=speed)
    force = rotor._unbalance_force(UNBALANCE_NODE, UNBALANCE_MAGNITUDE, UNBALANCE_PHASE, [speed])[:, 0]
    response = receptance @ force
    major, _ = orbit_axes(np, response[6 * node], response[6 * node + 1])
    return float(major)


def sampled_output(np, t, yout, speed, stride):
    """1 kHz samples of x, y at the response nodes, with the speed."""
    record = {"t_s": t[::stride].tolist()}
    if speed is not None:
        record["speed_rpm"] = rad_s_to_rpm(speed[::stride]).tolist()
    for node in RESPONSE_NODES:
        record[f"node{node}_x_m"] = [float(f"{v:.9g}") for v in yout[::stride, 6 * node]]
        record[f"node{node}_y_m"] = [float(f"{v:.9g}") for v in yout[::stride, 6 * node + 1]]
    return record


def run_time_response_analysis(np, rs, repeats, duration, dt):
    speed = rpm_to_rad_s(MAX_SPEED_RPM)
    num_steps = int(round(duration / dt))
    t = np.linspace(0.0, duration, num_steps + 1)
    stride = int(round(1e-3 / dt))

    def analysis(rotor, method):
        force = rotor.unbalance_force_over_time([UNBALANCE_NODE], [UNBALANCE_MAGNITUDE], [UNBALANCE_PHASE], speed, t).T
        return rotor.run_time_response(speed, force, t, method=method)

    record = {
        "speed_rpm": MAX_SPEED_RPM,
        "duration_s": duration,
        "internal_dt_s": dt,
        "output_dt_s": 1e-3,
    }
    outputs = {}
    for method in ("default", "newmark"):
        result, timing = measure(rs, lambda rotor, method=method: analysis(rotor, method), repeats)
        outputs[method] = result.yout
        tail = t >= duration - 0.1
        summary = {}
        for node in RESPONSE_NODES:
            radius = np.hypot(result.yout[:, 6 * node], result.yout[:, 6 * node + 1])
            summary[f"node{node}"] = {
                "max_radius_m": float(radius.max()),
                "max_radius_last_0p1s_m": float(radius[tail].max()),
                "min_radius_last_0p1s_m": float(radius[tail].min()),
                "max_radius_last_0p1s_1kHz_m": float(radius[::stride][tail[::stride]].max()),
            }
        record[method] = {
            "ross_call": f"rotor.run_time_response(speed, F, t, method={method!r})",
            **timing,
            "summary": summary,
        }
    rotor = build_rotor(rs)
    record["harmonic_steady_state_radius_m"] = {
        f"node{node}": steady_state_radius(np, rotor, speed, node) for node in RESPONSE_NODES
    }
    record["samples_1kHz_default"] = sampled_output(np, t, outputs["default"], None, stride)
    record["max_abs_difference_newmark_vs_lsim_m"] = float(np.max(np.abs(outputs["newmark"] - outputs["default"])))
    record["default"]["method"] = (
        "scipy.signal.lsim on the full 96-state model x' = A x + B u (Rotor._lti): "
        "exact matrix-exponential discretisation for a piecewise-linear input "
        "(first-order hold), one expm of the step, then a Python loop of "
        "matrix products; the step is the spacing of t"
    )
    record["newmark"]["method"] = (
        "ross.utils.newmark: Newmark average acceleration (gamma=0.5, beta=0.25, "
        "trapezoidal, no numerical damping), Newton-Raphson per step to "
        "|residual| < 1e-6 N with a dense solve of M + gamma dt C + beta dt^2 K "
        "every step (no factorisation reuse), numba kernels; the step is the "
        "spacing of t. It starts from y = y' = y'' = 0 whatever F(0) is: with "
        "F(0) = m e w^2 (438 N here) the initial acceleration is inconsistent, "
        "which leaves an O(dt) free-vibration error (first-order convergence; "
        "about 0.8 % of the orbit at dt = 1e-5 s, halving with dt), see "
        "max_abs_difference_newmark_vs_lsim_m"
    )
    record["notes"] = (
        "Both methods step with the internal dt over the full model and output "
        "every step; the 1 kHz samples are every (1e-3/dt)-th of them (1 kHz "
        "input to lsim would give 3 force samples per revolution at 333 Hz). "
        "Zero initial conditions: after 1 s the orbit is still far from the "
        "harmonic steady state because the lightly damped forward mode near "
        "7060 rpm (log dec ~0.0016) keeps ringing (max radius in the last 0.1 s "
        "vs harmonic_steady_state_radius_m). CPU time includes building the "
        "force array with rotor.unbalance_force_over_time."
    )
    return record


def run_run_up_analysis(np, rs, repeats, duration, dt, max_speed_rpm):
    num_steps = int(round(duration / dt))
    t = np.linspace(0.0, duration, num_steps + 1)
    speed = np.linspace(0.0, rpm_to_rad_s(max_speed_rpm), num_steps + 1)
    stride = int(round(1e-3 / dt))

    def analysis(rotor, **options):
        force = rotor.unbalance_force_over_time([UNBALANCE_NODE], [UNBALANCE_MAGNITUDE], [UNBALANCE_PHASE], speed, t).T
        return rotor.run_time_response(speed, force, t, **options)

    def peaks(yout):
        summary = {}
        for node in RESPONSE_NODES:
            radius = np.hypot(yout[:, 6 * node], yout[:, 6 * node + 1])
            sampled = radius[::stride]
            k = int(np.argmax(sampled))
            i = int(np.argmax(radius))
            summary[f"node{node}"] = {
                "peak_radius_1kHz_m": float(sampled[k]),
                "peak_time_1kHz_s": float(t[::stride][k]),
                "peak_speed_1kHz_rpm": float(rad_s_to_rpm(speed[::stride][k])),
                "peak_radius_all_steps_m": float(radius[i]),
                "peak_time_all_steps_s": float(t[i]),
                "peak_speed_all_steps_rpm": float(rad_s_to_rpm(speed[i])),
            }
        return summary

    result, timing = measure(rs, analysis, repeats)
    record = {
        "ross_call": "rotor.run_time_response(speed_array, F, t)  # -> Newmark",
        "speed_profile": (
            f"linear 0 -> {max_speed_rpm} rpm in {duration} s "
            f"(d(speed)/dt = {rpm_to_rad_s(max_speed_rpm) / duration:.6g} rad/s^2)"
        ),
        "duration_s": duration,
        "internal_dt_s": dt,
        "output_dt_s": 1e-3,
        **timing,
        "peaks": peaks(result.yout),
        "samples_1kHz": sampled_output(np, t, result.yout, speed, stride),
    }
    reduced_modes = 24
    reduced, reduced_timing = measure(
        rs,
        lambda rotor: analysis(rotor, model_reduction={"method": "pseudomodal", "num_modes": reduced_modes}),
        1,
    )
    record["pseudomodal_24"] = {
        "ross_call": ("rotor.run_time_response(speed_array, F, t, model_reduction={'method': 'pseudomodal', 'num_modes': 24})"),
        **reduced_timing,
        "peaks": peaks(reduced.yout),
        "notes": (
            "ROSS's pseudo-modal reduction: basis = first 24 eigenvectors of "
            "eigh(K without bearing cross terms, M) at the mean speed (lateral, "
            "axial and torsional alike), then the same Newmark loop; per-step "
            "Python overhead dominates, so it saves little."
        ),
    }
    record["method"] = (
        "A speed array makes ROSS pick ross.utils.newmark (see time_response): "
        "M q'' + (C + speed(t) G) q' + (K + accel(t) Ksdt) q = F(t), with "
        "accel = np.gradient(speed, t) and Ksdt ROSS's 'dynamic stiffness' of "
        "shaft and disks (the angular-acceleration term). Unbalance force from "
        "rotor.unbalance_force_over_time: theta = cumulative trapezoid of "
        "speed, F_x = m e (w^2 cos(theta+phase) + accel sin(theta+phase)), "
        "F_y = m e (w^2 sin - accel cos). Zero initial conditions."
    )
    record["notes"] = (
        "Peak radius = max over the 1 kHz samples of sqrt(x^2 + y^2) at the "
        "node (stationary frame), with the speed at that sample; the same over "
        "all internal steps is recorded too. CPU time includes building the "
        "force array."
    )
    return record


def cold_start_child():
    """Child process body: time ``import ross`` .. first modal result."""
    cpu_start, wall_start = time.process_time(), time.perf_counter()
    import ross as rs

    cpu_import, wall_import = time.process_time(), time.perf_counter()
    rotor = build_rotor(rs)
    modal = rotor.run_modal(rpm_to_rad_s(MAX_SPEED_RPM), num_modes=24)
    cpu_end, wall_end = time.process_time(), time.perf_counter()
    record = {
        "import_cpu_s": cpu_import - cpu_start,
        "import_wall_s": wall_import - wall_start,
        "import_to_modal_cpu_s": cpu_end - cpu_start,
        "import_to_modal_wall_s": wall_end - wall_start,
        "first_wd_rad_s": float(modal.wd[0]),
    }
    print(COLD_START_MARKER + json.dumps(record), flush=True)


def run_cold_start(repeats, blas_threads):
    command = [sys.executable, str(Path(__file__).resolve()), "--cold-start-child"]
    command += ["--blas-threads", str(blas_threads)]
    children = []
    for _ in range(repeats):
        usage_before = resource.getrusage(resource.RUSAGE_CHILDREN)
        wall_start = time.perf_counter()
        completed = subprocess.run(command, capture_output=True, text=True, check=True, env=os.environ.copy())
        wall = time.perf_counter() - wall_start
        usage_after = resource.getrusage(resource.RUSAGE_CHILDREN)
        lines = [line for line in completed.stdout.splitlines() if line.startswith(COLD_START_MARKER)]
        child = json.loads(lines[-1][len(COLD_START_MARKER) :])
        child["process_wall_s"] = wall
        child["process_cpu_s"] = (usage_after.ru_utime - usage_before.ru_utime) + (usage_after.ru_stime - usage_before.ru_stime)
        children.append(child)
    keys = (
        "import_cpu_s",
        "import_wall_s",
        "import_to_modal_cpu_s",
        "import_to_modal_wall_s",
        "process_wall_s",
        "process_cpu_s",
    )
    record = {"command": " ".join(command), "repeats": repeats, "runs": children}
    for key in keys:
        record[f"{key}_median"] = statistics.median(child[key] for child in children)
    record["notes"] = (
        "import_to_modal_*: measured inside the child from just before "
        "'import ross' to the first run_modal result (rotor built in between). "
        "process_*: the whole child process seen from the parent (interpreter "
        "start-up and exit included; CPU from getrusage(RUSAGE_CHILDREN)). "
        "'import ross' imports ccp/CoolProp (used only by its seals), which "
        "looks for REFPROP and prints a failure; the first run_modal in a "
        "process JIT-compiles ROSS's numba orbit helper (results._init_orbit, "
        "not cached to disk)."
    )
    return record


# --------------------------------------------------------------------------
# Main
# --------------------------------------------------------------------------


def environment_record(np, rs, args, import_cpu, import_wall):
    import numba
    import scipy

    record = {
        "ross_version": rs.__version__,
        "python_version": platform.python_version(),
        "numpy_version": np.__version__,
        "scipy_version": scipy.__version__,
        "numba_version": numba.__version__,
        "platform": platform.platform(),
        "processor": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "blas_threads_setting": args.blas_threads,
        "quick": args.quick,
        "repeats": args.repeats,
        "slow_repeats": args.slow_repeats,
        "command": " ".join([Path(sys.executable).name] + sys.argv),
        "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "in_process_import_ross_cpu_s": import_cpu,
        "in_process_import_ross_wall_s": import_wall,
        "timer": "time.process_time (CPU of all threads of this process)",
    }
    try:
        from threadpoolctl import threadpool_info

        record["threadpools"] = [
            {
                "api": pool.get("internal_api"),
                "num_threads": pool.get("num_threads"),
                "architecture": pool.get("architecture"),
            }
            for pool in threadpool_info()
        ]
    except ImportError:
        pass
    return record


def _cpu_model():
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def warm_up(np, rs):
    """Compile ROSS's numba kernels once, outside the timed regions."""
    rotor = build_rotor(rs)
    cpu_start = time.process_time()
    rotor.run_modal(0.0, num_modes=12)
    cpu_modal = time.process_time() - cpu_start
    t = np.linspace(0.0, 1e-3, 11)
    cpu_start = time.process_time()
    rotor.run_time_response(np.linspace(0.0, 1.0, 11), np.zeros((11, rotor.ndof)), t)
    cpu_newmark = time.process_time() - cpu_start
    return {
        "first_run_modal_cpu_s": cpu_modal,
        "first_newmark_cpu_s": cpu_newmark,
        "notes": (
            "Done once before any timed region: the first run_modal and the first "
            "Newmark run of a process compile ROSS's numba kernels (orbit "
            "helper; Newmark residual/update loops). The timed repeats exclude "
            "that; cold_start includes it."
        ),
    }


def main(argv=None):
    args = parse_args(argv)
    set_blas_threads(args.blas_threads)
    if args.cold_start_child:
        cold_start_child()
        return

    cpu_start, wall_start = time.process_time(), time.perf_counter()
    import numpy as np
    import ross as rs

    import_cpu = time.process_time() - cpu_start
    import_wall = time.perf_counter() - wall_start

    quick = args.quick
    results = {
        "environment": environment_record(np, rs, args, import_cpu, import_wall),
        "conventions": {
            "nodes": (
                "0-based as in ROSS: node0 = paper node 1 (big disk, unbalance), "
                "node7 = paper node 8 (small disk); bearings at node1, node6"
            ),
            "dof_index": "6 * node + d, d: 0 x, 1 y, 2 z (axial), 3 alpha, 4 beta, 5 theta",
            "frame": (
                "x, y stationary (inertial) lateral axes, z the shaft axis; "
                "rotation and forward whirl are positive about +z (x towards y)"
            ),
            "units": "SI; keys ending _rpm in rpm, _rad_s in rad/s, _m in m, _s in s",
            "log_dec": "-2 pi Re(lambda) / Im(lambda)",
        },
        "model": describe_model(build_rotor(rs)),
    }
    _, build_timing = measure(rs, lambda rotor: build_rotor(rs), args.repeats)
    results["build_rotor"] = {
        **build_timing,
        "notes": "building the ROSS Rotor (elements and assembly), untimed elsewhere",
    }
    progress("warm-up (numba JIT)")
    results["warm_up"] = warm_up(np, rs)
    analyses = {}
    progress("1 modal")
    analyses["modal"] = run_modal_analysis(np, rs, args.repeats)
    progress("2 critical speeds")
    analyses["critical_speeds"] = run_critical_speed_analysis(np, rs, args.repeats)
    progress("3 Campbell")
    analyses["campbell"] = run_campbell_analysis(np, rs, args.repeats, 7 if quick else 31)
    progress("4 unbalance response")
    analyses["unbalance_response"] = run_unbalance_analysis(np, rs, args.repeats, 20 if quick else 200)
    progress("5 time response")
    analyses["time_response"] = run_time_response_analysis(np, rs, args.slow_repeats, 0.05 if quick else 1.0, args.dt)
    progress("6 run-up")
    analyses["run_up"] = run_run_up_analysis(
        np,
        rs,
        args.slow_repeats,
        0.2 if quick else 2.0,
        args.dt,
        MAX_SPEED_RPM,
    )
    progress("7 cold start")
    analyses["cold_start"] = run_cold_start(args.slow_repeats, args.blas_threads)
    results["analyses"] = analyses
    results["cpu_median_summary_s"] = {
        "build_rotor": results["build_rotor"]["cpu_median_s"],
        "modal": analyses["modal"]["cpu_median_s"],
        "modal_dense": analyses["modal"]["dense_eig"]["cpu_median_s"],
        "critical_speeds": analyses["critical_speeds"]["tight_rtol"]["cpu_median_s"],
        "critical_speeds_default_rtol": analyses["critical_speeds"]["default_rtol"]["cpu_median_s"],
        "campbell": analyses["campbell"]["cpu_median_s"],
        "unbalance_response": analyses["unbalance_response"]["cpu_median_s"],
        "time_response_lsim": analyses["time_response"]["default"]["cpu_median_s"],
        "time_response_newmark": analyses["time_response"]["newmark"]["cpu_median_s"],
        "run_up": analyses["run_up"]["cpu_median_s"],
        "run_up_pseudomodal_24": analyses["run_up"]["pseudomodal_24"]["cpu_median_s"],
        "cold_start_import_to_modal": analyses["cold_start"]["import_to_modal_cpu_s_median"],
        "cold_start_process": analyses["cold_start"]["process_cpu_s_median"],
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1, allow_nan=False) + "\n")
    progress(f"wrote {args.out}")


if __name__ == "__main__":
    main()
