"""Reference: closed forms of simple rotors, against the FE model built from near-massless
shafts (see ``conftest.jeffcott``).

- Jeffcott rotor with unequal stiffnesses k_Y < k_Z: the undamped rotor is unstable exactly
  between the critical speeds √(k_Y/m) and √(k_Z/m); damping narrows the band.  The damped
  band edges come from the 2-DOF rotating-frame equations written out here by hand.
- Internal viscous damping c_i = η_v k with external c_e: unstable above Ω = ω_n (1 + c_e/c_i).
- A rigid disk on a stiff shaft between two bearings: forward/backward conical whirl from
  Id ω² ∓ Ip Ω ω − k_θ = 0, and translational ω = √(2k/m) (Eq. 29 for the frame).
- Unbalance response of the symmetric Jeffcott rotor: |m e Ω² / (k − mΩ² + j c Ω)|.
- Gravity response of the asymmetric Jeffcott rotor, 1× in R: closed-form 2×2 harmonic
  balance; its resonance Ω² = k_Y k_Z / (2m(k_Y + k_Z)) is near half the critical speed.

The shaft's own mass (6e-7 of the disk) shifts these by about 3e-7; tolerances 1e-4.
"""

import math

import numpy as np
import pytest

from rotorsim.analysis.critical import critical_speeds
from rotorsim.analysis.forced import gravity_response, response_sweep
from rotorsim.analysis.modal import state_eigenvalues, undamped_whirl, whirl
from rotorsim.analysis.stability import stability_map
from rotorsim.assembly import assemble
from rotorsim.model import Bearing, Disk, Material, ModelOptions, Rotor, ShaftElement

from .conftest import jeffcott

M = 10.0


def test_jeffcott_critical_speeds_and_undamped_band():
    system, (kY, kZ) = jeffcott(1.0e6, 1.3e6, M)
    crit = critical_speeds(system)[:2]
    np.testing.assert_allclose(crit, np.sqrt([kY / M, kZ / M]), rtol=1e-4)
    band = stability_map(system, np.linspace(0.5 * crit[0], 1.5 * crit[1], 41))["regions_rad_s"]
    assert len(band) == 1
    np.testing.assert_allclose(band[0], crit, rtol=1e-4)


def jeffcott_growth(kY, kZ, m, c, speed):
    """Largest Re λ of the rotating-frame Jeffcott rotor with stationary damping c (by hand)."""
    Mm = np.diag([m, m])
    Cm = np.array([[c, -2 * m * speed], [2 * m * speed, c]])
    Km = np.array([[kY - m * speed**2, -c * speed], [c * speed, kZ - m * speed**2]])
    A = np.block([[-np.linalg.solve(Mm, Cm), -np.linalg.solve(Mm, Km)], [np.eye(2), np.zeros((2, 2))]])
    return np.linalg.eigvals(A).real.max()


def test_jeffcott_band_narrowed_by_external_damping():
    c = 200.0
    system, (kY, kZ) = jeffcott(1.0e6, 1.3e6, M, disk_c=c)
    speeds = np.linspace(300.0, 370.0, 36)
    # The shaft's own (near-massless, undamped) modes sit at Re λ = 0: compare the disk's roots.
    low = lambda s: (lambda lam: lam[np.abs(lam) < 1e4].real.max())(state_eigenvalues(system, s)[0])  # noqa: E731
    ours = np.array([low(s) for s in speeds])
    ref = np.array([jeffcott_growth(kY, kZ, M, c, s) for s in speeds])
    # 2e-3 1/s: next to a band edge the root goes as √(Ω − Ω_edge), so the shaft's 3e-7 shift
    # of the edge moves it by up to ~1e-3 1/s; elsewhere the agreement is 1e-5.
    np.testing.assert_allclose(ours, ref, atol=2e-3)
    undamped = stability_map(jeffcott(1.0e6, 1.3e6, M)[0], speeds)["regions_rad_s"][0]
    damped = stability_map(system, speeds)["regions_rad_s"][0]
    assert undamped[0] < damped[0] < damped[1] < undamped[1]


def test_internal_damping_instability_threshold():
    k, eta, ce = 1.0e6, 2e-4, 100.0
    system, (kY, _) = jeffcott(k, k, M, disk_c=ce, internal_viscous=eta, bearing_k=1e11)
    wn = math.sqrt(kY / M)
    threshold = wn * (1 + ce / (eta * k))
    speeds = np.linspace(0.5 * threshold, 1.5 * threshold, 21)
    regions = stability_map(system, speeds)["regions_rad_s"]
    assert len(regions) == 1
    assert regions[0][0] == pytest.approx(threshold, rel=2e-3)
    assert regions[0][1] == pytest.approx(speeds[-1])


def rigid_disk_rotor(Ip=0.5, Id=0.3, m=20.0, k=1e6, span=0.4):
    mat = Material("stiff", 2e13, 0.1, 0.3)
    el = ShaftElement(span / 2, 1e-2, 1e-5, 1e-5, mat, 0.9)
    rotor = Rotor((el, el), (Disk(2, m, Ip, Id, Id),), (Bearing.isotropic(1, k), Bearing.isotropic(3, k)), ModelOptions())
    return assemble(rotor)


@pytest.mark.parametrize("speed_rpm", [0.0, 3000.0, 12000.0])
def test_rigid_disk_forward_backward_whirl(speed_rpm):
    Ip, Id, m, k, span = 0.5, 0.3, 20.0, 1e6, 0.4
    speed = speed_rpm * math.pi / 30
    st = whirl(rigid_disk_rotor(Ip, Id, m, k, span), speed).stationary()
    k_theta = 2 * k * (span / 2) ** 2
    fwd = (Ip * speed + math.sqrt((Ip * speed) ** 2 + 4 * Id * k_theta)) / (2 * Id)
    bwd = (-Ip * speed + math.sqrt((Ip * speed) ** 2 + 4 * Id * k_theta)) / (2 * Id)
    trans = math.sqrt(2 * k / m)
    w, forward = st.whirl_speeds[:4], st.forward[:4]
    expected = sorted([(trans, True), (trans, False), (fwd, True), (bwd, False)])
    got = sorted(zip(w, forward))
    np.testing.assert_allclose([g[0] for g in got], [e[0] for e in expected], rtol=1e-4)
    if speed > 0:
        # Direction of the conical pair: the higher one whirls forward.
        conical = [g for g in got if abs(g[0] - trans) > 1e-3 * trans]
        assert conical[-1][1] and not conical[0][1]


def test_unbalance_response_of_jeffcott():
    e, c, k = 1e-4, 300.0, 1.0e6
    system, (kY, _) = jeffcott(k, k, M, disk_c=c, eccentricity=(e, 0.0))
    speeds = np.linspace(100, 600, 26)
    resp = response_sweep(system, speeds, nodes=[2])
    ref = np.abs(M * e * speeds**2 / (kY - M * speeds**2 + 1j * c * speeds))
    np.testing.assert_allclose(resp.unbalance[:, 0], ref, rtol=1e-4)


def test_gravity_response_of_asymmetric_jeffcott():
    kY0, kZ0 = 1.0e6, 1.3e6
    system, (kY, kZ) = jeffcott(kY0, kZ0, M)
    g = 9.80665
    for speed in (50.0, 120.0, 200.0):
        qc, qs = gravity_response(system, speed)
        iy, iz = 2, 2 * system.n_fe_nodes + 2  # node 2 translations
        A = np.array([[kY - 2 * M * speed**2, -2 * M * speed**2], [-2 * M * speed**2, kZ - 2 * M * speed**2]])
        Ya, Zb = np.linalg.solve(A, [-M * g, M * g])  # Y = Ya cos Ωt, Z = Zb sin Ωt
        np.testing.assert_allclose([qc[iy], qs[iz]], [Ya, Zb], rtol=1e-4)
        assert abs(qs[iy]) < 1e-9 * abs(Ya) and abs(qc[iz]) < 1e-9 * abs(Zb)
    resonance = math.sqrt(kY * kZ / (2 * M * (kY + kZ)))
    sigma_one = undamped_whirl(system, 1.0)[0]  # Eq. (30) at σ = 1
    assert sigma_one == pytest.approx(resonance, rel=1e-4)
