"""rotorsim side of the side-by-side benchmark against ROSS (benchmarks/ross_side.py).

The rotor is the general rotor of Jei & Lee, Table 3, with the asymmetric elements 3
and 4 made round (ROSS has no Iy ≠ Iz shaft): radius 0.1 m, whose A and I are the
paper's A and mean (Iy + Iz)/2, and every element with the round (Cowper) shear factor
7.8/8.8 as in ROSS.  Data come from ross_side.py's constants, so both programs build
the same model.  Disks as in Table 3, bearings k = 0.33e8 N/m, c = 0.18e4 N s/m at
nodes 2 and 7, gyroscopics on, unbalance 1e-4 kg m at node 1 (phase 0: the big disk's
eccentricity 1e-4/196.2 m along Y), no gravity.  Node numbers are 1-based (ROSS's
0-based node k is our node k + 1).

Analyses (each timed with time.process_time, median of repeats, one BLAS thread as
on the ROSS side), compared with the ROSS results of the same run (--ross-json):

1. modal: damped whirl speeds and log decrements at 20000 rpm (stationary frame);
2. critical speeds: ROSS's definition (damped 1X crossings of every branch) computed
   with rotorsim's whirl (Eq. 30 roots as starting points, secant on the damped
   stationary whirl speed), and Eq. 41 (undamped major critical speeds);
3. Campbell diagram of 31 speeds 0 .. 20000 rpm;
4. unbalance response over 200 speeds 0 .. 20000 rpm;
5. 1 s at a constant 20000 rpm from rest, 1 kHz samples: several paths, each with its
   error against the exact transition (benchmarks/floor.py);
6. run-up 0 -> 20000 rpm in 2 s from rest, 1 kHz samples: several paths, each with its
   error against a tight full-model reference (DOP853, rtol 1e-11);
7. cold start: a fresh process from the first import to the first modal result.

    python benchmarks/vs_ross.py [--ross-json benchmarks/ross_results.json] [--out benchmarks/vs_ross.json]

All quantities are SI (rad/s inside); keys ending in _rpm are rpm.
"""

from __future__ import annotations

import os

# One BLAS thread, as ross_side.py sets for ROSS: on 32-DOF matrices more threads only spin.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

_T_START = (time.process_time(), time.perf_counter())  # for the cold start child

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE))

import ross_side as peer  # noqa: E402  (model data only: ross_side imports ROSS lazily)

MAX_SPEED_RPM = peer.MAX_SPEED_RPM
OUTPUT_NODES = tuple(node + 1 for node in peer.RESPONSE_NODES)  # 1-based: (1, 8)
RPM = 30.0 / math.pi
COLD_START_MARKER = "COLD_START_RESULT "


def build_rotor():
    """The Table 3 rotor with elements 3 and 4 round, from ross_side.py's data."""
    from rotorsim.model import Bearing, Disk, Material, ModelOptions, Rotor, ShaftElement

    material = Material("steel", peer.YOUNG_MODULUS, peer.DENSITY, peer.POISSON)
    # ShaftElement.round takes Cowper's round shear factor 6(1+ν)/(7+6ν) = 7.8/8.8, as ROSS.
    elements = tuple(
        ShaftElement.round(length, diameter / 2, material)
        for length, diameter in zip(peer.ELEMENT_LENGTHS, peer.ELEMENT_OUTER_DIAMETERS, strict=True)
    )
    disks = []
    for d in peer.DISKS:
        eccentricity = (peer.UNBALANCE_MAGNITUDE / d["mass"], 0.0) if d["node"] == peer.UNBALANCE_NODE else (0.0, 0.0)
        disks.append(Disk(d["node"] + 1, d["mass"], Ix=d["Ip"], Iy=d["Id"], Iz=d["Id"], eccentricity=eccentricity))
    bearings = tuple(Bearing.isotropic(b["node"] + 1, b["k"], b["c"]) for b in peer.BEARINGS)
    return Rotor(elements, tuple(disks), bearings, ModelOptions(rotary_inertia=True, shear=True))


def build_system():
    from rotorsim.assembly import assemble

    return assemble(build_rotor())


# --------------------------------------------------------------------------------------
# Timing and comparison helpers
# --------------------------------------------------------------------------------------


def measure(function, repeats):
    """(last result, timing record) of ``repeats`` calls; CPU is time.process_time."""
    cpu, wall, result = [], [], None
    for _ in range(max(1, repeats)):
        c0, w0 = time.process_time(), time.perf_counter()
        result = function()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return result, {
        "repeats": len(cpu),
        "cpu_s": cpu,
        "cpu_median_s": statistics.median(cpu),
        "wall_median_s": statistics.median(wall),
    }


def relative(a, b):
    """max |a − b| / |b| elementwise."""
    import numpy as np

    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b) / np.abs(b)))


def trace_error(y, z, ref_y, ref_z):
    """Largest distance between two orbits at the same samples, per node relative to the
    reference's largest radius at that node; the maximum over the nodes."""
    import numpy as np

    y, z, ref_y, ref_z = (np.asarray(a, dtype=float) for a in (y, z, ref_y, ref_z))
    distance = np.hypot(y - ref_y, z - ref_z).max(axis=0)
    return float(np.max(distance / np.hypot(ref_y, ref_z).max(axis=0)))


def ross_trace(samples, count):
    """ROSS's 1 kHz samples as (samples, nodes) arrays in our naming (ROSS x, y = our y, z)."""
    import numpy as np

    y = np.column_stack([samples[f"node{node}_x_m"][:count] for node in peer.RESPONSE_NODES])
    z = np.column_stack([samples[f"node{node}_y_m"][:count] for node in peer.RESPONSE_NODES])
    return y, z


def peaks_of(t, speed_rpm, y, z):
    import numpy as np

    radius = np.hypot(y, z)
    out = []
    for j, node in enumerate(OUTPUT_NODES):
        i = int(np.argmax(radius[:, j]))
        out.append({"node": node, "amplitude_m": float(radius[i, j]), "t_s": float(t[i]), "speed_rpm": float(speed_rpm[i])})
    return out


# --------------------------------------------------------------------------------------
# Analyses
# --------------------------------------------------------------------------------------


def modal(system, ross, repeats):
    from rotorsim.analysis.modal import whirl

    speed = MAX_SPEED_RPM / RPM
    modes, timing = measure(lambda: whirl(system, speed).stationary(), repeats)
    highest = float(whirl(system, speed).whirl_speeds.max() * RPM)
    count = peer.NUM_LATERAL_MODES
    ours_rpm = modes.whirl_speeds[:count] * RPM
    ours_logdec = modes.log_decrements[:count]
    ours_whirl = ["Forward" if f else "Backward" for f in modes.forward[:count]]
    record = {
        "rotorsim_call": "whirl(system, speed).stationary()",
        **timing,
        "whirl_rpm": ours_rpm.tolist(),
        "log_dec": ours_logdec.tolist(),
        "whirl": ours_whirl,
        "modes_returned": int(modes.whirl_speeds.size),
        "highest_whirl_rpm": highest,
    }
    if ross:
        r = ross["analyses"]["modal"]
        lat = r["lateral_first8"]
        record["agreement"] = {
            "max_relative_frequency_difference": relative(ours_rpm, lat["wd_rpm"]),
            "max_relative_log_dec_difference": relative(ours_logdec, lat["log_dec"]),
            "whirl_directions_agree": ours_whirl == lat["whirl"],
        }
        record["ross_cpu_median_s"] = r["cpu_median_s"]
        record["ross_call"] = r["ross_call"]
    return record


def damped_one_x_crossings(system, max_speed):
    """ROSS's critical speeds with rotorsim: speeds where a damped stationary whirl speed
    equals the spin speed, forward (ω_s = Ω) and backward (ω_s = −Ω) branches alike.

    Starting points: the undamped roots of Eq. (30) at σ = 0 (forward, Eq. 41) and σ = 2
    (rotating-frame whirl at 2Ω: stationary −Ω, backward; σ = 2 also yields 3Ω forward
    crossings, which the secant leaves for the backward root or which duplicate one).
    Each start is refined with the secant method on  ω_s(Ω) − Ω  of the branch of the
    right sense nearest Ω, from rotorsim's damped whirl (Eqs. 26-29).
    """
    import numpy as np

    from rotorsim.analysis.modal import undamped_whirl, whirl

    def branch(speed, forward):
        stationary = whirl(system, speed).stationary()
        candidates = stationary.whirl_speeds[stationary.forward == forward]
        return candidates[np.argmin(np.abs(candidates - speed))] - speed

    def secant(start, forward):
        a, b = start, start * (1 + 1e-4)
        fa, fb = branch(a, forward), branch(b, forward)
        for _ in range(40):
            if fb == fa:
                break
            a, b, fa = b, b - fb * (b - a) / (fb - fa), fb
            fb = branch(b, forward)
            if abs(b - a) <= 1e-11 * abs(b):
                break
        return b

    found = []
    for ratio, forward in ((0.0, True), (2.0, False)):
        starts = np.unique(np.round(undamped_whirl(system, ratio), 6))
        for start in starts[starts <= 1.05 * max_speed]:
            root = secant(float(start), forward)
            if 0 < root <= max_speed and not any(abs(root - f) <= 1e-7 * root and d == forward for f, d in found):
                found.append((root, forward))
    found.sort()
    return np.array([f for f, _ in found]), ["Forward" if d else "Backward" for _, d in found]


def critical(system, ross, repeats):
    import numpy as np

    from rotorsim.analysis.critical import critical_speeds

    max_speed = MAX_SPEED_RPM / RPM
    (speeds, whirls), timing = measure(lambda: damped_one_x_crossings(system, max_speed), repeats)
    eq41, timing41 = measure(lambda: critical_speeds(system), repeats)
    eq41_rpm = np.unique(np.round(eq41 * RPM, 6))  # each appears twice: the two planes of a round rotor
    eq41_rpm = eq41_rpm[eq41_rpm <= MAX_SPEED_RPM]
    record = {
        "rotorsim_call": "damped_one_x_crossings(system, 20000 rpm): rotorsim whirl() + secant (this file)",
        **timing,
        "speeds_rpm": (speeds * RPM).tolist(),
        "whirl": whirls,
        "eq41": {"rotorsim_call": "critical_speeds(system)", **timing41, "speeds_rpm": eq41_rpm.tolist()},
    }
    if ross:
        r = ross["analyses"]["critical_speeds"]["tight_rtol"]
        record["ross_cpu_median_s"] = r["cpu_median_s"]
        record["ross_call"] = r["ross_call"]
        lateral = r["lateral_wd_rpm"]
        whirl_ross = [w for w, keep in zip(r["whirl"], r["is_lateral"], strict=True) if keep]
        same_count = len(lateral) == len(speeds)
        record["agreement"] = {
            "ross_lateral_count": len(lateral),
            "rotorsim_count": int(len(speeds)),
            "max_relative_difference": relative(speeds * RPM, lateral) if same_count else None,
            "whirl_directions_agree": whirls == whirl_ross if same_count else False,
            "ross_non_lateral_dropped_rpm": [v for v, keep in zip(r["wd_rpm"], r["is_lateral"], strict=True) if not keep],
        }
        forward = r["forward_wd_rpm"]
        record["eq41"]["vs_ross_forward_damped"] = {
            "ross_forward_wd_rpm": forward,
            "relative_differences": ((eq41_rpm[: len(forward)] - np.array(forward)) / np.array(forward)).tolist()
            if len(eq41_rpm) >= len(forward)
            else None,
        }
    return record


def campbell_row(system, ross, repeats):
    import numpy as np

    from rotorsim.analysis.modal import campbell, whirl

    speeds = np.linspace(0.0, MAX_SPEED_RPM / RPM, 31)
    result, timing = measure(lambda: campbell(system, speeds, n_modes=10), repeats)
    ours = np.sort(np.abs(result["stationary_rad_s"]), axis=1)[:, : peer.NUM_LATERAL_MODES] * RPM
    record = {"rotorsim_call": "campbell(system, speeds, n_modes=10)", **timing, "sorted_first8_rpm": ours.tolist()}
    if ross:
        r = ross["analyses"]["campbell"]
        ref = np.array(r["lateral_sorted"]["wd_rpm"])
        record["ross_cpu_median_s"] = r["cpu_median_s"]
        record["ross_call"] = r["ross_call"]
        per_speed = np.array([whirl(system, w).stationary().whirl_speeds[: peer.NUM_LATERAL_MODES] * RPM for w in speeds])
        difference = np.abs(ours - ref) / ref
        record["agreement"] = {
            "max_relative_frequency_difference": float(difference.max()),
            "speeds_off_by_more_than_1e-6_rpm": [float(v) for v in speeds[difference.max(axis=1) > 1e-6] * RPM],
            "per_speed_modes_max_relative_difference": relative(per_speed, ref),
            "compared": (
                "first 8 lateral whirl speeds, sorted, at each of 31 speeds: campbell()'s tracked branches, and "
                "the modes it tracks (whirl(system, speed).stationary()); ROSS's are its sorted run_modal at each speed"
            ),
        }
    return record


def unbalance(system, ross, repeats):
    import numpy as np

    from rotorsim.analysis.forced import response_sweep

    speeds = np.linspace(0.0, MAX_SPEED_RPM / RPM, 200)
    result, timing = measure(lambda: response_sweep(system, speeds, nodes=OUTPUT_NODES, gravity=(0.0, 0.0)), repeats)
    record = {"rotorsim_call": "response_sweep(system, speeds, nodes=(1, 8), gravity=(0, 0))", **timing, "nodes": {}}
    worst = 0.0
    for j, node in enumerate(OUTPUT_NODES):
        amp = result.unbalance[:, j]
        k = int(np.argmax(amp))
        entry = {"peak_m": float(amp[k]), "peak_speed_rpm": float(speeds[k] * RPM), "at_max_speed_m": float(amp[-1])}
        if ross:
            r = ross["analyses"]["unbalance_response"]["nodes_0based"][f"node{node - 1}"]
            ref = np.array(r["orbit_semi_major_m"])
            entry["max_difference_relative_to_peak"] = float(np.max(np.abs(amp - ref)) / ref.max())
            entry["ross_peak_m"], entry["ross_peak_speed_rpm"] = r["peak_semi_major_m"], r["peak_speed_rpm"]
            worst = max(worst, entry["max_difference_relative_to_peak"])
        record["nodes"][f"node{node}"] = entry
    if ross:
        r = ross["analyses"]["unbalance_response"]
        record["ross_cpu_median_s"] = r["cpu_median_s"]
        record["ross_call"] = r["ross_call"]
        record["agreement"] = {"max_difference_relative_to_peak": worst}
    return record


def _simulate_path(system, kinematics, duration, modes, method, rtol):
    from rotorsim.simulate import Loads, SolverSettings, simulate

    def run():
        return simulate(
            system,
            kinematics,
            duration,
            sample_rate=1000.0,
            modes=modes,
            loads=Loads(gravity=(0.0, 0.0)),
            solver=SolverSettings(method=method, rtol=rtol),
            initial="rest",
            nodes=OUTPUT_NODES,
        )

    return run


def _stepper_path(system, speed0, accel, steps, modes=0, max_substep=None):
    import numpy as np

    from rotorsim.simulate import Loads
    from rotorsim.stepper import RotorStepper

    def run():
        stepper = RotorStepper(
            system, modes=modes, loads=Loads(gravity=(0.0, 0.0)), sensor_nodes=OUTPUT_NODES, max_substep=max_substep
        )
        stepper.reset(speed=speed0, initial="rest", acceleration=accel)
        y, z = np.empty((steps + 1, len(OUTPUT_NODES))), np.empty((steps + 1, len(OUTPUT_NODES)))
        out = stepper.outputs()
        y[0], z[0] = out["y"], out["z"]
        for k in range(steps):
            stepper.step(1e-3, speed=speed0 + accel * k * 1e-3, acceleration=accel)
            out = stepper.outputs()
            y[k + 1], z[k + 1] = out["y"], out["z"]
        return y, z

    return run


def time_response(system, ross, repeats, slow_repeats, radau):
    import numpy as np
    from floor import exact_response

    from rotorsim.profiles import SpeedTable

    speed = MAX_SPEED_RPM / RPM
    samples = 1001
    ref_y, ref_z = exact_response(system, speed, samples, 1e-3, OUTPUT_NODES)
    kin = SpeedTable.constant(speed)
    paths = [
        (
            "RotorStepper, exact transition per 1 ms step, full model",
            _stepper_path(system, speed, 0.0, samples - 1),
            repeats,
            None,
        ),
        (
            "simulate(), full model, default method (auto: exact transition at constant speed)",
            _simulate_path(system, kin, 1.0, 0, "auto", 1e-8),
            repeats,
            None,
        ),
        (
            "simulate(), 10 modes/plane, default method (auto)",
            _simulate_path(system, kin, 1.0, 10, "auto", 1e-8),
            repeats,
            None,
        ),
        (
            "simulate(), full model, DOP853 rtol 1e-8 (solve_ivp forced)",
            _simulate_path(system, kin, 1.0, 0, "DOP853", 1e-8),
            slow_repeats,
            None,
        ),
        (
            "simulate(), 10 modes/plane, DOP853 rtol 1e-8",
            _simulate_path(system, kin, 1.0, 10, "DOP853", 1e-8),
            slow_repeats,
            None,
        ),
    ]
    if radau:
        paths.append(
            ("simulate(), full model, Radau + Jacobian rtol 1e-8", _simulate_path(system, kin, 1.0, 0, "Radau", 1e-8), 1, None)
        )
    rows = []
    for name, run, n, _ in paths:
        result, timing = measure(run, n)
        y, z = result if isinstance(result, tuple) else (result.stationary.y, result.stationary.z)
        row = {"program": "rotorsim", "path": name, **timing, "error": trace_error(y, z, ref_y, ref_z)}
        if not isinstance(result, tuple):
            row["rhs_calls"] = result.info["rhs_calls"]
        rows.append(row)
        progress(f"  time response: {name}: {timing['cpu_median_s']:.3f} s")
    record = {
        "speed_rpm": MAX_SPEED_RPM,
        "duration_s": 1.0,
        "samples": samples,
        "reference": "exact transition (benchmarks/floor.py): z_{k+1} = expm(A h) z_k, state augmented with 1, cos, sin",
        "error_definition": "max over samples of the distance between the orbits / the reference's largest radius, worst node",
        "paths": rows,
        "reference_max_radius_m": [float(v) for v in np.hypot(ref_y, ref_z).max(axis=0)],
    }
    if ross:
        r = ross["analyses"]["time_response"]
        y, z = ross_trace(r["samples_1kHz_default"], samples)
        rows.append(
            {
                "program": "ROSS",
                "path": "run_time_response, lsim (exact for piecewise-linear input), dt 1e-5 s",
                "cpu_median_s": r["default"]["cpu_median_s"],
                "repeats": r["default"]["repeats"],
                "error": trace_error(y, z, ref_y, ref_z),
            }
        )
        newmark_difference = r["max_abs_difference_newmark_vs_lsim_m"]
        rows.append(
            {
                "program": "ROSS",
                "path": "run_time_response, method='newmark', dt 1e-5 s",
                "cpu_median_s": r["newmark"]["cpu_median_s"],
                "repeats": r["newmark"]["repeats"],
                "error": newmark_difference / float(np.hypot(ref_y, ref_z).max()),
                "error_note": "max |Newmark - lsim| over all steps and DOFs (ross_side.py) / the largest radius",
            }
        )
    return record


def run_up(system, ross, repeats, slow_repeats):
    import numpy as np

    from rotorsim.profiles import SpeedTable

    top = MAX_SPEED_RPM / RPM
    accel = top / 2.0
    kin = SpeedTable.ramp(0.0, top, accel)
    t = np.arange(2001) * 1e-3
    speed_rpm = np.minimum(accel * t, top) * RPM
    progress("  run-up reference (full model, DOP853 rtol 1e-11)")
    reference, ref_timing = measure(_simulate_path(system, kin, 2.0, 0, "DOP853", 1e-11), 1)
    ref_y, ref_z = reference.stationary.y, reference.stationary.z
    paths = [
        (
            "simulate(), full model, default method (auto: Magnus maps interpolated in speed), rtol 1e-8",
            _simulate_path(system, kin, 2.0, 0, "auto", 1e-8),
            repeats,
        ),
        (
            "simulate(), 10 modes/plane, default method (auto), rtol 1e-8",
            _simulate_path(system, kin, 2.0, 10, "auto", 1e-8),
            repeats,
        ),
        (
            "simulate(), 10 modes/plane, DOP853 rtol 1e-7 (solve_ivp forced)",
            _simulate_path(system, kin, 2.0, 10, "DOP853", 1e-7),
            slow_repeats,
        ),
        (
            "simulate(), full model, DOP853 rtol 1e-8 (solve_ivp forced)",
            _simulate_path(system, kin, 2.0, 0, "DOP853", 1e-8),
            slow_repeats,
        ),
        (
            "simulate(), full model, Radau + Jacobian rtol 1e-7 (solve_ivp forced)",
            _simulate_path(system, kin, 2.0, 0, "Radau", 1e-7),
            slow_repeats,
        ),
        (
            "RotorStepper, 1 ms steps, full model (Magnus maps interpolated in speed)",
            _stepper_path(system, 0.0, accel, 2000),
            repeats,
        ),
    ]
    rows = []
    for name, run, n in paths:
        result, timing = measure(run, n)
        y, z = result if isinstance(result, tuple) else (result.stationary.y, result.stationary.z)
        row = {
            "program": "rotorsim",
            "path": name,
            **timing,
            "error": trace_error(y, z, ref_y, ref_z),
            "peaks": peaks_of(t, speed_rpm, y, z),
        }
        if not isinstance(result, tuple):
            row["rhs_calls"] = result.info["rhs_calls"]
        rows.append(row)
        progress(f"  run-up: {name}: {timing['cpu_median_s']:.3f} s")
    record = {
        "profile": "0 -> 20000 rpm linearly in 2 s, from rest",
        "reference": {"path": "simulate(), full model, DOP853 rtol 1e-11", **ref_timing, "peaks": reference.peaks()},
        "error_definition": "as for the time response, against the reference",
        "paths": rows,
    }
    if ross:
        r = ross["analyses"]["run_up"]
        y, z = ross_trace(r["samples_1kHz"], 2001)
        rows.append(
            {
                "program": "ROSS",
                "path": "run_time_response(speed array) = Newmark, dt 1e-5 s",
                "cpu_median_s": r["cpu_median_s"],
                "repeats": r["repeats"],
                "error": trace_error(y, z, ref_y, ref_z),
                "peaks": peaks_of(t, speed_rpm, y, z),
            }
        )
        rows.append(
            {
                "program": "ROSS",
                "path": "same, pseudo-modal reduction to 24 modes",
                "cpu_median_s": r["pseudomodal_24"]["cpu_median_s"],
                "repeats": r["pseudomodal_24"]["repeats"],
                "error": None,
                "peaks": [
                    {"node": node + 1, "amplitude_m": p["peak_radius_1kHz_m"], "speed_rpm": p["peak_speed_1kHz_rpm"]}
                    for node, p in ((int(k[4:]), v) for k, v in r["pseudomodal_24"]["peaks"].items())
                ],
            }
        )
        progress("  run-up: ROSS's Omega-dot convention check (independent stationary model)")
        record["ross_convention_check"] = ross_convention_check(system, kin, y, z, ref_y, ref_z)
    return record


def ross_convention_check(system, kin, ross_y, ross_z, ref_y, ref_z):
    """Why ROSS's run-up differs: the sign of its angular-acceleration term Ω̇ Ksdt.

    ROSS's disk has G[α, β] = +Ip, G[β, α] = −Ip and Kdt[β, α] = +Ip.  Lagrange's equations
    with a one-sided kinetic energy (T ∋ c Ω θ̇_β θ_α) give the Ω̇ entry equal to G's entry at
    the same place (H[β, α] = G[β, α]); ROSS's has the opposite sign.  rotorsim's Ω̇ H q
    (rotation-vector convention: H = ½G in the stationary frame for a round rotor) is checked
    against an independent stationary-frame model in the test suite.  Here that independent
    model (tests/stationary_model.py) is integrated with two one-sided Ω̇ terms, the consistent
    sign and ROSS's, and each is compared with ROSS's run-up and with rotorsim's reference
    (rotorsim's ½G matches that reference to ~1e-7: the test suite's check).
    """
    import numpy as np
    from scipy.integrate import solve_ivp

    from tests import stationary_model as sm

    model = sm.build(build_rotor())
    n = model.M.shape[0]
    h = n // 2
    Mi = np.linalg.inv(model.M)
    MiK, MiC, MiG = Mi @ model.K, Mi @ model.C, Mi @ model.G
    accel = kin.speeds[-1] / kin.times[-1]
    rows = [2 * system.station_fe_node[k - 1] for k in OUTPUT_NODES]
    one_sided = np.zeros_like(model.G)
    one_sided[:h, h:] = model.G[:h, h:]
    variants = {
        "one_sided (Lagrange-consistent sign)": one_sided,
        "one_sided_negated (ROSS's Ksdt sign)": -one_sided,
    }
    out = {"model": "tests/stationary_model.py (independent stationary-frame assembly), DOP853 rtol 1e-8"}
    t_eval = np.arange(2001) * 1e-3
    ((iy, iz, mass, ey, ez),) = model.ecc_mass
    Mi_y, Mi_z = Mi[:, iy] * mass, Mi[:, iz] * mass
    for label, H in variants.items():
        MiKH = MiK + accel * (Mi @ H)

        def f(t, x, MiKH=MiKH):
            q, v = x[:n], x[n:]
            speed, theta = accel * t, 0.5 * accel * t * t
            c, s_ = math.cos(theta), math.sin(theta)
            # −m ü of the mass centre R(θ) e (as sm.load): m(Ω² R e − Ω̇ R J e), J e = (−e_z, e_y)
            fy = speed**2 * (c * ey - s_ * ez) - accel * (-c * ez - s_ * ey)
            fz = speed**2 * (s_ * ey + c * ez) - accel * (-s_ * ez + c * ey)
            return np.concatenate([v, fy * Mi_y + fz * Mi_z - (MiC + speed * MiG) @ v - MiKH @ q])

        sol = solve_ivp(f, (0.0, 2.0), np.zeros(2 * n), method="DOP853", rtol=1e-8, atol=1e-15, t_eval=t_eval)
        y = np.column_stack([sol.y[i] for i in rows])
        z = np.column_stack([sol.y[h + i] for i in rows])
        out[label] = {"vs_ross": trace_error(ross_y, ross_z, y, z), "vs_rotorsim_reference": trace_error(y, z, ref_y, ref_z)}
    return out


def cold_start_child():
    """Child process: from the first rotorsim import to the first modal result."""
    c0, w0 = _T_START
    from rotorsim.analysis.modal import whirl

    c1 = time.process_time()
    system = build_system()
    modes = whirl(system, MAX_SPEED_RPM / RPM)
    c2, w2 = time.process_time(), time.perf_counter()
    print(
        COLD_START_MARKER
        + json.dumps(
            {
                "import_cpu_s": c1 - c0,
                "import_to_modal_cpu_s": c2 - c0,
                "import_to_modal_wall_s": w2 - w0,
                "first_whirl_rad_s": float(modes.whirl_speeds[0]),
            }
        )
    )


def cold_start(ross, repeats):
    command = [sys.executable, str(Path(__file__).resolve()), "--cold-start-child"]
    runs = []
    for _ in range(repeats):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        w0 = time.perf_counter()
        done = subprocess.run(command, capture_output=True, text=True, check=True)
        wall = time.perf_counter() - w0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        line = [x for x in done.stdout.splitlines() if x.startswith(COLD_START_MARKER)][-1]
        child = json.loads(line[len(COLD_START_MARKER) :])
        child["process_wall_s"] = wall
        child["process_cpu_s"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        runs.append(child)
    record = {"command": " ".join(Path(c).name if i == 0 else c for i, c in enumerate(command)), "runs": runs}
    for key in ("import_cpu_s", "import_to_modal_cpu_s", "process_cpu_s", "process_wall_s"):
        record[f"{key}_median"] = statistics.median(r[key] for r in runs)
    record["cpu_median_s"] = record["import_to_modal_cpu_s_median"]
    if ross:
        r = ross["analyses"]["cold_start"]
        record["ross_cpu_median_s"] = r["import_to_modal_cpu_s_median"]
        record["ross_process_cpu_s_median"] = r["process_cpu_s_median"]
    return record


# --------------------------------------------------------------------------------------


def progress(message):
    print(f"[vs_ross] {message}", file=sys.stderr, flush=True)


def environment():
    import numpy
    import scipy

    try:
        from threadpoolctl import threadpool_info

        pools = [{"api": p.get("internal_api"), "num_threads": p.get("num_threads")} for p in threadpool_info()]
    except ImportError:
        pools = None
    return {
        "python_version": platform.python_version(),
        "numpy_version": numpy.__version__,
        "scipy_version": scipy.__version__,
        "platform": platform.platform(),
        "processor": peer._cpu_model(),
        "cpu_count": os.cpu_count(),
        "load_average_at_start": os.getloadavg(),
        "threadpools": pools,
        "timer": "time.process_time (CPU of all threads of this process)",
        "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ross-json", default=str(HERE / "ross_results.json"), help="ROSS results of the same run")
    ap.add_argument("--out", default=str(HERE / "vs_ross.json"))
    ap.add_argument("--repeats", type=int, default=5, help="repeats of the fast analyses")
    ap.add_argument("--slow-repeats", type=int, default=3, help="repeats of the time-domain paths and the cold start")
    ap.add_argument("--no-radau", action="store_true", help="leave out the slow full-model Radau constant-speed path")
    ap.add_argument("--cold-start-child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.cold_start_child:
        cold_start_child()
        return
    ross_path = Path(args.ross_json)
    ross = json.loads(ross_path.read_text()) if ross_path.exists() else None
    if ross is None:
        progress(f"no ROSS results at {ross_path}: rotorsim side only")

    build_system()  # the first assembly of a process loads LAPACK routines: not part of the timing
    system, build_timing = measure(build_system, args.repeats)
    out = {
        "environment": environment(),
        "model": {
            "description": "Jei & Lee Table 3 rotor, elements 3 and 4 round (r = 0.1 m), shear factor 7.8/8.8 on all elements",
            "ndof": system.ndof,
            "dof_per_node": 4,
            "unbalance_kg_m": peer.UNBALANCE_MAGNITUDE,
            "output_nodes_1based": list(OUTPUT_NODES),
        },
        "build": {**build_timing, "ross_cpu_median_s": ross["build_rotor"]["cpu_median_s"] if ross else None},
        "ross_environment": ross["environment"] if ross else None,
        "analyses": {},
    }
    a = out["analyses"]
    progress("1 modal")
    a["modal"] = modal(system, ross, args.repeats)
    progress("2 critical speeds")
    a["critical_speeds"] = critical(system, ross, args.repeats)
    progress("3 Campbell")
    a["campbell"] = campbell_row(system, ross, args.repeats)
    progress("4 unbalance response")
    a["unbalance_response"] = unbalance(system, ross, args.repeats)
    progress("5 time response")
    a["time_response"] = time_response(system, ross, args.repeats, args.slow_repeats, not args.no_radau)
    progress("6 run-up")
    a["run_up"] = run_up(system, ross, args.repeats, args.slow_repeats)
    progress("7 cold start")
    a["cold_start"] = cold_start(ross, args.slow_repeats)
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    progress(f"wrote {args.out}")


if __name__ == "__main__":
    main()
