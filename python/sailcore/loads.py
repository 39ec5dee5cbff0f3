"""Loads on a modal body: solar pressure (Eqs. 54-55) and point forces.

Both are the Rust core's own load descriptions (``sailcore._core``), immutable, comparable
and picklable; the constants of Eq. 55 and the paper's pressure are the core's.
"""

from ._core import PAPER_PRESSURE, SOLAR_LUMINOSITY, SPEED_OF_LIGHT, PointForce, SolarPressure

__all__ = ["SolarPressure", "PointForce", "PAPER_PRESSURE", "SOLAR_LUMINOSITY", "SPEED_OF_LIGHT"]
