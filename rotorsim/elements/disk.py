"""Rigid disk (Sec. 2.1, Eq. 2, App. A)."""

from __future__ import annotations

import numpy as np

from ..model import Disk
from .section import SectionMatrices, section_matrices


def disk_matrices(disk: Disk) -> SectionMatrices:
    """M^d, W^d (G^d = W^dᵀ − W^d, H^d = W^dᵀ) and N^d of a rigid disk, DOFs (Y, Γ, Z, B).

    Notes
    -----
    Eq. (2) with the matrices of App. A (G^d as corrected in PAPER-NOTES), derived
    from the kinetic energy of Eq. (1) in :mod:`rotorsim.elements.section`.
    """
    return section_matrices(disk.mass, disk.Ix, disk.Iy, disk.Iz, disk.Iyz)


def disk_unbalance(disk: Disk) -> tuple[np.ndarray, np.ndarray]:
    """Unbalance load of a disk as (U, V): Q_m = Ω² U + Ω̇ V on DOFs (Y, Γ, Z, B).

    Notes
    -----
    Eq. (3) gives the Ω² part m(Y_m, 0, Z_m, 0).  With a varying speed the mass
    centre's tangential acceleration adds Ω̇ m(Z_m, 0, −Y_m, 0) (PAPER-NOTES).
    """
    ym, zm = disk.eccentricity
    U = disk.mass * np.array([ym, 0.0, zm, 0.0])
    V = disk.mass * np.array([zm, 0.0, -ym, 0.0])
    return U, V


def disk_mass_load(disk: Disk) -> tuple[np.ndarray, np.ndarray]:
    """Load vectors of a unit acceleration along Y and along Z (kg), DOFs (Y, Γ, Z, B).

    Notes
    -----
    Gravity of Eq. (4) is  g_Y(θ) L_Y + g_Z(θ) L_Z  with the gravity vector resolved in R.
    """
    return disk.mass * np.array([1.0, 0.0, 0.0, 0.0]), disk.mass * np.array([0.0, 0.0, 1.0, 0.0])
