"""DOF map and scatter-add of the component matrices into a System (no physics here).

System DOF order (Sec. 3): q^s = {q_y, q_z}; q_y = (Y_1, Γ_1, Y_2, Γ_2, ...) over the
finite-element nodes, then q_z = (Z_1, B_1, Z_2, B_2, ...).
"""

from __future__ import annotations

import numpy as np

from .elements.bearing import rotating_coefficients, split_isotropic
from .elements.disk import disk_mass_load, disk_matrices, disk_unbalance
from .elements.shaft import shaft_matrices
from .model import Bearing, ModelError, Rotor
from .system import System


def node_dofs(fe_node: int, n_fe_nodes: int) -> np.ndarray:
    """System indices of (Y, Γ, Z, B) of 0-based finite-element node ``fe_node``."""
    half = 2 * n_fe_nodes
    return np.array([2 * fe_node, 2 * fe_node + 1, half + 2 * fe_node, half + 2 * fe_node + 1])


def element_dofs(fe_element: int, n_fe_nodes: int) -> np.ndarray:
    """System indices of q^e = (Y1, Γ1, Y2, Γ2, Z1, B1, Z2, B2) of 0-based element ``fe_element``."""
    a, b = node_dofs(fe_element, n_fe_nodes), node_dofs(fe_element + 1, n_fe_nodes)
    return np.array([a[0], a[1], b[0], b[1], a[2], a[3], b[2], b[3]])


def _check(rotor: Rotor) -> None:
    if not rotor.elements:
        raise ModelError("the rotor has no shaft elements; at least one is needed")
    for kind, items in (("disk", rotor.disks), ("bearing", rotor.bearings)):
        for item in items:
            if not 1 <= item.node <= rotor.n_nodes:
                raise ModelError(f"{kind} at node {item.node}: nodes are 1 .. {rotor.n_nodes} for this shaft")


def assemble(rotor: Rotor) -> System:
    """Assemble M, C, G, K, D, N, H of Eq. (25) and the load vectors of a rotor."""
    _check(rotor)
    options = rotor.options
    fe_elements, station_fe_node = [], [0]
    for element in rotor.elements:
        fe_elements.extend(element.split())
        station_fe_node.append(len(fe_elements))
    n_fe = len(fe_elements) + 1
    ndof = 4 * n_fe
    zeros = lambda: np.zeros((ndof, ndof))  # noqa: E731
    M, W, N, K, C, D, K_hyst, K_loss = (zeros() for _ in range(8))
    U, V, L_Y, L_Z = (np.zeros(ndof) for _ in range(4))
    node_x = np.zeros(n_fe)

    for e, element in enumerate(fe_elements):
        idx = element_dofs(e, n_fe)
        ix = np.ix_(idx, idx)
        m = shaft_matrices(element, options)
        M[ix] += m.M
        W[ix] += m.W
        N[ix] += m.N
        K[ix] += m.K
        C[ix] += m.C
        K_hyst[ix] += m.K_hyst
        K_loss[ix] += m.K_loss
        U[idx] += m.U
        V[idx] += m.V
        L_Y[idx] += m.L_Y
        L_Z[idx] += m.L_Z
        node_x[e + 1] = node_x[e] + element.length

    for disk in rotor.disks:
        idx = node_dofs(station_fe_node[disk.node - 1], n_fe)
        ix = np.ix_(idx, idx)
        d = disk_matrices(disk)
        M[ix] += d.M
        W[ix] += d.W
        N[ix] += d.N
        u, v = disk_unbalance(disk)
        U[idx] += u
        V[idx] += v
        ly, lz = disk_mass_load(disk)
        L_Y[idx] += ly
        L_Z[idx] += lz

    bearing_dofs, bearing_dev = [], []
    for bearing in rotor.bearings:
        idx = node_dofs(station_fe_node[bearing.node - 1], n_fe)[[0, 2]]
        ix = np.ix_(idx, idx)
        K_iso, C_iso, K_dev, C_dev = split_isotropic(bearing)
        # Eq. (24) on the isotropic part; the rest is periodic in θ and left to the simulator.
        iso = Bearing.isotropic(bearing.node, K_iso[0, 0], C_iso[0, 0], K_iso[0, 1], C_iso[0, 1])
        Cb, Kb, Db = rotating_coefficients(iso)
        C[ix] += Cb
        K[ix] += Kb
        D[ix] += Db
        bearing_dofs.append(idx)
        bearing_dev.append((K_dev, C_dev))

    if options.hysteresis == "paper":
        K = K + K_hyst
    return System(
        M=M,
        C=C,
        G=W.T - W,
        K=K,
        D=D,
        N=N,
        H=W.T,
        K_loss=K_loss if options.hysteresis == "complex" else np.zeros_like(K),
        U=U,
        V=V,
        L_Y=L_Y,
        L_Z=L_Z,
        n_fe_nodes=n_fe,
        station_fe_node=tuple(station_fe_node),
        node_x=node_x,
        bearings=tuple(rotor.bearings),
        bearing_dofs=tuple(bearing_dofs),
        bearing_deviatoric=tuple(bearing_dev),
        polar_inertia=float(np.sum(_polar(rotor))),
        rotor=rotor,
    )


def _polar(rotor: Rotor) -> list[float]:
    """Polar mass moments: the disks' ρIx and each element's ρ(Iy + Iz) ℓ (kg m²)."""
    out = [d.Ix for d in rotor.disks]
    out += [e.material.density * (e.Iy + e.Iz) * e.length for e in rotor.elements]
    return out
