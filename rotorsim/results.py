"""Time-domain results: the arrays a simulation produces and a replay returns.

One source for the name, unit and description of every recorded variable
(:data:`VARIABLES`, :data:`NODE_VARIABLES`, :data:`BEARING_VARIABLES`); the MCAP
schema and the FMU's modelDescription are generated from these tables.

Conventions
-----------
* Node numbers are 1-based, as in the paper (a shaft of ``n`` elements has nodes
  ``1 .. n+1``); array axes are 0-based (``result.stationary.y[:, k]`` is node
  ``result.nodes[k]``).
* Per node: ``y``, ``z`` translations (m); ``gamma`` = Γ = ∂y/∂x and ``beta`` =
  B = ∂z/∂x slopes (rad).  ``stationary`` holds them in the ground frame S: oxyz,
  ``rotating`` in the frame R: OXYZ turned by the spin angle θ about x.
* Bearing forces are the forces the bearing exerts on the shaft, in the
  stationary frame (N).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .tables import Table, check_table

#: Scalar channels of a run: name -> (unit, description).
VARIABLES: dict[str, tuple[str, str]] = {
    "t": ("s", "simulated time"),
    "speed": ("rad/s", "spin speed Ω"),
    "angle": ("rad", "spin angle θ = ∫Ω dt of the rotating frame R relative to S"),
    "acceleration": ("rad/s2", "angular acceleration dΩ/dt"),
}

#: Per-node channels: name -> (unit, description).
NODE_VARIABLES: dict[str, tuple[str, str]] = {
    "y": ("m", "translation along y (Y in the rotating frame)"),
    "z": ("m", "translation along z (Z in the rotating frame)"),
    "gamma": ("rad", "rotation Γ about z: slope ∂y/∂x"),
    "beta": ("rad", "rotation B about -y: slope ∂z/∂x"),
}

#: Per-bearing channels: name -> (unit, description).
BEARING_VARIABLES: dict[str, tuple[str, str]] = {
    "fy": ("N", "force of the bearing on the shaft along y, stationary frame"),
    "fz": ("N", "force of the bearing on the shaft along z, stationary frame"),
}

#: Suffix of the rotating-frame node columns (``y_rot_3``) in CSV exports and logs.
ROT = "_rot"


def csv_columns(nodes: tuple[int, ...], bearing_nodes: tuple[int, ...]) -> list[str]:
    """Column names of a run's table: scalars, stationary then rotating node fields, bearings."""
    columns = list(VARIABLES)
    for suffix in ("", ROT):
        columns += [f"{name}{suffix}_{node}" for node in nodes for name in NODE_VARIABLES]
    columns += [f"{name}_{node}" for node in bearing_nodes for name in BEARING_VARIABLES]
    return columns


def simulation_table(result) -> Table:
    """:class:`SimulationResult`: the columns of ``rotorsim replay --csv``, SI units.

    Names as :func:`csv_columns` (``t``, ``speed``, ``y_3``, ``y_rot_3``, ``fy_2``, ...; units
    in the variable tables above).
    """
    columns = [np.asarray(getattr(result, name)) for name in VARIABLES]
    for motion in (result.stationary, result.rotating):
        columns += [getattr(motion, name)[:, k] for k in range(len(result.nodes)) for name in NODE_VARIABLES]
    columns += [getattr(result, "bearing_" + name)[:, k] for k in range(len(result.bearing_nodes)) for name in BEARING_VARIABLES]
    return check_table(dict(zip(csv_columns(result.nodes, result.bearing_nodes), columns, strict=True)))


@dataclass(frozen=True)
class NodeMotion:
    """Displacements of every node in one frame, each of shape (samples, nodes)."""

    y: np.ndarray
    z: np.ndarray
    gamma: np.ndarray
    beta: np.ndarray

    def radius(self) -> np.ndarray:
        """Radial displacement sqrt(y² + z²) per sample and node (m)."""
        return np.hypot(self.y, self.z)

    def at_node(self, k: int) -> NodeMotion:
        """The columns of array index ``k`` (0-based), each of shape (samples,)."""
        return NodeMotion(self.y[:, k], self.z[:, k], self.gamma[:, k], self.beta[:, k])


@dataclass(frozen=True)
class SimulationResult:
    """Samples of a time-domain run (see module docstring for conventions).

    Attributes
    ----------
    t, speed, angle, acceleration : ndarray, shape (samples,)
        Time (s), spin speed Ω (rad/s), spin angle θ (rad), dΩ/dt (rad/s²).
    stationary, rotating : NodeMotion
        Node displacements in the stationary frame S and the rotating frame R.
    bearing_fy, bearing_fz : ndarray, shape (samples, bearings)
        Bearing forces on the shaft, stationary frame (N).
    nodes : tuple of int
        1-based node numbers of the columns of the node arrays.
    bearing_nodes : tuple of int
        1-based node number of each bearing column.
    status : str
        "ok", "unstable" (stopped at the amplitude limit) or "failed" (solver).
    message : str
        Human-readable reason for a status other than "ok".
    """

    t: np.ndarray
    speed: np.ndarray
    angle: np.ndarray
    acceleration: np.ndarray
    stationary: NodeMotion
    rotating: NodeMotion
    bearing_fy: np.ndarray
    bearing_fz: np.ndarray
    nodes: tuple[int, ...]
    bearing_nodes: tuple[int, ...]
    status: str = "ok"
    message: str = ""
    info: dict = field(default_factory=dict)

    def to_dataframe(self):
        """A pandas DataFrame, one row per sample, SI columns (needs pandas; see :mod:`rotorsim.tables`)."""
        from .tables import to_dataframe  # pandas is imported there, when asked for

        return to_dataframe(simulation_table(self))

    @property
    def samples(self) -> int:
        return int(self.t.shape[0])

    def node_index(self, node: int) -> int:
        """Array column of 1-based ``node``; raises KeyError if not recorded."""
        try:
            return self.nodes.index(node)
        except ValueError:
            raise KeyError(f"node {node} is not in this result; recorded nodes: {list(self.nodes)}") from None

    def peaks(self) -> list[dict]:
        """Largest stationary-frame radius sqrt(y² + z²) of each node, with when it happened.

        The raw radius: it includes the static sag, start-up ringing and beating.  What
        a tracking filter shows (1×, 2× amplitude and phase vs speed, and their peaks)
        is in :mod:`rotorsim.orders`.
        """
        out = []
        radius = self.stationary.radius()
        for k, node in enumerate(self.nodes):
            if self.samples == 0:
                out.append({"node": node, "amplitude_m": 0.0, "t_s": 0.0, "speed_rpm": 0.0})
                continue
            i = int(np.argmax(radius[:, k]))
            out.append(
                {
                    "node": node,
                    "amplitude_m": float(radius[i, k]),
                    "t_s": float(self.t[i]),
                    "speed_rpm": float(self.speed[i] * 30.0 / np.pi),
                }
            )
        return out
