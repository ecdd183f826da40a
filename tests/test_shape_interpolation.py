"""Deflection inside an element from its shape functions (App. B), as mode shapes are drawn.

Reference: the closed-form static deflection of a tip-loaded cantilever,
v(x) = P x²(3ℓ − x) / (6 EI) + P x / (k'AG) (Euler-Bernoulli bending plus Timoshenko
shear), which the App. B interpolation reproduces exactly (its shape functions are the
static solutions of the element), so the tolerance is round-off.  With a principal-axis
angle the load splits into the two principal planes (Eq. B-3) and each bends by its own
EI and shear parameter.
"""

import numpy as np
import pytest

from rotorsim.assembly import assemble, deflected_shape
from rotorsim.elements.shaft import deflection, shaft_matrices
from rotorsim.model import Bearing, Material, ModelOptions, Rotor, ShaftElement

STEEL = Material("steel", 2.078e11, 7806.0, 0.3)


def cantilever(element, options, load=1e3):
    """Tip deflection DOFs q^e of a cantilever clamped at node 1 under a force along Y at node 2."""
    K = shaft_matrices(element, options).K
    free = [2, 3, 6, 7]
    F = np.zeros(8)
    F[2] = load
    q = np.zeros(8)
    q[free] = np.linalg.solve(K[np.ix_(free, free)], F[free])
    return q


def exact(x, length, EI, kAG, load):
    return load * x**2 * (3 * length - x) / (6 * EI) + (load * x / kAG if kAG else 0.0)


@pytest.mark.parametrize("shear", [False, True])
@pytest.mark.parametrize("angle", [0.0, 0.6])
def test_cantilever_deflection_inside_the_element(shear, angle):
    L, P = 0.3, 1e3  # short and thick: shear is 10 % of the tip deflection
    element = ShaftElement(L, 0.0314159, 6.545e-5, 9.163e-5, STEEL, 0.85, principal_angle=angle)
    options = ModelOptions(shear=shear, rotary_inertia=False)
    q = cantilever(element, options, P)
    xi = np.linspace(0, 1, 11)
    Y, Z = deflection(element, options, q, xi)
    kAG = element.shear_factor * element.area * STEEL.G if shear else 0.0
    c, s = np.cos(angle), np.sin(angle)
    # principal planes: Y_p bends with EIz, Z_p with EIy (load components c P, s P)
    yp = exact(xi * L, L, STEEL.young_modulus * element.Iz, kAG, c * P)
    zp = exact(xi * L, L, STEEL.young_modulus * element.Iy, kAG, s * P)
    scale = np.abs(yp).max()
    np.testing.assert_allclose(Y, c * yp + s * zp, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(Z, -s * yp + c * zp, rtol=0, atol=1e-10 * scale)


def test_deflected_shape_passes_through_the_nodes():
    el = ShaftElement.round(0.4, 0.05, STEEL, subdivisions=3)
    rotor = Rotor((el, el), (), (Bearing.isotropic(1, 1e8), Bearing.isotropic(3, 1e8)), ModelOptions())
    system = assemble(rotor)
    q = np.random.default_rng(1).normal(size=system.ndof) + 1j * np.random.default_rng(2).normal(size=system.ndof)
    x, Y, Z = deflected_shape(system, q, points_per_element=5)
    assert np.all(np.diff(x) > 0) and x[-1] == pytest.approx(0.8)
    h = system.ndof // 2
    at_nodes = np.searchsorted(x, system.node_x - 1e-12)
    np.testing.assert_allclose(Y[at_nodes], q[0:h:2], atol=1e-12)
    np.testing.assert_allclose(Z[at_nodes], q[h::2], atol=1e-12)
