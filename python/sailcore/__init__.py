"""sailcore: fast reduced floating-frame dynamics of flexible solar sails.

After Li, Ma & Wang, "Reduced Model for Flexible Solar Sail Dynamics", J. Spacecraft and
Rockets 48(4), 2011.  The numerical core is Rust (``sailcore._core``): the body, the loads,
the model, the simulator and the structural analysis are its objects.  This package adds the
configuration (TOML scenarios), the command line, the plots and the file formats.
"""

from ._core import (
    InputError,
    IntegrationError,
    LinearModel,
    MassProperties,
    Model,
    ModalBody,
    PointForce,
    SailcoreError,
    SingularMassError,
    SolarPressure,
    SquareSail,
    StiffnessTable,
    StructuralError,
    StructuralResult,
)
from .batch import run_batch
from .loads import PAPER_PRESSURE
from .result import Result
from .simulator import Checkpoint, FittedRangeWarning, GuessedPathTreeWarning, Simulator
from .structure import default_sail
from .sweeps import sweep
from . import fmu  # sailcore.fmu.build
from .files import load
from .scenario import RunSet

__all__ = [
    "ModalBody", "MassProperties", "Model", "Simulator", "Result", "StiffnessTable", "SolarPressure", "PointForce",
    "SquareSail", "StructuralResult", "default_sail", "run_batch", "sweep", "PAPER_PRESSURE", "Checkpoint", "LinearModel",
    "SailcoreError", "InputError", "IntegrationError", "SingularMassError", "StructuralError", "FittedRangeWarning",
    "GuessedPathTreeWarning",
    "load", "RunSet",
]
__version__ = "0.1.0"


def __getattr__(name):
    # sailcore.basilisk on first use: it imports Basilisk (pip install 'sailcore[basilisk]').
    if name == "basilisk":
        import importlib

        return importlib.import_module(".basilisk", __name__)
    raise AttributeError(f"module 'sailcore' has no attribute {name!r}")
