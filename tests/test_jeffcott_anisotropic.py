"""Closed form: the Jeffcott rotor with an asymmetric shaft on anisotropic supports.

A point mass m at mid-span of a massless shaft whose stiffness is k_r ∓ Δ_r in the rotating
Y and Z planes, held by a stationary support of stiffness k_b ∓ Δ_b in y and z and damping c.
In the complex stationary coordinate w = y + jz (k = k_r + k_b):

    m ẅ + c ẇ + k w − Δ_b w̄ − Δ_r e^{2jΩt} w̄ = 0.

Near Ω = ω_n = √(k/m), to first order in ε_b = Δ_b/(2mω_n), ε_r = Δ_r/(2mω_n), ζ = c/(2m)
and the detuning δ = Ω − ω_n (slowly varying amplitudes of the forward and backward
solutions e^{±jω_n t}, averaging; our derivation, in the manner of the multiple-scales
analyses of Ganesan, Mechanism and Machine Theory 35 (2000) 737-752), the growth rate is
max Re s − ζ over the roots of

    (s² − δ² + ε_b²)² + 4 s² δ² = ε_r² (s² + δ²).

Undamped, this gives three instability bands: |δ| < ε_r √(4ε_b² − ε_r²) / (4ε_b) (the sum
combination resonance ω_y + ω_z = 2Ω, present when 2ε_b > ε_r) and
(√(ε_r² + 4ε_b²) ∓ ε_r)/2 < |δ| (the principal resonances 2Ω = 2ω_y and 2Ω = 2ω_z): the single
band ω_n ± ε_r of an asymmetric shaft on isotropic supports (ε_b = 0) splits in three, as
Ota & Mizutani (Memoirs of the Faculty of Engineering, Nagoya University 34 (1983) 149-238)
describe for directionally unequal pedestals.  Isotropic supports give back the exact band
√(k_Y/m) < Ω < √(k_Z/m) to first order; isotropic shafts give no band.

The FE rotor is two near-massless elements (shaft mass 6e-7 of the disk) on stiff end
bearings, with the support as an anisotropic bearing at the disk.  Its band edges are found
by the Floquet stability map (root finding on the growth rate).  Tolerances: the closed form
is first order, so the band edges' offsets δ differ from it by O(ε) relatively: measured
0.6-1.9 % at ε_r = 0.005 ω_n, ε_b = 0.01 ω_n, and half that at half the asymmetries, which
is what the test pins (relative error ≤ 3 %, then ≤ 1.5 % and at most 0.6 times the first).
"""

import math

import numpy as np
import pytest

from rotorsim.analysis import floquet as fq
from rotorsim.analysis.stability import stability_map
from rotorsim.assembly import assemble
from rotorsim.model import Bearing, Disk, Material, ModelOptions, Rotor, ShaftElement

MASS, LENGTH, YOUNG, END_BEARING = 10.0, 0.6, 2e9, 1e11

# The near-massless shaft on 1e11 N/m bearings has an eigenvalue spread of 7e12, which warned
# before issue #16; its round-off bound (rotorsim.accuracy) is 1.4e-5, far below the limit 1e-3: no warning.
pytestmark = pytest.mark.filterwarnings("error::rotorsim.assembly.IllConditionedWarning")


def jeffcott_on_support(k_r, d_r, k_b, d_b, c=0.0):
    """The FE Jeffcott rotor: effective shaft stiffness k_r ∓ d_r (Y, Z planes) at the disk, support k_b ∓ d_b (y, z)."""

    def raw(k):  # the shaft alone, given the effective value with the end bearings in series
        return 1.0 / (1.0 / k - 1.0 / (2 * END_BEARING))

    Iz = raw(k_r - d_r) * LENGTH**3 / (48 * YOUNG)  # Iz governs the Y plane (Eq. 12)
    Iy = raw(k_r + d_r) * LENGTH**3 / (48 * YOUNG)
    el = ShaftElement(LENGTH / 2, 1e-3, Iy, Iz, Material("light", YOUNG, 0.01, 0.3), 1.0)
    bearings = (
        Bearing.isotropic(1, END_BEARING),
        Bearing.isotropic(3, END_BEARING),
        Bearing(2, kyy=k_b - d_b, kzz=k_b + d_b, cyy=c, czz=c),
    )
    return assemble(Rotor((el, el), (Disk(2, MASS),), bearings, ModelOptions(shear=False, rotary_inertia=True)))


def closed_form_growth(k, d_r, d_b, c, speed):
    """max Re s − ζ of the first-order quartic at spin speed Ω."""
    wn = math.sqrt(k / MASS)
    er, eb, delta = d_r / (2 * MASS * wn), d_b / (2 * MASS * wn), speed - wn
    # u = s²:  u² + u (2ε_b² + 2δ² − ε_r²) + (ε_b² − δ²)² − ε_r² δ² = 0
    u = np.roots([1.0, 2 * eb**2 + 2 * delta**2 - er**2, (eb**2 - delta**2) ** 2 - er**2 * delta**2])
    return float(np.max(np.sqrt(u.astype(complex)).real)) - c / (2 * MASS)


def closed_form_bands(k, d_r, d_b):
    wn = math.sqrt(k / MASS)
    er, eb = d_r / (2 * MASS * wn), d_b / (2 * MASS * wn)
    root = math.sqrt(er**2 + 4 * eb**2)
    a1, a2 = (root - er) / 2, (root + er) / 2
    c1 = er * math.sqrt(4 * eb**2 - er**2) / (4 * eb)
    return wn, [(wn - a2, wn - a1), (wn - c1, wn + c1), (wn + a1, wn + a2)]


def band_edge_errors(scale):
    k_r = k_b = 1e6
    k = k_r + k_b
    d_r, d_b = 0.01 * scale * k, 0.02 * scale * k  # ε_r = 0.005 ω_n s, ε_b = 0.01 ω_n s: 2ε_b > ε_r
    wn, bands = closed_form_bands(k, d_r, d_b)
    width = bands[0][1] - bands[0][0]
    speeds = np.linspace(bands[0][0] - 0.3 * width, bands[2][1] + 0.3 * width, 41)
    regions = stability_map(jeffcott_on_support(k_r, d_r, k_b, d_b), speeds)["regions_rad_s"]
    assert len(regions) == 3  # the one band of an asymmetric shaft splits in three
    ours, ref = np.array(regions).ravel(), np.array(bands).ravel()
    return np.abs((ours - ref) / (ref - wn))


def test_band_edges_to_first_order_in_the_asymmetries():
    first = band_edge_errors(1.0)
    assert first.max() <= 0.03
    second = band_edge_errors(0.5)
    assert second.max() <= 0.015
    assert second.max() <= 0.6 * first.max()  # the error is of the next order: it halves with ε


@pytest.mark.parametrize("detuning", [0.0, 0.6, 2.0])  # in units of ε_r: centre band, gap, side band
def test_damped_growth_rate_to_first_order(detuning):
    k_r = k_b = 1e6
    k = k_r + k_b
    d_r, d_b, c = 0.005 * k, 0.01 * k, 5.0
    wn = math.sqrt(k / MASS)
    er = d_r / (2 * MASS * wn)
    speed = wn + detuning * er
    modes = fq.floquet_modes(fq.floquet(jeffcott_on_support(k_r, d_r, k_b, d_b, c), speed))
    # The disk's modes (the near-massless shaft's own are undamped and far above).
    disk = np.abs(modes.stationary_rad_s) < 5 * wn
    assert np.count_nonzero(disk) >= 2  # two, or three where a pair of multipliers turned real (in a band)
    ref = closed_form_growth(k, d_r, d_b, c, speed)
    # Compare with the scale of the rates, ε_r (first order: relative O(ε) ~ 1 %).
    assert np.max(modes.growth_rate[disk]) == pytest.approx(ref, abs=0.03 * er)


def test_isotropic_support_gives_the_exact_asymmetric_shaft_band():
    k_r, d_r, k_b = 1e6, 0.02e6, 0.5e6
    k = k_r + k_b
    speeds = np.linspace(math.sqrt((k - 2 * d_r) / MASS), math.sqrt((k + 2 * d_r) / MASS), 21)
    regions = stability_map(jeffcott_on_support(k_r, d_r, k_b, 0.0), speeds)["regions_rad_s"]
    # Between the critical speeds √((k ∓ Δ_r)/m), exactly (rotating-frame LTI here).
    np.testing.assert_allclose(regions[0], [math.sqrt((k - d_r) / MASS), math.sqrt((k + d_r) / MASS)], rtol=1e-5)
