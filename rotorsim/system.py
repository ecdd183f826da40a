"""The assembled system of Eq. (25) and its speed-dependent matrices.

The matrices are held sparse (the finite-element matrices are banded: a shaft element
couples two neighbouring nodes, disks and bearings one), so that a System of n elements
takes O(n) memory.  ``system.M`` (and C, G, K, D, N, H, K_loss) is the dense array,
made from the sparse one on first access and cached: convenient for small models and
the dense (LAPACK) analyses; the paths that must scale use ``system.sparse.M`` instead,
which never makes an n × n array.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse

from .elements.bearing import with_bearings_at
from .model import Bearing, Rotor

#: The matrices of Eq. (25) (and H, K_loss) a System holds, sparse inside.
MATRIX_NAMES = ("M", "C", "G", "K", "D", "N", "H", "K_loss")


class _Matrix:
    """A System matrix: stored sparse (CSC), read dense (made on first access, cached).

    Either a dense ndarray or a scipy sparse matrix may be given; a dense one is kept
    as given (no copy) and its sparse copy is made when first asked for.
    """

    def __set_name__(self, owner, name):
        self.name = name
        self.dense_key, self.sparse_key = f"_dense_{name}", f"_sparse_{name}"

    def __get__(self, obj, objtype=None):
        if obj is None:
            raise AttributeError(self.name)  # no class-level default (dataclass field without default)
        d = obj.__dict__
        dense = d.get(self.dense_key)
        if dense is None:
            dense = d[self.dense_key] = d[self.sparse_key].toarray()
        return dense

    def __set__(self, obj, value):
        d = obj.__dict__
        if scipy.sparse.issparse(value):
            d[self.sparse_key] = scipy.sparse.csc_matrix(value, dtype=float)
            d.pop(self.dense_key, None)
        else:
            d[self.dense_key] = np.asarray(value, dtype=float)
            d.pop(self.sparse_key, None)

    def sparse(self, obj):
        d = obj.__dict__
        S = d.get(self.sparse_key)
        if S is None:
            S = scipy.sparse.csc_matrix(d[self.dense_key])
            S.eliminate_zeros()
            d[self.sparse_key] = S
        return S


class SparseView:
    """``system.sparse``: the System's matrices as scipy CSC matrices (never dense)."""

    def __init__(self, system: System):
        self._system = system

    def __getattr__(self, name):
        if name not in MATRIX_NAMES:
            raise AttributeError(name)
        return type(self._system).__dict__[name].sparse(self._system)


@dataclass(frozen=True, eq=False)
class System:
    """M q̈ + (C + ΩG) q̇ + (K + ΩD − Ω²N + Ω̇H) q = Q, in rotating coordinates (Eq. 25).

    Attributes
    ----------
    M, C, G, K, D, N : ndarray (n, n)
        Mass, damping (bearings and internal viscous), Coriolis/gyroscopic (skew),
        stiffness (shaft, hysteretic as printed, bearings), bearing rotation
        damping D (Eq. 24) and centripetal matrix N.  Units SI (kg, N s/m, N/m …).
        Dense on access (cached); ``sparse.M`` etc. are the sparse originals.
    H : ndarray (n, n)
        Angular-acceleration matrix of the Ω̇ H q term (not in the paper; see
        :mod:`rotorsim.elements.section`).
    K_loss : ndarray (n, n)
        Loss stiffness of the "complex" hysteresis model (zero otherwise).
    U, V : ndarray (n,)
        Unbalance load Q_m = Ω² U + Ω̇ V (Eqs. 3, 20) (kg m).
    L_Y, L_Z : ndarray (n,)
        Loads of a unit acceleration along the rotating Y and Z axes (kg); gravity
        (Eqs. 4, 22, 37) is  g_Y(θ) L_Y + g_Z(θ) L_Z.
    n_fe_nodes : int
        Finite-element nodes of the shaft; n = 4 n_fe_nodes + 2 × (number of pedestals).
    station_fe_node : tuple of int
        0-based finite-element node of each user node (1-based user node k is
        ``station_fe_node[k - 1]``).
    node_x : ndarray
        Axial position of each finite-element node (m).
    bearings, bearing_dofs, bearing_deviatoric
        The support elements (bearings, springs, dampers, rigid supports), their (Y, Z)
        system indices, and the parts (K_dev, C_dev) of their stationary coefficients that
        are not isotropic.  ``bearing_dofs`` and ``bearing_deviatoric`` continue after the
        bearings with one entry per pedestal (its support to ground, at (Y_p, Z_p)), so that
        whoever adds the deviatoric parts adds the pedestals' too.
    bearing_blocks : tuple of (C_b, K_b, D_b)
        The 2 × 2 rotating-frame blocks of each support's isotropic part that the assembly
        added to C, K and D (Eq. 24; the pedestals' supports after the bearings), so that the
        time domain can replace them by the coefficients at the current speed.
    bearing_pedestal_dofs : tuple of (ndarray or None)
        Per bearing, the (Y_p, Z_p) indices of the pedestal it sits on (it acts on the
        relative motion), or None for a bearing to ground.
    pedestals : tuple of Pedestal
        The pedestals, in the order of their DOFs (after the shaft's, in each plane).
    polar_inertia : float
        Total polar mass moment of inertia about the spin axis (kg m²).
    basis : ndarray or None
        For a reduced system (Eqs. 33-34), the transformation φ with q = φ ξ; the
        matrices then act on ξ.
    bearing_speed : float or None
        Spin speed Ω (rad/s) at which bearings tabulated against speed are evaluated in
        C, K, D and ``bearing_deviatoric`` (each clipped to its own table); None when every
        bearing is constant.  Analyses at a speed use :meth:`at_speed`.
    """

    M: np.ndarray = _Matrix()
    C: np.ndarray = _Matrix()
    G: np.ndarray = _Matrix()
    K: np.ndarray = _Matrix()
    D: np.ndarray = _Matrix()
    N: np.ndarray = _Matrix()
    H: np.ndarray = _Matrix()
    K_loss: np.ndarray = _Matrix()
    U: np.ndarray
    V: np.ndarray
    L_Y: np.ndarray
    L_Z: np.ndarray
    n_fe_nodes: int
    station_fe_node: tuple[int, ...]
    node_x: np.ndarray
    bearings: tuple[Bearing, ...]
    bearing_dofs: tuple[np.ndarray, ...]
    bearing_deviatoric: tuple[tuple[np.ndarray, np.ndarray], ...]
    polar_inertia: float
    rotor: Rotor
    basis: np.ndarray | None = None
    bearing_blocks: tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...] | None = None
    bearing_speed: float | None = None
    bearing_pedestal_dofs: tuple[np.ndarray | None, ...] = ()
    pedestals: tuple = ()

    @property
    def sparse(self) -> SparseView:
        """The matrices as scipy CSC matrices: ``system.sparse.K`` (no dense array is made)."""
        view = self.__dict__.get("_sparse_view")
        if view is None:
            view = self.__dict__["_sparse_view"] = SparseView(self)
        return view

    def at_speed(self, speed: float) -> System:
        """This system with its speed-dependent bearings evaluated at Ω (rad/s); itself if none are."""
        if self.bearing_speed is None or speed == self.bearing_speed:
            return self
        return with_bearings_at(self, speed)

    @property
    def has_loss(self) -> bool:
        """True if the "complex" hysteresis model contributes a loss stiffness."""
        return bool(self.sparse.K_loss.count_nonzero())

    @property
    def ndof(self) -> int:
        return int(self.U.shape[0])

    @property
    def half(self) -> int:
        """Size of one plane's block: q_y = q[:half], q_z = q[half:]."""
        return self.ndof // 2

    @property
    def is_isotropic(self) -> bool:
        """True if every support (bearings, pedestals' supports) is isotropic: constant coefficients in R."""
        return all(b.is_isotropic for b in self.bearings) and all(p.support.is_isotropic for p in self.pedestals)

    def require_isotropic(self, analysis: str) -> None:
        """Raise ValueError naming the anisotropic supports, for constant-coefficient analyses."""
        bad = [b.label for b in self.bearings if not b.is_isotropic]
        bad += [f"pedestal at node {p.node}" for p in self.pedestals if not p.support.is_isotropic]
        if bad:
            raise ValueError(
                f"{analysis} needs isotropic supports (kyy = kzz, kzy = -kyz, same for c): the {', '.join(bad)} "
                "are anisotropic, which makes the rotating-frame coefficients periodic. The "
                "analyses of rotorsim.analysis.method (and the CLI) pick the stationary-frame or Floquet formulation."
            )

    def damping(self, speed: float) -> np.ndarray:
        """C + ΩG at spin speed Ω (rad/s)."""
        return self.C + speed * self.G

    def stiffness(self, speed: float) -> np.ndarray:
        """K + ΩD − Ω²N at spin speed Ω (rad/s)."""
        return self.K + speed * self.D - speed**2 * self.N

    def state_matrix(self, speed: float) -> np.ndarray:
        """A of Eq. (26) for h = {q̇, q}."""
        n = self.ndof
        Minv = np.linalg.inv(self.M)
        A = np.zeros((2 * n, 2 * n))
        A[:n, :n] = -Minv @ self.damping(speed)
        A[:n, n:] = -Minv @ self.stiffness(speed)
        A[n:, :n] = np.eye(n)
        return A

    def user_node_dofs(self, node: int) -> np.ndarray:
        """System indices of (Y, Γ, Z, B) of 1-based user node ``node``."""
        k = self.station_fe_node[node - 1]
        h = self.half
        return np.array([2 * k, 2 * k + 1, h + 2 * k, h + 2 * k + 1])

    @property
    def translations(self) -> np.ndarray:
        """Indices within one plane's block of the translational DOFs: every node's Y, then each pedestal's."""
        shaft = 2 * self.n_fe_nodes
        return np.concatenate([np.arange(0, shaft, 2), np.arange(shaft, self.half)])

    @property
    def user_nodes(self) -> tuple[int, ...]:
        return tuple(range(1, len(self.station_fe_node) + 1))

    def gravity_load(self, theta: float, gravity: tuple[float, float] = (-9.80665, 0.0)) -> np.ndarray:
        """Gravity load in R at spin angle θ for a stationary acceleration (g_y, g_z) (m/s²).

        Notes
        -----
        Eqs. (4), (22), (37): the stationary vector resolved in R is
        g_Y = g_y cos θ + g_z sin θ, g_Z = −g_y sin θ + g_z cos θ.
        """
        gy, gz = gravity
        c, s = np.cos(theta), np.sin(theta)
        return (gy * c + gz * s) * self.L_Y + (-gy * s + gz * c) * self.L_Z


def to_stationary(q: np.ndarray, theta, half: int) -> np.ndarray:
    """Rotating-frame DOFs q (…, n) at angle θ to stationary ones: y = Y cos θ − Z sin θ, z = Y sin θ + Z cos θ."""
    theta = np.asarray(theta)[..., None]
    c, s = np.cos(theta), np.sin(theta)
    qy, qz = q[..., :half], q[..., half:]
    return np.concatenate([c * qy - s * qz, s * qy + c * qz], axis=-1)


def to_rotating(q: np.ndarray, theta, half: int) -> np.ndarray:
    """Inverse of :func:`to_stationary`."""
    return to_stationary(q, -np.asarray(theta), half)
