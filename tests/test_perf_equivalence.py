"""The fast paths give the results of the reference paths (regression pins, not references).

The analyses solve dense (LAPACK) for small models and switch to sparse paths for large
ones (rotorsim.analysis._sparse.SPARSE_MIN_DOF): shift-invert Arnoldi/Lanczos for the
lowest modes and critical speeds, sparse LU for the forced response, sparse projections
for the reduced time-domain model.  Each test here forces the sparse path on a model of
80-100 DOFs, small enough for the dense path to be accurate, and compares.

Tolerances: both paths are accurate to ~1e-11 relative here, but the FE matrices span
about twelve decades (translations and rotations, 1e-2 m elements), so round-off is
amplified by the condition of each problem; 1e-9 (eigenvalues, responses) leaves a
margin while catching any wrong mode, missing mode or mis-scaled solve.  Where a test
needs another tolerance it says why.  The full-model coordinates, which need no
projection at all, are pinned exactly.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rotorsim.analysis import _sparse
from rotorsim.analysis.critical import critical_speeds, lowest_critical_speeds
from rotorsim.analysis.forced import response_sweep
from rotorsim.analysis.modal import campbell, lowest_modes, lowest_undamped_whirl, undamped_whirl, whirl
from rotorsim.analysis.reduction import modal_basis
from rotorsim.assembly import assemble
from rotorsim.model import Bearing
from rotorsim.profiles import SpeedTable
from rotorsim.simulate import Loads, SolverSettings, simulate
from rotorsim.timedomain.equations import Coordinates

from .conftest import RPM


def _subdivided(rotor, k):
    return dataclasses.replace(rotor, elements=tuple(dataclasses.replace(e, subdivisions=k) for e in rotor.elements))


@pytest.fixture(scope="module")
def general_fine(general_scenario):
    """Table 3 rotor, every element in 3 (22 finite elements, 92 DOFs), unbalance on disk 1."""
    rotor = _subdivided(general_scenario.rotor, 3)
    disks = (dataclasses.replace(rotor.disks[0], eccentricity=(1e-5, 0.0)), *rotor.disks[1:])
    return assemble(dataclasses.replace(rotor, disks=disks))


@pytest.fixture(scope="module")
def uniform_fine(uniform_scenario):
    """Uniform asymmetric shaft in 20 elements (84 DOFs), damped bearings, eccentric along Y."""
    rotor = uniform_scenario.rotor
    elements = tuple(dataclasses.replace(e, subdivisions=4, eccentricity=(1e-5, 0.0, 1e-5, 0.0)) for e in rotor.elements)
    bearings = tuple(Bearing.isotropic(b.node, b.kyy, 1800.0) for b in rotor.bearings)
    return assemble(dataclasses.replace(rotor, elements=elements, bearings=bearings))


@pytest.fixture
def sparse_everywhere(monkeypatch):
    monkeypatch.setattr(_sparse, "SPARSE_MIN_DOF", 0)


def _same_modes(a, b, rtol=1e-9):
    np.testing.assert_allclose(b.eigenvalues, a.eigenvalues, rtol=rtol)
    np.testing.assert_allclose(b.forward_relative, a.forward_relative, atol=1e-7)
    mac = np.abs(np.sum(a.shapes.conj() * b.shapes, axis=0)) ** 2  # unit-norm shapes
    np.testing.assert_allclose(mac, 1.0, atol=1e-9)


@pytest.mark.parametrize("speed_rpm", [0.0, 7000.0, 20000.0])
def test_lowest_modes_sparse_matches_dense_general_rotor(general_fine, speed_rpm):
    dense = lowest_modes(general_fine, speed_rpm / RPM, 12, method="dense")
    _same_modes(dense, lowest_modes(general_fine, speed_rpm / RPM, 12, method="sparse"))
    # "dense" is whirl() itself, cut to the first 12
    np.testing.assert_array_equal(dense.eigenvalues, whirl(general_fine, speed_rpm / RPM).eigenvalues[:12])


@pytest.mark.parametrize("speed_rpm", [500.0, 10000.0, 15000.0])
def test_lowest_modes_sparse_matches_dense_uniform_shaft(uniform_fine, speed_rpm):
    dense = lowest_modes(uniform_fine, speed_rpm / RPM, 12, method="dense")
    _same_modes(dense, lowest_modes(uniform_fine, speed_rpm / RPM, 12, method="sparse"))


def test_lowest_modes_keeps_the_real_roots_of_the_divergence_band(uniform_fine):
    """Between the first two critical speeds (4368 .. 4724 rpm) the shaft diverges: real roots."""
    speed = 4500.0 / RPM
    dense = lowest_modes(uniform_fine, speed, 10, include_real=True, method="dense")
    sparse = lowest_modes(uniform_fine, speed, 10, include_real=True, method="sparse")
    assert np.sum(dense.eigenvalues.imag == 0) == 2 == np.sum(sparse.eigenvalues.imag == 0)
    # the two real roots tie at ω_r = 0, so their order is the solver's: compare as sets.  The
    # band's roots are ~10 1/s where whirl speeds are ~500 rad/s: relative 1e-8 is the same accuracy
    np.testing.assert_allclose(np.sort_complex(sparse.eigenvalues), np.sort_complex(dense.eigenvalues), rtol=1e-8)


def test_campbell_sparse_matches_dense(uniform_fine, monkeypatch):
    speeds = np.linspace(0.0, 15000.0, 11) / RPM
    dense = campbell(uniform_fine, speeds, n_modes=6)
    monkeypatch.setattr(_sparse, "SPARSE_MIN_DOF", 0)
    sparse = campbell(uniform_fine, speeds, n_modes=6)
    for key in ("stationary_rad_s", "rotating_rad_s"):
        np.testing.assert_allclose(sparse[key], dense[key], rtol=1e-8)


@pytest.mark.parametrize("whirl_ratio", [0.0, 0.5, 2.0])
def test_lowest_undamped_whirl_sparse_matches_dense(general_fine, uniform_fine, whirl_ratio):
    for system in (general_fine, uniform_fine):
        dense = undamped_whirl(system, whirl_ratio)[:8]
        np.testing.assert_allclose(lowest_undamped_whirl(system, whirl_ratio, 8, method="sparse"), dense, rtol=1e-9)


def test_lowest_critical_speeds(general_fine):
    np.testing.assert_allclose(
        lowest_critical_speeds(general_fine, 6, method="sparse"), critical_speeds(general_fine)[:6], rtol=1e-9
    )
    np.testing.assert_array_equal(lowest_critical_speeds(general_fine, 6, method="dense"), critical_speeds(general_fine)[:6])


def test_response_sweep_sparse_matches_dense(general_fine, monkeypatch):
    speeds = np.linspace(100.0, 20000.0, 40) / RPM
    dense = response_sweep(general_fine, speeds)
    monkeypatch.setattr(_sparse, "SPARSE_MIN_DOF", 0)
    sparse = response_sweep(general_fine, speeds)

    def close(b, a, name):
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-9 * np.max(np.abs(a)) if np.any(a) else 0.0, err_msg=name)

    for field in dataclasses.fields(dense):
        a, b = getattr(dense, field.name), getattr(sparse, field.name)
        if field.name in ("nodes", "unbalance_phase", "gravity_2x_phase"):
            continue
        if isinstance(a, dict):  # the orders' complex amplitudes
            assert a.keys() == b.keys(), field.name
            for order in a:
                close(b[order], a[order], f"{field.name}[{order}]")
        elif isinstance(a, np.ndarray):
            close(b, a, field.name)
        else:
            assert a == b, field.name  # method, convergence, harmonics
    for name in ("unbalance_phase", "gravity_2x_phase"):  # angles: compared where they do not wrap
        a, b = getattr(dense, name), getattr(sparse, name)
        np.testing.assert_allclose(np.cos(b), np.cos(a), atol=1e-9, err_msg=name)
        np.testing.assert_allclose(np.sin(b), np.sin(a), atol=1e-9, err_msg=name)


def test_weightless_sweep_skips_only_zero_columns(general_fine):
    speeds = np.linspace(100.0, 20000.0, 20) / RPM
    with_gravity = response_sweep(general_fine, speeds)
    weightless = response_sweep(general_fine, speeds, gravity=(0.0, 0.0))
    np.testing.assert_array_equal(weightless.unbalance, with_gravity.unbalance)
    for name in ("gravity_static_y", "gravity_static_z", "gravity_2x", "gravity_rotating_y", "gravity_rotating_z"):
        assert not np.any(getattr(weightless, name))


@pytest.mark.parametrize("speed_rpm", [0.0, 4500.0, 15000.0])
def test_modal_basis_sparse_matches_dense(uniform_fine, monkeypatch, speed_rpm):
    speed = speed_rpm / RPM
    dense = modal_basis(uniform_fine, speed, 8)
    monkeypatch.setattr(_sparse, "SPARSE_MIN_DOF", 0)
    sparse = modal_basis(uniform_fine, speed, 8)
    M = uniform_fine.M
    # the same M-orthonormal vectors, up to the sign LAPACK and ARPACK each choose
    np.testing.assert_allclose(np.abs(np.diag(dense.T @ M @ sparse)), 1.0, atol=1e-10)
    np.testing.assert_allclose(sparse.T @ M @ sparse, np.eye(16), atol=1e-10)


def test_modal_basis_refuses_a_dense_fallback_that_cannot_fit(uniform_fine, monkeypatch):
    """Where the sparse path cannot confirm its modes (round-off of a 20000-element mesh did that
    once, before the deeper shifts), a model too large to solve densely gets a clear error, not
    a 48 GiB allocation (here the limit is lowered to this model)."""
    from rotorsim.analysis import reduction

    monkeypatch.setattr(reduction, "DENSE_MAX_DOF", uniform_fine.ndof - 1)
    monkeypatch.setattr(reduction, "_sparse_plane_bases", lambda *a: None)
    with pytest.raises(ValueError, match=r"could not confirm the lowest 8 modes.*GiB; a coarser mesh"):
        modal_basis(uniform_fine, 100.0, 8)


def test_full_model_coordinates_are_the_system_matrices(general_fine):
    """Without a basis the coordinates skip the projection Pᵀ A P with P = I: exactly the same."""
    c = Coordinates(general_fine, None, 0.0)
    P = np.eye(general_fine.ndof)
    for name in "MCGKDNH":
        np.testing.assert_array_equal(getattr(c, name), P.T @ getattr(general_fine, name) @ P)
    np.testing.assert_array_equal(c.loads, np.column_stack([general_fine.U, general_fine.V, general_fine.L_Y, general_fine.L_Z]))
    assert c.residual is None


def test_sparse_reduced_coordinates_match_dense(uniform_fine, monkeypatch):
    speed = 12000.0 / RPM
    basis = modal_basis(uniform_fine, speed, 8)
    dense = Coordinates(uniform_fine, basis, speed)
    monkeypatch.setattr(_sparse, "SPARSE_MIN_DOF", 0)
    sparse = Coordinates(uniform_fine, basis, speed)
    for name in ("M", "C", "G", "K", "D", "N", "H", "loads", "MK", "MD", "MN", "MH", "MC", "MG", "Mloads"):
        a, b = getattr(dense, name), getattr(sparse, name)
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-12 * np.max(np.abs(a)), err_msg=name)
    # The residual flexibility is a difference of two static responses of size K⁻¹L: compare on that scale.
    static = np.linalg.solve(
        uniform_fine.stiffness(speed), np.column_stack([uniform_fine.U, uniform_fine.V, uniform_fine.L_Y, uniform_fine.L_Z])
    )
    np.testing.assert_allclose(sparse.residual, dense.residual, rtol=0, atol=1e-10 * np.max(np.abs(static)))


def test_sparse_reduced_run_up_matches_dense(uniform_fine, monkeypatch):
    kin = SpeedTable.ramp(0.0, 6000.0 / RPM, 6000.0 / RPM / 0.3)
    # A tight tolerance, so that the integrator takes the same steps on both paths (the bases
    # differ in the signs LAPACK and ARPACK give their vectors, hence in round-off).
    settings = {"sample_rate": 2000.0, "modes": 8, "loads": Loads(), "solver": SolverSettings(rtol=1e-11), "initial": "sag"}
    dense = simulate(uniform_fine, kin, 0.3, **settings)
    monkeypatch.setattr(_sparse, "SPARSE_MIN_DOF", 0)
    sparse = simulate(uniform_fine, kin, 0.3, **settings)
    scale = np.max(dense.stationary.radius())
    np.testing.assert_allclose(sparse.stationary.y, dense.stationary.y, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(sparse.stationary.z, dense.stationary.z, rtol=0, atol=1e-9 * scale)
