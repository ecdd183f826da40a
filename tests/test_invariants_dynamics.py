"""Invariants that pin the terms no table covers.

- Angular-acceleration matrix H (Ω̇ H q, not in the paper): along any motion of the undamped,
  unloaded rotor under a varying speed, the Jacobi function h = ½q̇ᵀMq̇ + ½qᵀ(K − Ω²N)q obeys
  dh/dt = −Ω̇ (q̇ᵀ H q + Ω qᵀ N q), which holds only if H = Wᵀ comes from the same kinetic
  energy as G = Wᵀ − W and N.  Checked on an asymmetric shaft with an asymmetric disk
  (Iy ≠ Iz, Iyz ≠ 0), where H ≠ G/2.
- Disk product of inertia: turning a disk's principal axes in R (Iy, Iz, Iyz from principal
  I1, I2 at angle α) on an otherwise axisymmetric rotor changes no eigenvalue.
- Constant stationary force on an axisymmetric rotor: the steady response is the static
  deflection of the stationary-frame model (``stationary_model.py``).
- Consistent gravity load: the total equals the weight, and for φ = 0 the end moments are
  ±ρAgℓ²/12 (the classic consistent load of a uniform beam).
"""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rotorsim.analysis.modal import state_eigenvalues
from rotorsim.assembly import assemble
from rotorsim.elements.shaft import shaft_matrices
from rotorsim.model import Bearing, Disk, ModelOptions, Rotor, ShaftElement
from rotorsim.profiles import SpeedTable
from rotorsim.simulate import Force, Loads, simulate
from rotorsim.timedomain.model import TimeDomainModel

from . import stationary_model as sm
from .conftest import RPM, STEEL
from .test_invariants import axisymmetric_rotor


def asymmetric_rotor():
    a = ShaftElement(0.3, 0.0314159, 6.545e-5, 9.163e-5, STEEL, 0.85, principal_angle=0.3)
    r = ShaftElement.round(0.3, 0.05, STEEL)
    disks = (Disk(2, 30.0, 1.2, 0.5, 0.8, 0.1), Disk(4, 10.0, 0.4, 0.25, 0.2, -0.03))
    bearings = (Bearing.isotropic(1, 2e7), Bearing.isotropic(5, 3e7))
    return Rotor((r, a, a, r), disks, bearings, ModelOptions())


@pytest.mark.slow  # ~45 s; H is also exercised in the default run by the run-ups of tests/test_pedestal_frames.py
def test_jacobi_balance_under_varying_speed_pins_H():
    system = assemble(asymmetric_rotor())
    profile = SpeedTable((0.0, 0.05, 0.1), (100.0, 600.0, 300.0))
    sim = TimeDomainModel(system, loads=Loads(gravity=(0.0, 0.0), unbalance=False))
    rhs = sim.rhs(sim.coordinates(0.0), profile)  # the simulator's own right-hand side
    n = system.ndof
    F = np.zeros(n)
    for node in (2, 4):
        F[system.user_node_dofs(node)] = [100.0, 50.0, -80.0, 40.0]
    x0 = np.concatenate([np.linalg.solve(system.K, F), np.zeros(n), [0.0]])

    def h_of(t, x):
        om = profile.state(t)[0]
        q, v = x[:n], x[n : 2 * n]
        return 0.5 * v @ system.M @ v + 0.5 * q @ system.K @ q - 0.5 * om**2 * q @ system.N @ q

    def residual(H):
        # The power −Ω̇(q̇ᵀHq + Ω qᵀNq) is integrated alongside the motion, to the same tolerance.
        def f(t, x):
            om, dom, _ = profile.state(t)
            q, v = x[:n], x[n : 2 * n]
            return np.concatenate([rhs(t, x[: 2 * n]), [-dom * (v @ H @ q + om * q @ system.N @ q)]])

        sol = solve_ivp(f, (0.0, 0.1), x0, method="DOP853", rtol=1e-12, atol=1e-15, t_eval=np.linspace(0, 0.1, 11))
        h = np.array([h_of(t, x) for t, x in zip(sol.t, sol.y.T)])
        assert np.ptp(h) > 0.1 * abs(h[0]), "the speed change must do work for the check to bite"
        return np.abs(h - (h[0] + sol.y[-1])).max() / np.abs(h).max()

    assert residual(system.H) < 1e-10
    # With H = G/2 (right only for axisymmetric parts) the balance fails: the check sees the
    # symmetric part of H that the asymmetric disk and shaft carry.
    assert residual(0.5 * system.G) > 1e-6


@pytest.mark.parametrize("alpha", [0.4, -1.1])
def test_disk_product_of_inertia_is_a_rotation_of_its_principal_axes(alpha):
    I1, I2 = 0.9, 0.5
    c, s = math.cos(alpha), math.sin(alpha)
    base = axisymmetric_rotor()
    principal = dataclasses.replace(base.disks[0], Iy=I1, Iz=I2, Iyz=0.0)
    Iy, Iz, Iyz = I1 * c * c + I2 * s * s, I1 * s * s + I2 * c * c, (I1 - I2) * s * c
    turned = dataclasses.replace(base.disks[0], Iy=Iy, Iz=Iz, Iyz=Iyz)
    speed = 7000 / RPM
    lam0 = np.sort_complex(state_eigenvalues(assemble(dataclasses.replace(base, disks=(principal, base.disks[1]))), speed)[0])
    lam1 = np.sort_complex(state_eigenvalues(assemble(dataclasses.replace(base, disks=(turned, base.disks[1]))), speed)[0])
    low = np.abs(lam0) < 2e4
    np.testing.assert_allclose(lam1[low], lam0[low], rtol=1e-8, atol=1e-6)


@pytest.mark.parametrize(
    "modes",
    [
        0,
        pytest.param(
            8,
            marks=[
                pytest.mark.slow,
                pytest.mark.xfail(
                    strict=True,
                    reason="the reduced model's static correction uses the static stiffness in R, K + ΩD − Ω²N; a "
                    "stationary force is 1× in R, whose truncated-mode response needs the 1× dynamic stiffness: "
                    "0.5 % off here (0.8 % without the correction)",
                ),
            ],
        ),
    ],
)
def test_constant_stationary_force_gives_static_deflection(modes):
    rotor = axisymmetric_rotor()
    rotor = dataclasses.replace(rotor, disks=tuple(dataclasses.replace(d, eccentricity=(0.0, 0.0)) for d in rotor.disks))
    rotor = dataclasses.replace(rotor, bearings=tuple(Bearing.isotropic(b.node, b.kyy, 2e4) for b in rotor.bearings))
    system = assemble(rotor)
    fy, fz = 500.0, -300.0
    loads = Loads(gravity=(0.0, 0.0), forces=(Force(4, fy, fz),))
    # The reduced model carries the static correction of the truncated modes for the force too.
    res = simulate(system, SpeedTable.constant(3000 / RPM), 1.0, sample_rate=200, modes=modes, loads=loads, initial="rest")
    model = sm.build(rotor)
    F = np.zeros(model.M.shape[0])
    F[2 * 3], F[2 * rotor.n_nodes + 2 * 3] = fy, fz
    q = np.linalg.solve(model.K, F)
    h = 2 * rotor.n_nodes
    y_ref, z_ref = q[0:h:2], q[h::2]
    np.testing.assert_allclose(res.stationary.y[-1], y_ref, rtol=2e-3, atol=1e-3 * np.abs(y_ref).max())
    np.testing.assert_allclose(res.stationary.z[-1], z_ref, rtol=2e-3, atol=1e-3 * np.abs(z_ref).max())


def test_consistent_gravity_load():
    el = ShaftElement.round(0.5, 0.05, STEEL)
    m = shaft_matrices(el, ModelOptions(shear=False, gravity_load="consistent"))
    w = STEEL.density * el.area * el.length
    assert m.L_Y[0] + m.L_Y[2] == pytest.approx(w)
    assert m.L_Y[1] == pytest.approx(w * el.length / 12) and m.L_Y[3] == pytest.approx(-w * el.length / 12)
    assert m.L_Z[4] + m.L_Z[6] == pytest.approx(w) and not m.L_Y[4:].any()
