"""Invariants of the assembled matrices (Eq. 25), and frame equivalence of the eigenvalues.

- M, K, N symmetric; G skew; M positive definite (exact identities: round-off tolerance).
- θ = 90° swaps the principal planes (Eq. B-3).
- An axisymmetric rotor's rotating-frame eigenvalues equal those of an independently
  assembled stationary-frame model (``stationary_model.py``, printed App. B matrices)
  shifted by ±jΩ (Eq. 29).
"""

import dataclasses

import numpy as np
import pytest

from rotorsim.analysis.modal import state_eigenvalues
from rotorsim.assembly import assemble
from rotorsim.elements.shaft import shaft_matrices
from rotorsim.model import Bearing, Disk, ModelOptions, Rotor, ShaftElement

from . import stationary_model as sm
from .conftest import RPM, STEEL


def rel(a):
    return 1e-12 * np.abs(a).max()


@pytest.mark.parametrize("name", ["uniform_system", "general_system"])
def test_symmetry_and_skewness(request, name):
    s = request.getfixturevalue(name)
    for A in (s.M, s.K, s.N):
        np.testing.assert_allclose(A, A.T, atol=rel(A))
    np.testing.assert_allclose(s.G, -s.G.T, atol=rel(s.G))
    assert np.all(np.linalg.eigvalsh(s.M) > 0)


def test_principal_angle_90_swaps_planes():
    a = ShaftElement(0.44, 0.0314159, 6.545e-5, 9.163e-5, STEEL, 0.85, principal_angle=np.pi / 2)
    b = dataclasses.replace(a, Iy=a.Iz, Iz=a.Iy, principal_angle=0.0)
    ma, mb = shaft_matrices(a), shaft_matrices(b)
    for k in ("M", "K", "N"):
        np.testing.assert_allclose(getattr(ma, k), getattr(mb, k), atol=1e-9 * np.abs(getattr(mb, k)).max())


def test_principal_angle_keeps_matrices_symmetric_and_rotates_critical_speeds(general_scenario):
    """A rotated principal axis in both asymmetric elements together is a change of R's origin
    angle: the critical speeds do not change (invariant)."""
    rotor = general_scenario.rotor
    turned = tuple(dataclasses.replace(e, principal_angle=0.7) if e.Iy != e.Iz else e for e in rotor.elements)
    s0, s1 = assemble(rotor), assemble(dataclasses.replace(rotor, elements=turned))
    np.testing.assert_allclose(s1.K, s1.K.T, atol=rel(s1.K))
    from rotorsim.analysis.critical import critical_speeds

    np.testing.assert_allclose(critical_speeds(s1)[:8], critical_speeds(s0)[:8], rtol=1e-9)


def axisymmetric_rotor(shear=True):
    el = lambda L, r: ShaftElement.round(L, r, STEEL)  # noqa: E731
    elements = (el(0.26, 0.05), el(0.2, 0.05), el(0.44, 0.06), el(0.44, 0.06), el(0.2, 0.075), el(0.16, 0.05), el(0.3, 0.05))
    disks = (Disk(1, 196.2, 3.9237, 2.6158, 2.6158, 0.0, (1e-5, 0.0)), Disk(8, 55.18, 0.6207, 0.3564, 0.3564, 0.0, (0.0, 2e-5)))
    bearings = (Bearing.isotropic(2, 0.33e8, 0.18e4, 1e6, 50.0), Bearing.isotropic(7, 0.33e8, 0.18e4))
    return Rotor(elements, disks, bearings, ModelOptions(shear=shear))


@pytest.mark.parametrize("speed_rpm", [0.0, 7000.0, 20000.0])
def test_axisymmetric_rotating_equals_stationary_shifted(speed_rpm):
    rotor = axisymmetric_rotor()
    speed = speed_rpm / RPM
    lam_r, _ = state_eigenvalues(assemble(rotor), speed)
    lam_s = np.linalg.eigvals(sm.state_matrix(sm.build(rotor), speed))
    scale = np.abs(lam_s).max()
    # Every stationary root appears in R shifted by −jΩ or +jΩ, and vice versa.
    d_sr = np.array([min(np.abs(lam_r - (x - 1j * speed)).min(), np.abs(lam_r - (x + 1j * speed)).min()) for x in lam_s])
    d_rs = np.array([min(np.abs(lam_s - (x + 1j * speed)).min(), np.abs(lam_s - (x - 1j * speed)).min()) for x in lam_r])
    # Compare the physically relevant part of the spectrum (roots below 1e5 rad/s) tightly.
    low = np.abs(lam_s) < 1e5
    assert d_sr[low].max() < 1e-7 * 1e5
    assert d_rs.max() < 1e-6 * scale
