"""Loads on a modal body: solar pressure (Eqs. 54-55) and point forces."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["SolarPressure", "PointForce", "SOLAR_LUMINOSITY", "SPEED_OF_LIGHT"]

#: Solar luminosity I_s of the paper (Eq. 55), W.
SOLAR_LUMINOSITY = 4e26
#: Speed of light c of the paper (Eq. 55), m/s.
SPEED_OF_LIGHT = 3e8


@dataclass(frozen=True)
class SolarPressure:
    """Solar pressure on the nodal areas along the nodal normals (body frame).

    ``varying=False``: the constant ``pressure`` (Pa).  ``varying=True``: Eqs. 54-55 with the
    sun at the inertial origin, p = 2 I_s / (4π c |R_O|²) (n_z · R_O/|R_O|), where n_z is the
    body z axis; ``pressure`` is then the reference level that the stiffness table's load
    factor 1 stands for.
    """

    pressure: float = 9.12e-6
    varying: bool = False
    luminosity: float = SOLAR_LUMINOSITY
    speed_of_light: float = SPEED_OF_LIGHT

    def __post_init__(self):
        for name in ("pressure", "luminosity", "speed_of_light"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0):
                raise ValueError(f"invalid SolarPressure.{name}: expected a finite number >= 0, got {v!r}")

    def _spec(self, body):
        return ("pressure", float(self.pressure), bool(self.varying), float(self.luminosity), float(self.speed_of_light))


@dataclass(frozen=True)
class PointForce:
    """A body-frame force (N) at a probe name or node index; ``follower=True`` turns it with
    the nodal rotation (requires the body's ``rotations``).  With ``solar=SolarPressure(...)``
    its magnitude follows that pressure law relative to its reference level
    (``force · p(t) / solar.pressure``): the tip-plate force of the paper's long-term
    maneuver, which varies by Eq. 54 like the sail's own pressure."""

    probe: object
    force: tuple = field(default=(0.0, 0.0, 0.0))
    follower: bool = False
    solar: "SolarPressure | None" = None

    def __post_init__(self):
        f = np.asarray(self.force, dtype=float).ravel()
        if f.shape != (3,) or not np.all(np.isfinite(f)):
            raise ValueError(f"invalid PointForce.force: expected 3 finite numbers in N, got {self.force!r}")
        object.__setattr__(self, "force", tuple(float(v) for v in f))
        if self.solar is not None:
            if not isinstance(self.solar, SolarPressure):
                raise TypeError(f"invalid PointForce.solar: expected a SolarPressure or None, got {type(self.solar).__name__}")
            if not self.solar.pressure > 0:
                raise ValueError(f"invalid PointForce.solar.pressure: expected a reference level > 0 Pa, got {self.solar.pressure!r}")

    def _spec(self, body):
        node = body.probe_index(self.probe)
        if self.solar is None:
            return ("point", node, list(self.force), bool(self.follower))
        s = self.solar
        return ("solar_point", node, list(self.force), bool(self.follower), float(s.pressure), bool(s.varying), float(s.luminosity), float(s.speed_of_light))
