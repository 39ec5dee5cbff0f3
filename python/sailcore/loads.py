"""Loads on a modal body: solar pressure (Eqs. 54-55) and point forces.

Both are the Rust core's own load descriptions (``sailcore._core``), immutable, comparable
and picklable; the constants of Eq. 55 and the paper's pressure are the core's.
"""

import numpy as np

from ._core import PAPER_PRESSURE, SOLAR_LUMINOSITY, SPEED_OF_LIGHT, PointForce, SolarPressure

__all__ = ["SolarPressure", "PointForce", "PAPER_PRESSURE", "SOLAR_LUMINOSITY", "SPEED_OF_LIGHT", "rigid_acceleration"]


def rigid_acceleration(body, loads) -> float:
    """F/m (m/s²) along the body z axis (the initial sail normal) of constant loads on the
    undeformed ``body``: a ``SolarPressure`` p gives p Σ aᵢ (nᵢ · z), a ``PointForce`` its
    z component; m is the total mass."""
    force = 0.0
    for load in loads:
        if isinstance(load, SolarPressure):
            force += load.pressure * float(np.sum(np.asarray(body.area) * np.asarray(body.normals)[:, 2]))
        elif isinstance(load, PointForce):
            force += float(np.asarray(load.force)[2])
        else:
            raise TypeError(f"invalid load: expected SolarPressure or PointForce, got {type(load).__name__}")
    return force / body.total_mass
