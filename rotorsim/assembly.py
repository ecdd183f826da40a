"""DOF map and scatter-add of the component matrices into a System (no physics here).

System DOF order (Sec. 3): q^s = {q_y, q_z}; q_y = (Y_1, Γ_1, Y_2, Γ_2, ...) over the
finite-element nodes, then q_z = (Z_1, B_1, Z_2, B_2, ...).  Pedestals (not in the paper)
append one translation per plane after the shaft's: q_y = (..., Y_n, Γ_n, Y_p1, Y_p2, ...),
q_z likewise, so that the plane-wise split {q_y, q_z} and the frame rotation of
:func:`rotorsim.system.to_stationary` hold for every DOF.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import scipy.linalg
import scipy.sparse

from .accuracy import (
    SAFETY_FACTOR,
    STATE_SPACE_MAX_DOF,
    LowestModeAccuracy,
    band_times,
    componentwise_bound,
    state_space_bound,
)
from .elements.bearing import bearing_blocks, with_bearings_at  # noqa: F401  (with_bearings_at: re-exported)
from .elements.disk import disk_mass_load, disk_matrices, disk_unbalance
from .elements.shaft import deflection, shaft_matrices
from .model import Bearing, ModelError, Rotor
from .system import System

#: Bound (:func:`lowest_mode_accuracy`) on the relative round-off error of the
#: lowest natural frequency beyond which :func:`assemble` warns. Calibrated on 1548 rotors (1500
#: random extreme ones: lengths 0.1 mm .. 1 m, radii 2 mm .. 0.1 m, bearings 1e6 .. 1e17 N/m;
#: 48 Jeffcott rotors on 1e6 .. 1e17 N/m) against the eigenvalues of the same matrices in 50
#: digits: the lowest frequency (dense whirl) is off by at most 0.81 of the bound (median 6e-5
#: of it), the lowest critical speed by at most 0.15 (median 3e-8), so no rotor is off by more
#: than this limit unwarned (6e-5 at most, measured). 610 of them warn (835 with the earlier
#: spread κ > 1e10), 286 of which are accurate to 1e-6 (522): the state-space part is a normwise
#: bound and pessimistic. Jeffcott rotors of 2 .. 8 steel elements stay quiet up to 1e17 N/m,
#: the near-massless one of the closed-form tests up to 1e13 N/m (tests/test_hardening_numerics.py).
ACCURACY_LIMIT = 1e-3


class IllConditionedWarning(UserWarning):
    """The assembled matrices are so ill-conditioned that round-off may spoil the results."""


def node_dofs(fe_node: int, n_fe_nodes: int, n_pedestals: int = 0) -> np.ndarray:
    """System indices of (Y, Γ, Z, B) of 0-based finite-element node ``fe_node``."""
    half = 2 * n_fe_nodes + n_pedestals
    return np.array([2 * fe_node, 2 * fe_node + 1, half + 2 * fe_node, half + 2 * fe_node + 1])


def element_dofs(fe_element: int, n_fe_nodes: int, n_pedestals: int = 0) -> np.ndarray:
    """System indices of q^e = (Y1, Γ1, Y2, Γ2, Z1, B1, Z2, B2) of 0-based element ``fe_element``."""
    a, b = node_dofs(fe_element, n_fe_nodes, n_pedestals), node_dofs(fe_element + 1, n_fe_nodes, n_pedestals)
    return np.array([a[0], a[1], b[0], b[1], a[2], a[3], b[2], b[3]])


def pedestal_dofs(index: int, n_fe_nodes: int, n_pedestals: int) -> np.ndarray:
    """System indices of (Y, Z) of the 0-based pedestal ``index``: after the shaft's DOFs in each plane."""
    half = 2 * n_fe_nodes + n_pedestals
    return np.array([2 * n_fe_nodes + index, half + 2 * n_fe_nodes + index])


def _check(rotor: Rotor) -> None:
    if not rotor.elements:
        raise ModelError("the rotor has no shaft elements; at least one is needed")
    groups = (("disk", rotor.disks), ("point mass", rotor.point_masses), ("", rotor.bearings), ("pedestal", rotor.pedestals))
    for kind, items in groups:
        for item in items:
            if not 1 <= item.node <= rotor.n_nodes:
                what = item.label if isinstance(item, Bearing) else f"{kind} at node {item.node}"
                raise ModelError(f"{what}: nodes are 1 .. {rotor.n_nodes} for this shaft")
    nodes = [p.node for p in rotor.pedestals]
    for p in rotor.pedestals:
        if nodes.count(p.node) > 1:
            raise ModelError(f"two pedestals at node {p.node}; at most one per node")
        on = [b for b in rotor.bearings if b.node == p.node]
        if not on:
            raise ModelError(f"pedestal at node {p.node}: no bearing (or other support) at that node to sit on it")
        for b in on:
            if not b.is_isotropic:
                raise ModelError(
                    f"{b.label} sits on a pedestal and is anisotropic: a support on a pedestal must be isotropic "
                    "(kyy = kzz, kzy = -kyz, the same for c); give the anisotropy to the pedestal's own support"
                )
    # A Rotor built in code skips the scenario loader's checks: nan or inf would spread silently.
    parts = [(f"shaft element {i}", e) for i, x in enumerate(rotor.elements, start=1) for e in (x, *x.layers)]
    parts += [
        (f"material {e.material.name!r} of shaft element {i}", e.material)
        for i, x in enumerate(rotor.elements, start=1)
        for e in (x, *x.layers)
    ]
    parts += [(f"disk at node {d.node}", d) for d in rotor.disks] + [(b.label, b) for b in rotor.bearings]
    parts += [(f"point mass at node {p.node}", p) for p in rotor.point_masses]
    parts += [(f"pedestal at node {p.node}", p) for p in rotor.pedestals]
    for what, part in parts:
        for name, value in vars(part).items():
            numbers = value if isinstance(value, tuple) else (value,)
            if any(isinstance(x, float) and not np.isfinite(x) for x in numbers):
                raise ModelError(f"{what}: {name} = {value!r}; every coefficient must be finite")


class _Triplets:
    """Scatter-add of element matrices as (row, column, value) triplets, summed into CSC at the end."""

    def __init__(self):
        self.rows, self.cols, self.vals = [], [], []

    def add(self, idx: np.ndarray, block: np.ndarray) -> None:
        k = idx.size
        self.rows.append(np.repeat(idx, k))
        self.cols.append(np.tile(idx, k))
        self.vals.append(np.asarray(block, dtype=float).ravel())

    def matrix(self, ndof: int) -> scipy.sparse.csc_matrix:
        if not self.rows:
            return scipy.sparse.csc_matrix((ndof, ndof))
        A = scipy.sparse.coo_matrix(
            (np.concatenate(self.vals), (np.concatenate(self.rows), np.concatenate(self.cols))), shape=(ndof, ndof)
        ).tocsc()
        A.sum_duplicates()
        A.eliminate_zeros()
        return A


def assemble(rotor: Rotor, bearing_speed: float | None = None) -> System:
    """Assemble M, C, G, K, D, N, H of Eq. (25) and the load vectors of a rotor.

    The element matrices are scattered into sparse matrices (O(n) memory and time for n
    finite elements); identical finite elements (the pieces of a subdivided element) are
    computed once.  Bearings tabulated against speed enter C, K, D at ``bearing_speed``
    (rad/s; default the start of the latest-starting table), each clipped to its table:
    analyses at a speed Ω take :meth:`System.at_speed`, the time domain the bearings at the
    current speed (``System.bearing_blocks`` records what was added).

    Notes
    -----
    Point masses enter as symmetric disks (App. A).  A pedestal (not in the paper) adds the
    DOFs (Y_p, Z_p) of a mass that does not spin, resolved in R like the shaft's: its
    kinetic energy ½ m_p |q̇_p + Ω J q_p|² is that of a point mass seen from R, so it takes
    the point mass's M, G, N (and H) of Eq. (2); its support to ground is a bearing at
    (Y_p, Z_p) (Eq. 24, deviatoric rest apart); the supports of its node act on the relative
    motion q_shaft − q_p, so their Eq. (24) blocks X enter as [[X, −X], [−X, X]].
    """
    _check(rotor)
    options = rotor.options
    fe_elements, station_fe_node = [], [0]
    for element in rotor.elements:
        fe_elements.extend(element.split())
        station_fe_node.append(len(fe_elements))
    n_fe = len(fe_elements) + 1
    n_ped = len(rotor.pedestals)
    ndof = 4 * n_fe + 2 * n_ped
    names = ("M", "W", "N", "K", "C", "D", "K_hyst", "K_loss")
    T = {name: _Triplets() for name in names}
    U, V, L_Y, L_Z = (np.zeros(ndof) for _ in range(4))
    node_x = np.zeros(n_fe)

    cache: dict = {}
    for e, element in enumerate(fe_elements):
        idx = element_dofs(e, n_fe, n_ped)
        for part in (element, *element.layers):  # layers in parallel: same DOFs
            m = cache.get(part)
            if m is None:
                m = cache[part] = shaft_matrices(part, options)
            for name in ("M", "W", "N", "K", "C", "K_hyst", "K_loss"):
                block = getattr(m, name)
                if np.any(block):
                    T[name].add(idx, block)
            U[idx] += m.U
            V[idx] += m.V
            L_Y[idx] += m.L_Y
            L_Z[idx] += m.L_Z
        node_x[e + 1] = node_x[e] + element.length

    # Rigid bodies on the shaft (disks, point masses) on (Y, Γ, Z, B) of their node; pedestals'
    # masses, point masses without rotation, on their own (Y_p, Z_p): rows 0 and 2 of the same matrices.
    bodies = [(d, node_dofs(station_fe_node[d.node - 1], n_fe, n_ped), slice(None)) for d in rotor.inertias]
    bodies += [(p.inertia, pedestal_dofs(i, n_fe, n_ped), [0, 2]) for i, p in enumerate(rotor.pedestals)]
    for disk, idx, part in bodies:
        d = disk_matrices(disk)
        T["M"].add(idx, d.M[part][:, part])
        T["W"].add(idx, d.W[part][:, part])
        T["N"].add(idx, d.N[part][:, part])
        u, v = disk_unbalance(disk)
        U[idx] += u[part]
        V[idx] += v[part]
        ly, lz = disk_mass_load(disk)
        L_Y[idx] += ly[part]
        L_Z[idx] += lz[part]

    tables = [b for b in rotor.bearings if b.is_speed_dependent]
    if tables and bearing_speed is None:
        bearing_speed = max(b.speeds[0] for b in tables)
    elif not tables:
        bearing_speed = None
    bearing_dofs, bearing_dev, bearing_pedestal, blocks = [], [], [], []
    on_pedestal = {p.node: pedestal_dofs(i, n_fe, n_ped) for i, p in enumerate(rotor.pedestals)}
    for bearing in rotor.bearings:
        idx = node_dofs(station_fe_node[bearing.node - 1], n_fe, n_ped)[[0, 2]]
        ped = on_pedestal.get(bearing.node)
        Cb, Kb, Db, K_dev, C_dev = bearing_blocks(bearing, bearing_speed)
        for name, X in (("C", Cb), ("K", Kb), ("D", Db)):
            if ped is None:
                T[name].add(idx, X)
            else:  # on the relative motion q_shaft − q_p (isotropic only, _check)
                T[name].add(np.concatenate([idx, ped]), np.block([[X, -X], [-X, X]]))
        bearing_dofs.append(idx)
        bearing_dev.append((K_dev, C_dev))
        bearing_pedestal.append(ped)
        blocks.append((Cb, Kb, Db))
    # The pedestals' supports to ground follow the bearings in bearing_dofs / bearing_deviatoric,
    # so that every analysis (and the time domain) that adds the deviatoric parts sees them.
    for p in rotor.pedestals:
        idx = on_pedestal[p.node]
        Cb, Kb, Db, K_dev, C_dev = bearing_blocks(p.support, None)
        T["C"].add(idx, Cb)
        T["K"].add(idx, Kb)
        T["D"].add(idx, Db)
        bearing_dofs.append(idx)
        bearing_dev.append((K_dev, C_dev))
        blocks.append((Cb, Kb, Db))

    S = {name: T[name].matrix(ndof) for name in names}
    K = S["K"] + S["K_hyst"] if options.hysteresis == "paper" else S["K"]
    W = S["W"]
    zero = scipy.sparse.csc_matrix((ndof, ndof))
    system = System(
        M=S["M"],
        C=S["C"],
        G=(W.T - W).tocsc(),
        K=K.tocsc(),
        D=S["D"],
        N=S["N"],
        H=W.T.tocsc(),
        K_loss=S["K_loss"] if options.hysteresis == "complex" else zero,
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
        bearing_pedestal_dofs=tuple(bearing_pedestal),
        pedestals=tuple(rotor.pedestals),
        rotor=rotor,
        bearing_blocks=tuple(blocks),
        bearing_speed=None if bearing_speed is None else float(bearing_speed),
    )
    _warn_if_ill_conditioned(system)
    return system


def rigid_body_modes(system: System) -> np.ndarray:
    """The four rigid-body motions of the free shaft, columns (n, 4): translation and tilt in each plane.

    Tilt is about the mean node position, Y = x - x_mean with Γ = ∂Y/∂X = 1 (Z, B alike);
    the shaft elements store no strain energy in them, so K_shaft times these is zero.
    """
    h, shaft = system.half, 2 * system.n_fe_nodes  # pedestals (after the shaft) stay at rest
    x = system.node_x - system.node_x.mean()
    R = np.zeros((system.ndof, 4))
    for plane in (0, 1):
        R[plane * h : plane * h + shaft : 2, 2 * plane] = 1.0
        R[plane * h : plane * h + shaft : 2, 2 * plane + 1] = x
        R[plane * h + 1 : plane * h + shaft : 2, 2 * plane + 1] = 1.0
    return R


def free_rigid_body_modes(system: System) -> np.ndarray:
    """The rigid-body motions that no bearing resists, columns (n, 0 .. 4).

    Four for a rotor on no bearings, two (a tilt about it per plane) on one bearing, none on
    two or more; found from the bearings' direct stiffnesses, not from the round-off of K.
    """
    R = rigid_body_modes(system)
    G = np.zeros((4, 4))
    for bearing, dofs in zip(system.bearings, system.bearing_dofs):
        Rb = R[dofs]  # rows (Y, Z) at the bearing
        G += Rb.T @ np.diag([np.max(np.abs(bearing.kyy)), np.max(np.abs(bearing.kzz))]) @ Rb
    lam, vec = np.linalg.eigh(G)
    free = lam <= 1e-12 * max(lam[-1], 0.0)
    return R @ vec[:, free]


#: Half-bandwidth of M and K with the DOFs in node order (Y, Γ, Z, B of node 1, then node 2, ...):
#: an element couples the eight DOFs of its two nodes, disks and bearings those of one node.
#: A pedestal's (Y_p, Z_p) follow its node's four, which widens the band by two.
_BAND = 7


def _node_order(system: System) -> np.ndarray:
    """The permutation from the plane-wise system order to node order (each pedestal after its node)."""
    h, n_fe = system.half, system.n_fe_nodes
    blocks = [[2 * k, 2 * k + 1, h + 2 * k, h + 2 * k + 1] for k in range(n_fe)]
    fe_of = {node: system.station_fe_node[node - 1] for node in system.user_nodes}
    for i, p in enumerate(system.pedestals):
        blocks[fe_of[p.node]] += [2 * n_fe + i, h + 2 * n_fe + i]
    return np.array([i for b in blocks for i in b])


def _lower_band(A, band: int = _BAND) -> np.ndarray | None:
    """LAPACK lower band storage of a symmetric sparse matrix, or None if it is not banded."""
    A = scipy.sparse.coo_matrix(A)
    if A.nnz and np.any((A.row - A.col)[A.data != 0] > band):
        return None
    A = A.tocsr()
    n = A.shape[0]
    ab = np.zeros((band + 1, n))
    for i in range(min(band + 1, n)):
        ab[i, : n - i] = A.diagonal(-i)
    return ab


def _extreme_eigenvalues(ab_K: np.ndarray, ab_M: np.ndarray, free: np.ndarray, iterations: int = 40, with_mode: bool = False):
    """λ_max and the smallest λ of K q = λ M q outside span(free), by power and inverse iteration.

    Both factorizations and all solves are banded, O(n); a LinAlgError means that M (or K + σM)
    is not positive definite in floating point.
    """
    n = ab_M.shape[1]
    chol_M = scipy.linalg.cholesky_banded(ab_M, lower=True, check_finite=False)
    x = np.random.default_rng(0).standard_normal(n)
    for _ in range(iterations):
        x = scipy.linalg.cho_solve_banded((chol_M, True), band_times(ab_K, x), check_finite=False)
        x /= np.linalg.norm(x)
    lam_max = (x @ band_times(ab_K, x)) / (x @ band_times(ab_M, x))
    # Inverse iteration with a tiny shift (K alone is singular on a rotor without bearings),
    # kept M-orthogonal to the free rigid-body motions, whose λ = 0 is not ill-conditioning.
    shift = 1e-13 * abs(lam_max)
    chol_S = scipy.linalg.cholesky_banded(ab_K + shift * ab_M, lower=True, check_finite=False)
    MP = np.column_stack([band_times(ab_M, f) for f in free.T]) if free.size else np.zeros((n, 0))
    G_inv = np.linalg.pinv(free.T @ MP) if free.size else None

    def deflate(v):
        return v - free @ (G_inv @ (MP.T @ v)) if free.size else v

    x = deflate(np.random.default_rng(1).standard_normal(n))
    for _ in range(iterations):
        x = deflate(scipy.linalg.cho_solve_banded((chol_S, True), band_times(ab_M, x), check_finite=False))
        x /= np.linalg.norm(x)
    lam_min = (x @ band_times(ab_K, x)) / (x @ band_times(ab_M, x))
    return (float(lam_max), float(lam_min), x) if with_mode else (float(lam_max), float(lam_min))


def _lowest_eigenpair(ab_K: np.ndarray, ab_M: np.ndarray, free: np.ndarray) -> tuple[float, np.ndarray]:
    """The smallest λ of K q = λ M q outside span(free) and its mode (banded, node order), as in
    :func:`_extreme_eigenvalues`; LinAlgError where M or K + σM is not positive definite."""
    _, lam_min, x = _extreme_eigenvalues(ab_K, ab_M, free, with_mode=True)
    return lam_min, x


def conditioning(system: System) -> tuple[float, float]:
    """Estimates of the condition number of M and of the eigenvalue spread of K q = λ M q.

    The spread is λ_max / λ_min of the symmetric part of K against M, leaving out the
    rigid-body motions that no bearing resists (λ = 0 by nature, not ill-conditioning):
    round-off moves the lowest eigenvalues by a relative ε times it, roughly. Both come from
    power and inverse iteration on the banded matrices (DOFs in node order), O(n), so that
    they cost nothing next to the assembly. inf where M (or K + a tiny shift) is not positive
    definite in floating point.
    """
    perm = _node_order(system)
    S = system.sparse
    M = S.M[perm][:, perm]
    K = (0.5 * (S.K + S.K.T)).tocsr()[perm][:, perm]
    band = _BAND + 2 if system.pedestals else _BAND
    ab_M, ab_K = _lower_band(M, band), _lower_band(K, band)
    if ab_M is None or ab_K is None:  # not an assembled FE model (a reduced one, say)
        return np.inf, np.inf
    eye = np.zeros_like(ab_M)
    eye[0] = 1.0
    try:
        m_max, m_min = _extreme_eigenvalues(ab_M, eye, np.zeros((M.shape[0], 0)))
        cond_M = m_max / m_min if m_min > 0 else np.inf
    except np.linalg.LinAlgError:
        return np.inf, np.inf
    try:
        lam_max, lam_min = _extreme_eigenvalues(ab_K, ab_M, free_rigid_body_modes(system)[perm])
    except np.linalg.LinAlgError:
        return cond_M, np.inf
    return cond_M, (lam_max / lam_min if lam_min > 0 else np.inf)


def _node_band(system: System) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(perm, ab_K, ab_M): the symmetric part of K and M in node order, lower band storage, as
    :func:`conditioning` takes them; None for a system that is not a banded FE model."""
    perm = _node_order(system)
    S = system.sparse  # never the dense arrays: a large model's would not fit
    M = S.M[perm][:, perm]
    K = (0.5 * (S.K + S.K.T)).tocsr()[perm][:, perm]
    band = _BAND + 2 if system.pedestals else _BAND
    ab_M, ab_K = _lower_band(M, band), _lower_band(K, band)
    if ab_M is None or ab_K is None:
        return None
    return perm, ab_K, ab_M


def lowest_mode_accuracy(system: System) -> LowestModeAccuracy | None:
    """Bounds on the round-off error of the lowest natural frequency of an assembled system.

    The lowest mode comes from the inverse iteration of :func:`conditioning`
    on the banded matrices (O(n)); the componentwise bound is O(n) on them; the state-space
    bound (:mod:`rotorsim.accuracy`) is dense and computed below ``STATE_SPACE_MAX_DOF`` DOFs only.  None where there
    is no estimate (a reduced system, or M or K + a tiny shift not positive definite in floating
    point, which the caller reports).

    Notes
    -----
    What each bound covers, and its calibration, are in :mod:`rotorsim.accuracy` and
    docs/reliability.md.  Higher modes have smaller relative errors as a rule (their λ is
    larger against the same round-off), which the calibration checks on the three lowest.
    """
    banded = _node_band(system)
    if banded is None:
        return None
    perm, ab_K, ab_M = banded
    try:
        lam, x_perm = _lowest_eigenpair(ab_K, ab_M, free_rigid_body_modes(system)[perm])
    except np.linalg.LinAlgError:
        return None
    if not lam > 0:
        return None
    # An estimate of round-off must not itself warn: entries near the ends of the float range
    # (a Young's modulus of 1e-300, say) overflow or cast NaN inside it; a bound that is not
    # finite is reported as 100 % (LowestModeAccuracy.bound caps at 1).
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        comp = componentwise_bound(ab_K, ab_M, x_perm, lam)
        state = None
        if system.ndof < STATE_SPACE_MAX_DOF:
            K, M = (np.asarray(A)[np.ix_(perm, perm)] for A in (system.K, system.M))
            try:
                state = sum(state_space_bound(K, M, ab_M, x_perm, lam))
            except (np.linalg.LinAlgError, ValueError):
                state = math.inf
    comp, state = (x if x is None or math.isfinite(x) else math.inf for x in (float(comp), state))
    return LowestModeAccuracy(math.sqrt(lam), comp, None if state is None else float(state))


def _warn_if_ill_conditioned(system: System) -> None:
    if not all(np.all(np.isfinite(A.data)) for A in (system.sparse.M, system.sparse.K)):
        warnings.warn("the assembled M or K holds inf or nan: every result will be nan", IllConditionedWarning, stacklevel=3)
        return
    try:
        cond_M, cond_K = conditioning(system)
    except (np.linalg.LinAlgError, ValueError):
        return  # no estimate: say nothing rather than fail an assembly that succeeded
    if np.isinf(cond_K):
        # Not positive definite: round-off at cond >~ 1e16, or a stiffness that is indefinite
        # by itself (hysteresis as printed); only the first is ill-conditioning.
        if _indefinite(system):
            cond_K = 0.0
    if not np.isfinite(cond_M) or cond_M > 1e14:
        shown = f"about {cond_M:.1e}" if np.isfinite(cond_M) else "not positive definite"
        warnings.warn(
            f"the mass matrix M is singular ({shown}): nodes without mass or rotary inertia; the eigenvalue "
            "analyses and the simulator will return garbage or fail",
            IllConditionedWarning,
            stacklevel=3,
        )
    elif not np.isfinite(cond_K):
        warnings.warn(
            "ill-conditioned model: K + a tiny shift is not positive definite in floating point, so round-off "
            "is of the order of the lowest eigenvalues of K q = λ M q: the lowest natural frequencies and critical "
            f"speeds may be wrong altogether. {_CAUSES}",
            IllConditionedWarning,
            stacklevel=3,
        )
    else:
        accuracy = lowest_mode_accuracy(system)
        if accuracy is not None and accuracy.bound > ACCURACY_LIMIT:
            shown = f"by up to a relative {accuracy.bound:.1e}" if accuracy.bound < 1.0 else "by 100 % or more"
            warnings.warn(
                f"ill-conditioned model: round-off may move the lowest natural frequency ({accuracy.natural_frequency:.4g} "
                f"rad/s at Ω = 0) {shown}: a bound, {SAFETY_FACTOR:g} × the first-order estimates "
                f"({_bound_parts(accuracy)}); measured errors were at most 0.8 of such bounds, typically 1e-4 of them. {_CAUSES}",
                IllConditionedWarning,
                stacklevel=3,
            )


_CAUSES = (
    "Typical causes: very short or very stiff elements next to long ones, bearings many orders stiffer "
    "than the shaft, a very fine mesh, nearly massless nodes."
)


def _bound_parts(accuracy) -> str:
    parts = [f"{accuracy.componentwise:.1e} from round-off in the entries of K and M"]
    if accuracy.state_space is not None:
        parts.append(f"{accuracy.state_space:.1e} from the dense state-space eigensolver of the whirl speeds")
    return ", ".join(parts)


def _indefinite(system: System) -> bool:
    """True if the symmetric part of K has an eigenvalue below −1e-8 of its largest (not round-off)."""
    K = 0.5 * (system.sparse.K + system.sparse.K.T)
    if system.ndof <= 400:
        lam = np.linalg.eigvalsh(K.toarray())
        return bool(lam[0] < -1e-8 * max(abs(lam[-1]), 1e-300))
    import scipy.sparse.linalg

    try:
        low = scipy.sparse.linalg.eigsh(K.tocsc(), k=1, which="SA", return_eigenvectors=False, tol=1e-6, maxiter=5000)[0]
        high = scipy.sparse.linalg.eigsh(K.tocsc(), k=1, which="LA", return_eigenvectors=False, tol=1e-6, maxiter=5000)[0]
    except scipy.sparse.linalg.ArpackNoConvergence:
        return False
    return bool(low < -1e-8 * max(abs(high), 1e-300))


def _polar(rotor: Rotor) -> list[float]:
    """Polar mass moments: the disks' ρIx and each element's ρ(Iy + Iz) ℓ (kg m²)."""
    out = [d.Ix for d in rotor.inertias]
    out += [e.material.density * (e.Iy + e.Iz) * e.length for x in rotor.elements for e in (x, *x.layers)]
    return out


def deflected_shape(system: System, q: np.ndarray, points_per_element: int = 8) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Axial positions x (m) and translations Y(x), Z(x) along the shaft for system DOFs ``q``.

    ``q`` are physical DOFs (for a reduced system, map ξ through ``system.basis`` first);
    real or complex.  Each finite element is sampled at ``points_per_element`` + 1 points
    with its own shape functions (:func:`rotorsim.elements.shaft.deflection`), the shared
    end points once.
    """
    fe_elements = [fe for element in system.rotor.elements for fe in element.split()]
    n_fe = system.n_fe_nodes
    xi = np.linspace(0.0, 1.0, points_per_element + 1)
    xs, ys, zs = [system.node_x[:1]], [], []
    for e, element in enumerate(fe_elements):
        y, z = deflection(element, system.rotor.options, q[element_dofs(e, n_fe, len(system.pedestals))], xi)
        first = 0 if e == 0 else 1
        xs.append(system.node_x[e] + xi[1:] * element.length)
        ys.append(y[first:])
        zs.append(z[first:])
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(zs)
