"""sailcore: fast reduced floating-frame dynamics of flexible solar sails.

After Li, Ma & Wang, "Reduced Model for Flexible Solar Sail Dynamics", J. Spacecraft and
Rockets 48(4), 2011.  The numerical core is Rust (``sailcore._core``); this package holds the
configuration, the command line and the plots.
"""

from ._core import IntegrationError, SailcoreError, SingularMassError
from .batch import run_batch
from .body import ModalBody
from .loads import PointForce, SolarPressure
from .simulator import Result, Simulator, StiffnessTable
from .structure import SquareSail, default_sail

__all__ = [
    "ModalBody", "Simulator", "Result", "StiffnessTable", "SolarPressure", "PointForce",
    "SailcoreError", "IntegrationError", "SingularMassError", "run_batch",
]
__version__ = "0.1.0"
