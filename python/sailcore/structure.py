"""The sail's structural model: the five-point connected square sail of Li, Ma & Wang
(2011), Sec. III, analysed by sailcore's own FE code (rust/sailcore-fe).

``SquareSail(**parameters)`` holds the parameters (defaults: the paper's sail);
``.analyze()`` runs pretension, pressure and the prestressed modes and returns a
``StructuralResult`` whose ``.body`` is a ``ModalBody``; ``.frequency_table()`` is the
Table 3 procedure.  ``default_sail(n_modes)`` is the paper's sail ready to simulate.
The model, its open geometric choices and its validation: docs/structure.md.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Iterable, Mapping

import numpy as np

from . import _core
from .body import ModalBody
from .simulator import StiffnessTable

__all__ = ["SquareSail", "StructuralResult", "MassProperties", "FilmStress", "default_sail", "PAPER_PRESSURE"]

#: Solar pressure of the paper at 1.5254e11 m (Sec. IV), Pa.
PAPER_PRESSURE = 9.12e-6


@dataclass(frozen=True)
class MassProperties:
    """Rigid-body mass properties of the lumped masses, reference (flat) configuration."""

    total_mass: float
    """kg"""
    center_of_mass: np.ndarray
    """(3,) in Oxyz, m"""
    inertia: np.ndarray
    """(3, 3) about O, kg m²"""


@dataclass(frozen=True)
class FilmStress:
    """Extremes of the film's Cauchy stress over its elements (constant-strain triangles)."""

    min_von_mises: float
    """Pa"""
    max_von_mises: float
    """Pa"""
    min_principal: float
    """Pa; ≥ 0 up to rounding with the tension-field law"""
    taut: int
    """number of biaxially stressed elements"""
    wrinkled: int
    """number of uniaxially stressed (wrinkled) elements"""
    slack: int
    """number of stress-free elements"""


class StructuralResult:
    """Outcome of ``SquareSail.analyze``.

    Attributes
    ----------
    body : ModalBody
        Modes about the final equilibrium; nodes are the equilibrium positions (r_f).
    frequencies_hz : (n,) array
    max_deflection : float
        Largest film displacement along z, m.
    max_boom_rotation : float
        Largest boom rotation, rad (the moderate-rotation beams want ≪ 1).
    mass_properties : MassProperties
    stress_pretension, stress_loaded : FilmStress
        Film stresses after pretension and at the final state.
    residual_norms : dict
        ``{"pretension": ‖R‖₂, "pressure": ‖R‖₂}`` in N on the free dofs (true internal forces).
    statics : dict
        Per step: residual norm and max, load norm, iterations, increments, slack cables.
    timings : dict
        Wall-clock split in s: build, pretension, pressure, modes, export.
    reference_nodes : (N, 3) array
        Flat, stress-free node positions, m.
    """

    def __init__(self, raw: Mapping):
        self.body = ModalBody(
            raw["nodes"], raw["mass"], raw["modes"], raw["omega"],
            rotations=raw["rotations"], area=raw["area"], normals=raw["normals"],
            probes=dict(raw["probes"]), parents=raw["parents"],
        )
        self.frequencies_hz = np.asarray(raw["omega"]) / (2.0 * np.pi)
        self.max_deflection = float(raw["max_deflection"])
        self.max_boom_rotation = float(raw["max_boom_rotation"])
        mp = raw["mass_properties"]
        self.mass_properties = MassProperties(float(mp["total_mass"]), np.asarray(mp["center_of_mass"]), np.asarray(mp["inertia"]))
        self.stress_pretension = FilmStress(**raw["stress_pretension"])
        self.stress_loaded = FilmStress(**raw["stress_loaded"])
        self.statics = {"pretension": dict(raw["pretension"]), "pressure": dict(raw["loading"])}
        self.residual_norms = {k: v["residual_norm"] for k, v in self.statics.items()}
        self.timings = dict(raw["timings"])
        self.acceleration = float(raw["acceleration"])
        self.reference_nodes = np.asarray(raw["reference_nodes"])
        self.parameters = dict(raw["parameters"])

    @property
    def min_von_mises(self) -> tuple[float, float]:
        """(after pretension, after pressure), Pa: the paper's 6854 Pa / 10,030 Pa."""
        return self.stress_pretension.min_von_mises, self.stress_loaded.min_von_mises

    def __repr__(self) -> str:
        f = ", ".join(f"{v:.6g}" for v in self.frequencies_hz[:3])
        return (f"StructuralResult(f=[{f}, ...] Hz, max_deflection={self.max_deflection:.4f} m, "
                f"min_von_mises={self.min_von_mises[0]:.0f}/{self.min_von_mises[1]:.0f} Pa)")


class SquareSail:
    """The parametric five-point connected square sail (defaults: Li, Ma & Wang 2011, Sec. III).

    Every dimension (m), material (``<part>_density`` kg/m³, ``<part>_young`` Pa,
    ``<part>_poisson`` for part in boom, film, cable, mast), prestress (Pa), point mass (kg)
    and mesh density is a keyword; ``SquareSail.defaults()`` lists them.  Choices:
    ``corner_placement`` "centroid" | "bisector", ``film_tiling`` "kites" | "uniform",
    ``film_law`` "tension_field" | "linear", ``wrinkle_tangent`` "spectral" | "projection".
    Unknown keywords raise TypeError; bad values raise ValueError naming the field.
    """

    def __init__(self, **parameters):
        defaults = _core.fe_default_parameters()
        unknown = sorted(set(parameters) - set(defaults))
        if unknown:
            raise TypeError(f"SquareSail got unknown parameters {unknown}; known: {sorted(defaults)}")
        self._parameters = {**defaults, **parameters}

    @staticmethod
    def defaults() -> dict:
        """The paper's parameters."""
        return dict(_core.fe_default_parameters())

    @property
    def parameters(self) -> dict:
        """The parameters of this sail (a copy)."""
        return dict(self._parameters)

    def analyze(self, pressure: float = PAPER_PRESSURE, n_modes: int = 10, *, inertia_relief: bool = False,
                follower: bool = False, verbose: bool = False, reference: str = "pretensioned") -> StructuralResult:
        """Pretension, then ``pressure`` (Pa, dead load along +z on the film, or along the
        current film normal with ``follower``; with ``inertia_relief`` plus the free sail's
        rigid-body acceleration as a body force), then the ``n_modes`` lowest prestressed
        hub-fixed modes.  ``verbose`` reports progress on stderr.

        ``reference`` picks the body's nodal positions r_f: "pretensioned" (default; the flat
        pretensioned sail, the paper's transient start and Table 2's inertia, so that a
        simulation under pressure computes the deflection itself) or "loaded" (the
        pressure-deformed equilibrium the modes are taken about)."""
        if reference not in ("pretensioned", "loaded"):
            raise ValueError(f"invalid reference: expected 'pretensioned' or 'loaded', got {reference!r}")
        raw = _core.fe_analyze(self._parameters, float(pressure), int(n_modes), bool(inertia_relief), bool(follower),
                               bool(verbose), reference)
        return StructuralResult(raw)

    def frequency_table(self, loads: Iterable[float] = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0), inertia_relief: bool = True, *,
                        n_modes: int = 3, pressure: float = PAPER_PRESSURE, verbose: bool = False) -> StiffnessTable:
        """The Table 3 procedure: frequencies of the first ``n_modes`` modes at each load
        factor (multiples of ``pressure``, ascending), with pseudo inertia relief by default.
        Returns the ``StiffnessTable`` the simulator's load-dependent stiffness uses."""
        loads = [float(v) for v in loads]
        raw = _core.fe_frequency_table(self._parameters, loads, float(pressure), int(n_modes), bool(inertia_relief), bool(verbose))
        return StiffnessTable(list(np.asarray(raw["loads"])), np.asarray(raw["frequencies_hz"]), float(pressure))

    def __repr__(self) -> str:
        changed = {k: v for k, v in self._parameters.items() if _core.fe_default_parameters().get(k) != v}
        return f"SquareSail({', '.join(f'{k}={v!r}' for k, v in changed.items())})"


@functools.lru_cache(maxsize=8)
def _default_result(n_modes: int) -> StructuralResult:
    return SquareSail().analyze(PAPER_PRESSURE, n_modes)


def default_sail(n_modes: int = 3) -> ModalBody:
    """The paper's sail, prestressed, under 9.12e-6 Pa, hub fixed: its ``n_modes`` lowest
    modes as a ``ModalBody`` (computed on first use, about a second; cached)."""
    if int(n_modes) < 1:
        raise ValueError(f"invalid n_modes: expected >= 1, got {n_modes}")
    return _default_result(int(n_modes)).body
