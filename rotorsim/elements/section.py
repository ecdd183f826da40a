"""Kinetic energy of a rigid cross section in rotating coordinates (Eqs. 1 and 11).

Section coordinates, in the order of the paper: u = (Y, Γ, Z, B) with Γ = ∂Y/∂X
and B = ∂Z/∂X.  The frame R turns at Ω about X.

Kinematic convention
--------------------
The small tilt of the section is parametrised by the rotation vector
a = (0, −B, Γ) expressed in R (a rotation Γ about Z takes X toward Y; a rotation
−B about Y takes X toward Z).  To second order the body angular velocity in body
axes is then

    ω_x = Ω (1 − (Γ² + B²)/2) − (Γ Ḃ − B Γ̇)/2,
    ω_y = −(Ḃ + Ω Γ),          ω_z = Γ̇ − Ω B,

and, with T = ½ m |v|² + ½(Ix ω_x² + Iy ω_y² + Iz ω_z²) − Iyz ω_y ω_z and
v = (Ẏ − ΩZ, Ż + ΩY),

    T = ½ u̇ᵀ M u̇ + Ω uᵀ W u̇ + ½ Ω² uᵀ N u + const.

Lagrange's equations give  M ü + Ω G u̇ + Ω̇ H u − Ω² N u = Q  with
G = Wᵀ − W and H = Wᵀ.  The rotation-vector parametrisation is the symmetric
choice: it gives the G of App. A (ρI_o = ρIx − ρIy − ρIz) and H = ½G for an
axisymmetric section; another order of the two tilts adds a symmetric part
d/dt(ΓB) to W that changes H (a spurious twice-per-revolution term), not G.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SectionMatrices:
    """M, W, N of a rigid section in section coordinates (Y, Γ, Z, B)."""

    M: np.ndarray
    W: np.ndarray
    N: np.ndarray

    @property
    def G(self) -> np.ndarray:
        """Coriolis and gyroscopic matrix G = Wᵀ − W (skew)."""
        return self.W.T - self.W

    @property
    def H(self) -> np.ndarray:
        """Angular-acceleration matrix H = Wᵀ (the Ω̇ H u term)."""
        return self.W.T


def section_matrices(m: float, Ix: float, Iy: float, Iz: float, Iyz: float = 0.0) -> SectionMatrices:
    """Inertia matrices of a rigid section of mass m and inertias Ix, Iy, Iz, Iyz.

    Parameters
    ----------
    m : float
        Mass (kg), or mass per length ρA (kg/m) for a shaft section.
    Ix, Iy, Iz, Iyz : float
        Mass moments ρIx, ρIy, ρIz and product ρIyz (kg m², or kg m per length).

    Notes
    -----
    Implements the kinetic energy of Eq. (1) (disk) and Eq. (11) (shaft section),
    see the module docstring.  M and N are those of App. A.
    """
    M = np.array(
        [
            [m, 0.0, 0.0, 0.0],
            [0.0, Iz, 0.0, Iyz],
            [0.0, 0.0, m, 0.0],
            [0.0, Iyz, 0.0, Iy],
        ]
    )
    N = np.array(
        [
            [m, 0.0, 0.0, 0.0],
            [0.0, Iy - Ix, 0.0, -Iyz],
            [0.0, 0.0, m, 0.0],
            [0.0, -Iyz, 0.0, Iz - Ix],
        ]
    )
    # Ω uᵀ W u̇ = Ω[m(Y Ż − Z Ẏ) + (Iy − Ix/2) Γ Ḃ − (Iz − Ix/2) B Γ̇ + Iyz (Γ Γ̇ − B Ḃ)]
    W = np.zeros((4, 4))
    W[0, 2] = m
    W[2, 0] = -m
    W[1, 3] = Iy - 0.5 * Ix
    W[3, 1] = -(Iz - 0.5 * Ix)
    W[1, 1] = Iyz
    W[3, 3] = -Iyz
    return SectionMatrices(M=M, W=W, N=N)
