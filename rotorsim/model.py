"""Input dataclasses of the rotor model, in SI units.

A :class:`Rotor` is a chain of :class:`ShaftElement` between stations (nodes),
carrying :class:`Disk`, :class:`PointMass` and support components at nodes: bearings,
springs, dampers and rigid supports (all :class:`Bearing`, named by ``kind``), the
bearings of a node optionally on a :class:`Pedestal`.  Node numbers
are 1-based as in the paper: a rotor of ``n`` shaft elements has nodes ``1 .. n+1``;
element ``i`` joins nodes ``i`` and ``i+1``.  An element may be subdivided into
equal finite elements (``subdivisions``) without changing the node numbers the
user refers to: the extra finite-element nodes are internal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


class ModelError(ValueError):
    """An invalid rotor model; the message names the offending item and what is allowed."""


@dataclass(frozen=True)
class Material:
    """Isotropic elastic material.

    Parameters
    ----------
    name : str
        Label used in error messages and scenario files.
    young_modulus : float
        Young's modulus E (Pa).
    density : float
        Mass density ρ (kg/m³).
    poisson_ratio : float
        Poisson's ratio ν (-); sets G = E / (2 (1 + ν)) unless ``shear_modulus`` is given.
    shear_modulus : float or None
        Shear modulus G (Pa).
    """

    name: str
    young_modulus: float
    density: float
    poisson_ratio: float = 0.3
    shear_modulus: float | None = None

    @property
    def G(self) -> float:
        """Shear modulus G (Pa)."""
        if self.shear_modulus is not None:
            return self.shear_modulus
        return self.young_modulus / (2.0 * (1.0 + self.poisson_ratio))


def round_shear_factor(poisson_ratio: float) -> float:
    """Cowper's shear factor of a solid circular section, 6(1+ν)/(7+6ν) (7.8/8.8 at ν = 0.3)."""
    return 6.0 * (1.0 + poisson_ratio) / (7.0 + 6.0 * poisson_ratio)


def rectangular_shear_factor(poisson_ratio: float) -> float:
    """Cowper's shear factor of a solid rectangle, 10(1+ν)/(12+11ν) (13.0/15.3 at ν = 0.3)."""
    return 10.0 * (1.0 + poisson_ratio) / (12.0 + 11.0 * poisson_ratio)


@dataclass(frozen=True)
class ShaftElement:
    """A uniform Timoshenko shaft element (Sec. 2.2, App. B).

    Parameters
    ----------
    length : float
        Element length ℓ (m).
    area : float
        Cross-section area A (m²).
    Iy, Iz : float
        Principal second moments of area about the principal y and z axes (m⁴);
        ``Iz`` governs bending in the XY plane (EIz, φz), ``Iy`` in the XZ plane.
    material : Material
    shear_factor : float
        Shear form factor k' (-) (Cowper: 7.8/8.8 round, 13.0/15.3 rectangular).
    principal_angle : float
        Angle θ of the principal axes relative to the rotating axes b, c (rad),
        Eqs. (B-2, B-3): the principal coordinates are q_p = Q q with Q of Eq. (B-3).
    internal_viscous : float
        Internal viscous damping coefficient η_v (s), Eqs. (15, 16, 19).
    loss_factor : float
        Hysteretic loss factor η_h (-), Eqs. (14, 19).
    eccentricity : tuple of 4 floats
        Distributed mass-centre eccentricity (Y_m(0), Z_m(0), Y_m(ℓ), Z_m(ℓ)) in the
        rotating frame (m), linear along the element, Eq. (21).
    subdivisions : int
        Number of equal finite elements this element is meshed into.
    layers : tuple of ShaftElement
        Further sections of the same length between the same two nodes, assembled in
        parallel with this one (their matrices add): a sleeve or a hub modelled as a
        concentric shaft layer, as ROSS's elements sharing a node number.  A layer has no
        layers or subdivisions of its own (it is meshed with this element).
    """

    length: float
    area: float
    Iy: float
    Iz: float
    material: Material
    shear_factor: float
    principal_angle: float = 0.0
    internal_viscous: float = 0.0
    loss_factor: float = 0.0
    eccentricity: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    subdivisions: int = 1
    layers: tuple[ShaftElement, ...] = ()

    def __post_init__(self):
        for layer in self.layers:
            if layer.layers or layer.subdivisions != 1 or layer.length != self.length:
                raise ModelError(
                    f"a layer of a shaft element must have its length ({self.length} m), no subdivisions and no "
                    f"layers of its own; got length {layer.length} m, subdivisions {layer.subdivisions}"
                )

    @classmethod
    def round(cls, length: float, radius: float, material: Material, **kwargs) -> ShaftElement:
        """Solid circular element of the given radius (m); shear factor from Cowper unless given."""
        kwargs.setdefault("shear_factor", round_shear_factor(material.poisson_ratio))
        inertia = math.pi * radius**4 / 4.0
        return cls(length=length, area=math.pi * radius**2, Iy=inertia, Iz=inertia, material=material, **kwargs)

    def split(self) -> list[ShaftElement]:
        """The ``subdivisions`` equal finite elements of this element, eccentricity interpolated."""
        n = self.subdivisions
        if n == 1:
            return [self]
        y0, z0, y1, z1 = self.eccentricity
        layer_parts = [
            ShaftElement(**{**{f: getattr(layer, f) for f in _ELEMENT_FIELDS}, "subdivisions": n}).split()
            for layer in self.layers
        ]
        parts = []
        for i in range(n):
            a, b = i / n, (i + 1) / n
            ecc = (y0 + (y1 - y0) * a, z0 + (z1 - z0) * a, y0 + (y1 - y0) * b, z0 + (z1 - z0) * b)
            parts.append(
                ShaftElement(
                    length=self.length / n,
                    area=self.area,
                    Iy=self.Iy,
                    Iz=self.Iz,
                    material=self.material,
                    shear_factor=self.shear_factor,
                    principal_angle=self.principal_angle,
                    internal_viscous=self.internal_viscous,
                    loss_factor=self.loss_factor,
                    eccentricity=ecc,
                    layers=tuple(lp[i] for lp in layer_parts),
                )
            )
        return parts


_ELEMENT_FIELDS = (
    "length", "area", "Iy", "Iz", "material", "shear_factor", "principal_angle", "internal_viscous", "loss_factor",
    "eccentricity",
)  # fmt: skip


@dataclass(frozen=True)
class Disk:
    """A rigid disk at a node (Sec. 2.1, App. A).

    Parameters
    ----------
    node : int
        1-based node number.
    mass : float
        Mass m^d (kg).
    Ix, Iy, Iz : float
        Mass moments of inertia ρIx (polar), ρIy, ρIz (kg m²), Eq. (1).
    Iyz : float
        Product of inertia ρIyz (kg m²), entering Eq. (1) as −ρIyz ω_y ω_z.
    eccentricity : tuple of 2 floats
        Mass-centre location (Y_m, Z_m) in the rotating frame (m), Eq. (3).
    """

    node: int
    mass: float
    Ix: float = 0.0
    Iy: float = 0.0
    Iz: float = 0.0
    Iyz: float = 0.0
    eccentricity: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class PointMass:
    """A lumped mass at a node, optionally with polar and transverse mass moments of inertia.

    Physically a rigid disk with ρIy = ρIz and no eccentricity: it enters Eq. (25)
    through the disk matrices of App. A (:meth:`as_disk`), added mass m and, with
    inertia, the gyroscopic coupling of ρI_o = ρIx − 2ρIt.

    Parameters
    ----------
    node : int
        1-based node number.
    mass : float
        Mass m (kg).
    polar_inertia : float
        Polar mass moment of inertia ρIx about the shaft axis (kg m²).
    transverse_inertia : float
        Transverse (diametral) mass moment of inertia ρIy = ρIz (kg m²).
    """

    node: int
    mass: float
    polar_inertia: float = 0.0
    transverse_inertia: float = 0.0

    def as_disk(self) -> Disk:
        """The equivalent symmetric rigid disk (same node, mass and inertias, no eccentricity)."""
        return Disk(self.node, self.mass, self.polar_inertia, self.transverse_inertia, self.transverse_inertia)


#: What a support element is, for its name in messages, outputs and scenario keys: a bearing,
#: a spring or a damper to ground (stationary frame), a rigid (very stiff) support, the
#: support of a pedestal to ground (:attr:`Pedestal.support`).
SUPPORT_KINDS = ("bearing", "spring", "damper", "rigid support", "pedestal support")

#: Names of a bearing's coefficients, stiffness (N/m) then damping (N s/m), stationary frame.
BEARING_COEFFICIENTS = ("kyy", "kyz", "kzy", "kzz", "cyy", "cyz", "czy", "czz")
#: What a speed-dependent bearing does outside its table: refuse, hold the end values, or
#: extend the end segments linearly.
BEARING_EXTRAPOLATION = ("error", "hold", "linear")
#: How a speed-dependent bearing's table is read between its speeds: piecewise linear, or
#: the shape-preserving piecewise cubic Hermite interpolant (PCHIP, ROSS's default).
BEARING_INTERPOLATION = ("linear", "pchip")


@dataclass(frozen=True)
class Bearing:
    """A linear bearing at a node, coefficients in the stationary frame.

    The force on the shaft is ``f = −K_s q − C_s q̇`` with ``q = (y, z)`` at the node,
    ``K_s = [[kyy, kyz], [kzy, kzz]]`` and ``C_s`` alike.  An isotropic bearing
    (kyy = kzz, kzy = −kyz, the same for c) gives the constant rotating-frame
    coefficients of Eq. (24); any other makes them periodic in the spin angle.

    Coefficients are constant, or tabulated against the spin speed: with ``speeds``
    (rad/s, strictly increasing) each coefficient is a tuple of as many values (or one
    number, the same at every speed), interpolated linearly in between, or by PCHIP
    (:func:`rotorsim.elements.bearing.stationary_coefficients`).

    Parameters
    ----------
    node : int
        1-based node number.
    kyy, kyz, kzy, kzz : float or tuple of float
        Stiffness coefficients (N/m).
    cyy, cyz, czy, czz : float or tuple of float
        Damping coefficients (N s/m).
    speeds : tuple of float
        Spin speeds Ω of the table (rad/s); empty for constant coefficients.
    extrapolation : {"error", "hold", "linear"}
        Outside the table's speeds: a ValueError naming the bearing and the range
        (default), the end values held, or the end segments extended linearly (with
        ``interpolation = "pchip"``: along the interpolant's end slopes).
    kind : {"bearing", "spring", "damper", "rigid support", "pedestal support"}
        What the element is in the machine (:data:`SUPPORT_KINDS`): the physics is the same
        (a linear stationary-frame force on the node), the name is the one used in
        messages.  Build springs, dampers and rigid supports with :meth:`spring`,
        :meth:`damper` and :func:`rotorsim.elements.bearing.rigid_support`.
    interpolation : {"linear", "pchip"}
        Between the table's speeds: piecewise linear (default), or the shape-preserving
        piecewise cubic Hermite interpolant of Fritsch and Carlson (``scipy.interpolate.
        PchipInterpolator``; linear with two speeds), as ROSS's default.
    """

    node: int
    kyy: float | tuple[float, ...]
    kzz: float | tuple[float, ...]
    kyz: float | tuple[float, ...] = 0.0
    kzy: float | tuple[float, ...] = 0.0
    cyy: float | tuple[float, ...] = 0.0
    czz: float | tuple[float, ...] = 0.0
    cyz: float | tuple[float, ...] = 0.0
    czy: float | tuple[float, ...] = 0.0
    speeds: tuple[float, ...] = ()
    extrapolation: str = "error"
    kind: str = "bearing"
    interpolation: str = "linear"

    def __post_init__(self):
        where = self.label
        if self.kind not in SUPPORT_KINDS:
            raise ModelError(f"{where}: kind must be one of {', '.join(SUPPORT_KINDS)}, got {self.kind!r}")
        if self.extrapolation not in BEARING_EXTRAPOLATION:
            raise ModelError(
                f"{where}: extrapolation must be one of {', '.join(BEARING_EXTRAPOLATION)}, got {self.extrapolation!r}"
            )
        if self.interpolation not in BEARING_INTERPOLATION:
            raise ModelError(
                f"{where}: interpolation must be one of {', '.join(BEARING_INTERPOLATION)}, got {self.interpolation!r}"
            )
        speeds = tuple(float(s) for s in self.speeds)
        object.__setattr__(self, "speeds", speeds)
        if not speeds:
            for name in BEARING_COEFFICIENTS:
                if isinstance(getattr(self, name), (tuple, list)):
                    raise ModelError(f"{where}: {name} is a table but the bearing has no speeds; give speeds (rad/s) too")
            return
        if any(b <= a for a, b in zip(speeds, speeds[1:])):
            raise ModelError(f"{where}: speeds must increase strictly, got {list(speeds)}")
        for name in BEARING_COEFFICIENTS:
            value = getattr(self, name)
            values = tuple(float(v) for v in value) if isinstance(value, (tuple, list)) else (float(value),) * len(speeds)
            if len(values) != len(speeds):
                raise ModelError(f"{where}: {name} has {len(values)} values for {len(speeds)} speeds; give one per speed")
            object.__setattr__(self, name, values)

    @classmethod
    def isotropic(
        cls, node: int, k, c=0.0, k_yz=0.0, c_yz=0.0, speeds=(), extrapolation="error", interpolation="linear"
    ) -> Bearing:
        """Isotropic bearing of Eq. (24): k = kyy = kzz, k_yz = −k_zy, c and c_yz alike (numbers or tables)."""

        def minus(x):
            return tuple(-v for v in x) if isinstance(x, (tuple, list)) else -x

        return cls(
            node=node, kyy=k, kzz=k, kyz=k_yz, kzy=minus(k_yz), cyy=c, czz=c, cyz=c_yz, czy=minus(c_yz),
            speeds=tuple(speeds), extrapolation=extrapolation, interpolation=interpolation,
        )  # fmt: skip

    @classmethod
    def spring(cls, node: int, k=None, *, kyy=None, kzz=None, kyz=0.0, kzy=0.0) -> Bearing:
        """A linear spring from the node to ground, stationary frame (N/m): isotropic ``k`` or kyy, kzz, kyz, kzy."""
        kyy, kzz = _direct(node, "spring", "k", k, kyy, kzz)
        return cls(node=node, kyy=kyy, kzz=kzz, kyz=kyz, kzy=kzy, kind="spring")

    @classmethod
    def damper(cls, node: int, c=None, *, cyy=None, czz=None, cyz=0.0, czy=0.0) -> Bearing:
        """A linear viscous damper from the node to ground, stationary frame (N s/m): ``c`` or cyy, czz, cyz, czy."""
        cyy, czz = _direct(node, "damper", "c", c, cyy, czz)
        return cls(node=node, kyy=0.0, kzz=0.0, cyy=cyy, czz=czz, cyz=cyz, czy=czy, kind="damper")

    @property
    def label(self) -> str:
        """How messages name this element: ``"<kind> at node <n>"``."""
        return f"{self.kind} at node {self.node}"

    @property
    def is_speed_dependent(self) -> bool:
        """True if the coefficients are tabulated against the spin speed."""
        return bool(self.speeds)

    @property
    def is_isotropic(self) -> bool:
        """True if isotropic at every speed (linear interpolation keeps the form between points)."""
        return self.kyy == self.kzz and self.kzy == _negated(self.kyz) and self.cyy == self.czz and self.czy == _negated(self.cyz)

    @property
    def has_cross_coupling(self) -> bool:
        """True if any cross-coupled coefficient (kyz, kzy, cyz, czy) is non-zero at some speed."""
        return any(any(_values(getattr(self, n))) for n in ("kyz", "kzy", "cyz", "czy"))

    def largest_coefficient(self) -> float:
        """The largest magnitude among the coefficients over the table (N/m or N s/m)."""
        return max(abs(v) for n in BEARING_COEFFICIENTS for v in _values(getattr(self, n)))


def _direct(node, kind, symbol, iso, yy, zz):
    """The direct coefficients of a spring or damper given isotropically (``iso``) or per direction."""
    if iso is not None:
        if yy is not None or zz is not None:
            raise ModelError(f"{kind} at node {node}: give {symbol} (isotropic) or {symbol}yy and {symbol}zz, not both")
        return iso, iso
    if yy is None or zz is None:
        raise ModelError(f"{kind} at node {node}: give {symbol} (isotropic) or both {symbol}yy and {symbol}zz")
    return yy, zz


@dataclass(frozen=True)
class Pedestal:
    """A pedestal: a mass between the bearings of a node and ground, on its own support.

    The pedestal has its own stationary DOFs (y, z); every support element at ``node``
    (bearing, spring, damper, rigid support) then acts between the shaft and the
    pedestal, on their relative motion, and the pedestal's support acts between the
    pedestal and ground.  In rotating coordinates the pedestal's DOFs are resolved in R
    like the shaft's, so that an isotropic pedestal keeps Eq. (25) time-invariant
    (:func:`rotorsim.assembly.assemble`); an anisotropic support makes it periodic, as
    an anisotropic bearing does.

    Parameters
    ----------
    node : int
        1-based node whose bearings sit on the pedestal.
    mass : float
        Pedestal mass m_p (kg), the same in y and z.
    kyy, kzz, kyz, kzy : float
        Stiffness of the pedestal's support to ground, stationary frame (N/m).
    cyy, czz, cyz, czy : float
        Damping of the pedestal's support to ground (N s/m).
    """

    node: int
    mass: float
    kyy: float
    kzz: float
    kyz: float = 0.0
    kzy: float = 0.0
    cyy: float = 0.0
    czz: float = 0.0
    cyz: float = 0.0
    czy: float = 0.0

    @classmethod
    def isotropic(cls, node: int, mass: float, k: float, c: float = 0.0) -> Pedestal:
        """A pedestal on an isotropic support of stiffness k (N/m) and damping c (N s/m)."""
        return cls(node=node, mass=mass, kyy=k, kzz=k, cyy=c, czz=c)

    @property
    def support(self) -> Bearing:
        """The pedestal's support to ground as a bearing-like element (same physics, Eq. 24)."""
        names = ("kyy", "kzz", "kyz", "kzy", "cyy", "czz", "cyz", "czy")
        return Bearing(node=self.node, **{n: getattr(self, n) for n in names}, kind="pedestal support")

    @property
    def inertia(self) -> Disk:
        """The pedestal's mass as a point mass (no rotary inertia): in R it has the point mass's M, G, N."""
        return Disk(self.node, self.mass)


def _values(x) -> tuple[float, ...]:
    return x if isinstance(x, tuple) else (x,)


def _negated(x):
    return tuple(-v for v in x) if isinstance(x, tuple) else -x


@dataclass(frozen=True)
class ModelOptions:
    """Switches of the finite-element model.

    Parameters
    ----------
    rotary_inertia : bool
        Include the rotary inertia of the shaft sections (ρIy, ρIz terms of Eq. 11).
    shear : bool
        Include transverse shear (Timoshenko, φ ≠ 0); off gives Rayleigh/Euler beams.
    hysteresis : {"paper", "complex"}
        "paper": Eq. (19) as printed (a circulatory stiffness that only dissipates for
        motion whirling backward relative to the shaft; see PAPER-NOTES).  "complex":
        for the frequency-domain analyses, K(1 + jη_h) per plane with the sign of the
        relative whirl frequency, which dissipates for either sense.
    gravity_load : {"lumped", "consistent"}
        Shaft weight lumped half to each node (Eq. 22, as in the paper) or the
        consistent load vector of the shape functions.
    """

    rotary_inertia: bool = True
    shear: bool = True
    hysteresis: str = "paper"
    gravity_load: str = "lumped"


@dataclass(frozen=True)
class Rotor:
    """A rotor-bearing system: shaft elements in axial order, disks, point masses and supports at nodes.

    ``bearings`` holds every support element (bearings, springs, dampers, rigid supports,
    told apart by :attr:`Bearing.kind`); ``pedestals`` carry the supports of their node.
    """

    elements: tuple[ShaftElement, ...]
    disks: tuple[Disk, ...] = ()
    bearings: tuple[Bearing, ...] = ()
    options: ModelOptions = field(default_factory=ModelOptions)
    point_masses: tuple[PointMass, ...] = ()
    pedestals: tuple[Pedestal, ...] = ()

    @property
    def inertias(self) -> tuple[Disk, ...]:
        """The rigid bodies at nodes: the disks, then the point masses as symmetric disks."""
        return tuple(self.disks) + tuple(p.as_disk() for p in self.point_masses)

    @property
    def n_nodes(self) -> int:
        """Number of user nodes (element ends): len(elements) + 1."""
        return len(self.elements) + 1

    @property
    def is_axisymmetric(self) -> bool:
        """True if every element is round (Iy = Iz) and every disk has ρIy = ρIz, ρIyz = 0."""
        return all(e.Iy == e.Iz for x in self.elements for e in (x, *x.layers)) and all(
            d.Iy == d.Iz and d.Iyz == 0 for d in self.disks
        )
