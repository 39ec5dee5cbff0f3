"""The modal body: lumped-mass modal data of one flexible body (immutable)."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from . import _core

__all__ = ["ModalBody"]


def _array(name: str, value, ndim: int) -> np.ndarray:
    try:
        arr = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"invalid {name}: expected a float array of {ndim} dimensions, got {type(value).__name__}") from exc
    if arr.ndim != ndim:
        raise ValueError(f"invalid {name}: expected {ndim} dimensions, got shape {arr.shape}")
    return arr


class ModalBody:
    """Lumped-mass modal data of one flexible body, in the body frame Oxyz.

    Parameters
    ----------
    nodes : (N, 3) array, m
        Undeformed nodal positions r_f relative to the reference point O.
    mass : (N,) array, kg
        Lumped nodal masses.
    modes : (N, 3, n) array, m per unit q
        Translational mode shapes Φ, mass-normalised (Φᵀ M Φ = I, Eq. 47).
    omega : (n,) array, rad/s
        Modal angular frequencies Ω.
    rotations : (N, 3, n) array, optional
        Nodal rotation vectors per unit q (for a deflection w along z, θx = ∂w/∂y,
        θy = −∂w/∂x); needed by follower forces.
    area : (N,) array, m², optional
        Area carried by each node for pressure loads.
    normals : (N, 3) array, optional
        Unit nodal normals (default +z).
    probes : dict name -> node index, optional
        Named nodes, e.g. "hub", "tip1".."tip4".
    parents : (N,) int array, optional
        Foreshortening path tree: the node before each node on its path from O, -1 at a
        root.  Default: each node's nearest node closer to the hub (docs/formulation.md §2).
    normalize : bool
        Scale each mode to unit modal mass instead of rejecting unnormalised modes.
    """

    def __init__(
        self,
        nodes,
        mass,
        modes,
        omega,
        *,
        rotations=None,
        area=None,
        normals=None,
        probes: Mapping[str, int] | None = None,
        parents=None,
        normalize: bool = False,
    ):
        nodes = _array("nodes", nodes, 2)
        mass = _array("mass", mass, 1)
        omega = _array("omega", np.atleast_1d(omega) if np.ndim(omega) == 0 else omega, 1)
        modes = _array("modes", modes, 3)
        rotations = None if rotations is None else _array("rotations", rotations, 3)
        area = None if area is None else _array("area", area, 1)
        normals = None if normals is None else _array("normals", normals, 2)
        probes = {} if probes is None else {str(k): int(v) for k, v in dict(probes).items()}
        parent_list = None if parents is None else [int(p) for p in np.asarray(parents).ravel()]
        self._core = _core.ModalBody(
            nodes, mass, modes, omega,
            rotations=rotations, area=area, normals=normals, probes=probes,
            parents=parent_list, normalize=bool(normalize),
        )
        self.nodes = nodes
        self.mass = mass
        self.modes = np.asarray(self._core.modes())
        self.omega = omega
        rot = self._core.rotations()
        self.rotations = None if rot is None else np.asarray(rot)
        self.area = np.zeros(len(mass)) if area is None else area
        self.normals = np.tile([0.0, 0.0, 1.0], (len(mass), 1)) if normals is None else normals / np.linalg.norm(normals, axis=1, keepdims=True)
        self.probes = probes
        self.parents = np.asarray(self._core.parents(), dtype=np.int64)
        for arr in (self.nodes, self.mass, self.modes, self.omega, self.area, self.normals, self.parents):
            arr.setflags(write=False)
        if self.rotations is not None:
            self.rotations.setflags(write=False)
        m, c, j = self._core.mass_properties()
        self._mass_properties = (float(m), np.asarray(c), np.asarray(j))

    @property
    def n_modes(self) -> int:
        """Number of modes n."""
        return self._core.n_modes

    @property
    def n_nodes(self) -> int:
        """Number of nodes N."""
        return self._core.n_nodes

    @property
    def total_mass(self) -> float:
        """Total mass, kg."""
        return self._mass_properties[0]

    @property
    def center_of_mass(self) -> np.ndarray:
        """Centre of mass in Oxyz (3,), m."""
        return self._mass_properties[1].copy()

    @property
    def inertia(self) -> np.ndarray:
        """Inertia tensor about O (3, 3), kg m²."""
        return self._mass_properties[2].copy()

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Modal frequencies Ω/2π (n,), Hz."""
        return self.omega / (2.0 * np.pi)

    @property
    def modal_mass(self) -> np.ndarray:
        """Modal mass matrix Σ m Φᵀ Φ (n, n) (Eq. 47)."""
        return np.asarray(self._core.modal_mass())

    def probe_index(self, probe) -> int:
        """Node index of a probe name or a node index."""
        if isinstance(probe, (int, np.integer)):
            if not 0 <= int(probe) < self.n_nodes:
                raise ValueError(f"invalid probe: expected a node index in [0, {self.n_nodes}), got {probe}")
            return int(probe)
        if probe not in self.probes:
            raise ValueError(f"invalid probe: expected one of {sorted(self.probes)} or a node index, got {probe!r}")
        return self.probes[probe]

    def save(self, path) -> None:
        """Write the body to an .npz file."""
        extra = {}
        if self.rotations is not None:
            extra["rotations"] = self.rotations
        np.savez_compressed(
            Path(path), nodes=self.nodes, mass=self.mass, modes=self.modes, omega=self.omega,
            area=self.area, normals=self.normals, parents=self.parents,
            probe_names=np.array(list(self.probes.keys()), dtype=str),
            probe_nodes=np.array(list(self.probes.values()), dtype=np.int64), **extra,
        )

    @classmethod
    def load(cls, path) -> "ModalBody":
        """Read a body written by :meth:`save`."""
        with np.load(Path(path), allow_pickle=False) as f:
            probes = dict(zip((str(s) for s in f["probe_names"]), (int(i) for i in f["probe_nodes"])))
            return cls(
                f["nodes"], f["mass"], f["modes"], f["omega"],
                rotations=f["rotations"] if "rotations" in f else None,
                area=f["area"], normals=f["normals"], probes=probes, parents=f["parents"],
            )

    def __repr__(self) -> str:
        return f"ModalBody(n_nodes={self.n_nodes}, n_modes={self.n_modes}, total_mass={self.total_mass:.6g} kg)"
