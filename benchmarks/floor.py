"""The floor of a constant-speed time response: one matrix-vector product per output sample.

At constant spin speed (no Ω̇) and isotropic bearings the rotating-frame equation of
motion is linear with constant coefficients, and its loads are constant (unbalance,
Ω²U) or turn once per revolution in R (gravity).  With the state augmented by a
constant and the oscillator (cos θ, sin θ), whose own equation is linear
(d/dt cos θ = −Ω sin θ, d/dt sin θ = Ω cos θ), the whole system is

    z' = 𝒜 z,   z = (q̇, q, 1, cos θ, sin θ),

and sampling it every h seconds is exact:  z_{k+1} = Φ z_k  with Φ = expm(𝒜 h)
computed once.  No integrator can produce the same samples with less work than this
loop, so its cost is the floor each time-domain path is measured against.

This script measures that floor for the samples of the 1 s constant-speed run of
benchmarks/vs_ross.py (1001 samples at 1 kHz, Table 3 rotor with elements 3 and 4
round, 20000 rpm, unbalance 1e-4 kg m at node 1, no gravity, from rest) and, from
vs_ross.json, how far each time-domain path (ours and ROSS's) is from it.

    python benchmarks/floor.py [--vs-ross benchmarks/vs_ross.json] [--out benchmarks/floor.json]

CPU times are time.process_time() medians; BLAS runs on one thread (as in
vs_ross.py and ross_side.py).
"""

from __future__ import annotations

import os

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rotorsim.system import System  # noqa: E402


def augmented_matrix(system: System, speed: float, unbalance: float = 1.0, gravity=(0.0, 0.0)) -> np.ndarray:
    """𝒜 of z' = 𝒜 z for z = (q̇, q, 1, cos θ, sin θ) at constant spin speed Ω (rad/s).

    The unbalance load Ω² U is constant in R; gravity (g_y, g_z), stationary, enters R as
    g_Y = g_y cos θ + g_z sin θ and g_Z = −g_y sin θ + g_z cos θ (Eqs. 4, 37).
    """
    system.require_isotropic("the exact constant-speed transition")
    n = system.ndof
    Mi = np.linalg.inv(system.M)
    gy, gz = gravity
    A = np.zeros((2 * n + 3, 2 * n + 3))
    A[: 2 * n, : 2 * n] = system.state_matrix(speed)
    A[:n, 2 * n] = Mi @ (unbalance * speed**2 * system.U)
    A[:n, 2 * n + 1] = Mi @ (gy * system.L_Y + gz * system.L_Z)  # × cos θ
    A[:n, 2 * n + 2] = Mi @ (gz * system.L_Y - gy * system.L_Z)  # × sin θ
    A[2 * n + 1, 2 * n + 2] = -speed
    A[2 * n + 2, 2 * n + 1] = speed
    return A


def initial_state(system: System, angle: float = 0.0, q0=None, v0=None) -> np.ndarray:
    """z_0 from the rotating-frame (q, q̇) (default at rest) and the spin angle θ_0."""
    n = system.ndof
    z = np.zeros(2 * n + 3)
    if v0 is not None:
        z[:n] = v0
    if q0 is not None:
        z[n : 2 * n] = q0
    z[2 * n :] = (1.0, math.cos(angle), math.sin(angle))
    return z


def transition_loop(Phi: np.ndarray, z0: np.ndarray, samples: int) -> np.ndarray:
    """The floor: z_{k+1} = Φ z_k, every state kept; returns (samples, len(z0))."""
    Z = np.empty((samples, z0.size))
    z = z0
    for k in range(samples):
        Z[k] = z
        z = Phi @ z
    return Z


def stationary_outputs(system: System, Z: np.ndarray, nodes) -> tuple[np.ndarray, np.ndarray]:
    """Stationary-frame (y, z) of the user nodes from the states: (samples, nodes) each."""
    n = system.ndof
    idx = np.array([system.user_node_dofs(k) for k in nodes])
    q = Z[:, n : 2 * n]
    Y, Zr = q[:, idx[:, 0]], q[:, idx[:, 2]]
    c, s = Z[:, 2 * n + 1 : 2 * n + 2], Z[:, 2 * n + 2 : 2 * n + 3]
    return c * Y - s * Zr, s * Y + c * Zr


def exact_response(system: System, speed: float, samples: int, h: float, nodes, angle: float = 0.0, **loads):
    """Exact samples of the constant-speed response from rest: stationary (y, z) at the nodes."""
    Phi = scipy.linalg.expm(augmented_matrix(system, speed, **loads) * h)
    Z = transition_loop(Phi, initial_state(system, angle), samples)
    return stationary_outputs(system, Z, nodes)


def measure_floor(system: System, speed: float, samples: int, h: float, nodes, repeats: int) -> dict:
    """CPU of the three parts of the exact path: build 𝒜 and Φ, the loop, the output map."""
    setup, loop, output = [], [], []
    for _ in range(repeats):
        t0 = time.process_time()
        Phi = scipy.linalg.expm(augmented_matrix(system, speed) * h)
        z0 = initial_state(system)
        t1 = time.process_time()
        Z = transition_loop(Phi, z0, samples)
        t2 = time.process_time()
        y, z = stationary_outputs(system, Z, nodes)
        t3 = time.process_time()
        setup.append(t1 - t0)
        loop.append(t2 - t1)
        output.append(t3 - t2)
    loop_s = statistics.median(loop)
    return {
        "state_size": int(Phi.shape[0]),
        "samples": samples,
        "step_s": h,
        "repeats": repeats,
        "setup_cpu_median_s": statistics.median(setup),
        "loop_cpu_median_s": loop_s,
        "output_cpu_median_s": statistics.median(output),
        "per_sample_us": 1e6 * loop_s / samples,
        "total_cpu_median_s": statistics.median(setup) + loop_s + statistics.median(output),
        "last_sample_node1_y_m": float(y[-1, 0]),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vs-ross", default=str(ROOT / "benchmarks" / "vs_ross.json"), help="our and ROSS's path timings")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "floor.json"))
    ap.add_argument("--repeats", type=int, default=21)
    args = ap.parse_args(argv)

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from vs_ross import MAX_SPEED_RPM, OUTPUT_NODES, build_system

    system = build_system()
    speed = MAX_SPEED_RPM * math.pi / 30
    floor = measure_floor(system, speed, 1001, 1e-3, OUTPUT_NODES, args.repeats)
    floor["run_up_samples"] = 2001
    floor["run_up_loop_equivalent_s"] = floor["per_sample_us"] * 1e-6 * 2001
    out = {"floor": floor, "paths": []}
    path = Path(args.vs_ross)
    if path.exists():
        vs = json.loads(path.read_text())
        for key, base in (("time_response", floor["loop_cpu_median_s"]), ("run_up", floor["run_up_loop_equivalent_s"])):
            for row in vs["analyses"][key]["paths"]:
                out["paths"].append(
                    {
                        "analysis": key,
                        "program": row["program"],
                        "path": row["path"],
                        "cpu_median_s": row["cpu_median_s"],
                        "error": row.get("error"),
                        "ratio_to_floor_loop": row["cpu_median_s"] / base,
                        "ratio_to_floor_total": (
                            row["cpu_median_s"] / floor["total_cpu_median_s"] if key == "time_response" else None
                        ),
                    }
                )
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(
        f"floor: {floor['state_size']} states, {floor['samples']} samples: loop {floor['loop_cpu_median_s'] * 1e3:.2f} ms "
        f"({floor['per_sample_us']:.2f} us/sample), setup {floor['setup_cpu_median_s'] * 1e3:.2f} ms"
    )
    for row in out["paths"]:
        print(f"  {row['analysis']:14s} {row['program']:8s} {row['path']:55s} {row['ratio_to_floor_loop']:10.1f} x")


if __name__ == "__main__":
    main()
