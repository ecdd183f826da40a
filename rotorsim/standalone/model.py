"""The model data a standalone FMU compiles in: one function, :func:`model_data`.

Everything the C engine needs comes from here: the full system's matrices of Eq. (25)
with the time-varying-speed terms of the time-domain core (:mod:`rotorsim.timedomain`:
M, C, G, K, D, N, H; the loads U, V, L_Y, L_Z), the DOFs of the force inputs, sensors and
bearings, the bearings' stationary coefficients, the polar inertia and the reduced model's
refresh rule.  The C engine builds the integrated coordinates from them (the Sec. 4 basis,
its projections premultiplied by M⁻¹ and the static-correction residual, as
:class:`rotorsim.timedomain.equations.Coordinates`) at the instants ``simulate()`` does, so
the basis follows the speed at run time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Largest system the standalone FMU embeds (dense matrices in the C sources).
MAX_DOF = 256
#: Longest Magnus sub-step of the C engine's tabulated transitions (s), reduced and full model:
#: fixed sub-steps (the Python stepper controls its sub-steps by the error instead).  At 0.5 ms
#: the reduced torque run-up was 1.9e-7 off the stepper (which is 2e-8 off DOP853 at rtol 1e-12);
#: at 0.25 ms it is within the 1e-7 of tests/test_standalone_fmu.py.
MAX_SUBSTEP_REDUCED = 2.5e-4
MAX_SUBSTEP_FULL = 2.5e-4


@dataclass(frozen=True)
class ModelData:
    """Arrays in SI units; DOF indices are 0-based system indices."""

    title: str
    M: np.ndarray
    C: np.ndarray
    G: np.ndarray
    K: np.ndarray
    D: np.ndarray
    N: np.ndarray
    H: np.ndarray
    U: np.ndarray
    V: np.ndarray
    L_Y: np.ndarray
    L_Z: np.ndarray
    force_dofs: np.ndarray  # (n_force, 2): (Y, Z) of each force node
    sensor_dofs: np.ndarray  # (n_sensor, 2)
    bearing_dofs: np.ndarray  # (n_bearing, 2)
    bearing_K: np.ndarray  # (n_bearing, 2, 2) stationary stiffness (N/m)
    bearing_C: np.ndarray  # (n_bearing, 2, 2) stationary damping (N s/m)
    polar_inertia: float
    gravity: tuple[float, float]
    drive: str
    refresh: float  # basis refreshed when |Ω − Ω_b| > refresh · max(|Ω_b|, refresh_floor)
    refresh_floor: float  # rad/s
    refresh_interval: float  # s between the checks
    max_substep_reduced: float  # s, Magnus sub-steps of the tabulated transitions
    max_substep_full: float

    @property
    def ndof(self) -> int:
        return self.M.shape[0]


def model_data(scenario, spec: dict) -> ModelData:
    """The compiled model of ``scenario`` for the FMU interface ``spec``.

    Parameters
    ----------
    scenario : rotorsim.scenario.Scenario
    spec : dict
        :func:`rotorsim.fmubuild.interface` of the scenario: ``drive``, ``sensor_nodes``,
        ``force_nodes``, ``bearing_nodes`` are used here.

    Raises
    ------
    ValueError
        For what the compiled model does not support (anisotropic bearings, more than
        :data:`MAX_DOF` DOFs), naming the scenario file.
    """
    from ..assembly import assemble
    from ..elements.bearing import stationary_coefficients
    from ..timedomain.model import REFRESH, REFRESH_FLOOR
    from ..timedomain.settings import SolverSettings

    system = assemble(scenario.rotor)
    where = str(scenario.path) if scenario.path else "<scenario>"
    aniso = [b.node for b in system.bearings if not b.is_isotropic]
    if aniso:
        raise ValueError(
            f"{where}: bearings at nodes {aniso} are anisotropic: their rotating-frame coefficients are periodic, which "
            "the standalone FMU's transitions do not cover; build the pythonfmu FMU (rotorsim fmu without --standalone)"
        )
    if system.pedestals:
        raise ValueError(
            f"{where}: pedestals (at nodes {[p.node for p in system.pedestals]}) are not in the standalone FMU yet; use simulate"
        )
    if system.ndof > MAX_DOF:
        raise ValueError(
            f"{where}: the rotor has {system.ndof} DOFs; the standalone FMU embeds dense matrices up to {MAX_DOF} DOFs "
            "(use fewer elements, or the pythonfmu FMU)"
        )
    bearing_nodes = tuple(b.node for b in system.bearings)
    if tuple(spec["bearing_nodes"]) != bearing_nodes:
        raise ValueError(f"{where}: the interface lists bearings at {spec['bearing_nodes']}, the rotor has {bearing_nodes}")
    coeffs = [stationary_coefficients(b) for b in system.bearings]
    # The time-domain core's defaults, so that both FMUs and simulate() refresh the basis alike
    # (the stepper checks the basis every solver segment, as simulate() does).
    return ModelData(
        title=scenario.title,
        **{k: np.array(getattr(system, k), dtype=float) for k in ("M", "C", "G", "K", "D", "N", "H", "U", "V", "L_Y", "L_Z")},
        force_dofs=np.array([system.user_node_dofs(k)[[0, 2]] for k in spec["force_nodes"]], dtype=int).reshape(-1, 2),
        sensor_dofs=np.array([system.user_node_dofs(k)[[0, 2]] for k in spec["sensor_nodes"]], dtype=int).reshape(-1, 2),
        bearing_dofs=np.array([np.asarray(d)[:2] for d in system.bearing_dofs], dtype=int).reshape(-1, 2),
        bearing_K=np.array([k for k, _ in coeffs], dtype=float).reshape(-1, 2, 2),
        bearing_C=np.array([c for _, c in coeffs], dtype=float).reshape(-1, 2, 2),
        polar_inertia=float(system.polar_inertia),
        gravity=tuple(float(g) for g in scenario.gravity),
        drive=spec["drive"],
        refresh=float(REFRESH),
        refresh_floor=float(REFRESH_FLOOR),
        refresh_interval=float(SolverSettings().segment),
        max_substep_reduced=MAX_SUBSTEP_REDUCED,
        max_substep_full=MAX_SUBSTEP_FULL,
    )
