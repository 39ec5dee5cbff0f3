"""FMI 3.0 FMUs of a sailcore model: ``sailcore.fmu.build(model, path)``.

The FMU holds model exchange and co-simulation in one archive; its binary is the Rust core
itself (the ``sailcore-fmu`` crate, built with this package and embedded in its extension),
so nothing of Python runs inside an importer.  ``resources/model.json`` carries the modal
body and the loads; ``modelDescription.xml`` names the variables (docs/integration.md):

- outputs ``position`` (3), ``quaternion`` (4), ``q`` (n), ``velocity`` (3), ``omega`` (3),
  ``qdot`` (n): the continuous states, start values settable before initialization (rest by
  default), and ``probe_<name>`` (3): the elastic displacement of each probe node;
- inputs ``torque`` (3), ``force`` (3) at O in the body frame and ``modal_force`` (n), FMI 3.0
  array variables held over each co-simulation step as ``Simulator.step`` holds them;
- parameters ``pressure`` (the constant solar pressure, Pa, when the model has one constant
  ``SolarPressure`` load or none), ``damping`` (n), ``formulation`` and ``substeps`` (fixed
  Dormand-Prince 5 steps per co-simulation step).

Model exchange gives exact directional derivatives (dual numbers through the one right-hand
side, as ``Simulator.linearize``).
"""

from __future__ import annotations

import os
import re
import zipfile
from pathlib import Path

from . import _core
from .io import atomic_write

__all__ = ["build"]


def _model(model):
    """The ``_core.Model`` of a Model, a Simulator, a ModalBody or a scenario (a
    ``Scenario`` or a path to its TOML file: its first variant, body and loads)."""
    from .scenario import Scenario, load_scenario
    from .simulator import Simulator

    if isinstance(model, (str, os.PathLike)) and Path(model).suffix == ".toml":
        model = load_scenario(model)
    if isinstance(model, Scenario):
        body = model.build_body()
        return model.simulator(body, model.resolve_loads(body), model.variants[0]).model
    if isinstance(model, Simulator):
        if model._prescribed:
            raise ValueError("invalid model: an FMU is of free motion; this Simulator has a prescribed motion")
        return model.model
    if isinstance(model, _core.Model):
        return model
    if isinstance(model, _core.ModalBody):
        return _core.Model(model)
    raise TypeError(f"invalid model: expected a sailcore.Model, Simulator, ModalBody or scenario (.toml), got {type(model).__name__}")


def _identifier(stem: str) -> str:
    """A C identifier from a file name: the binary's name (modelIdentifier)."""
    ident = re.sub(r"\W", "_", stem, flags=re.ASCII)
    return ident if ident and not ident[0].isdigit() else f"sail_{ident}"


def build(model, path, *, model_name: str | None = None) -> Path:
    """Write an FMI 3.0 FMU (model exchange and co-simulation) of ``model`` to ``path``
    (``.fmu``), atomically; returns the path.

    ``model``: a ``sailcore.Model`` (body, formulation, loads, stiffness table, damping), a
    ``Simulator`` (its model), a ``ModalBody`` (no loads) or a scenario (``.toml`` path or
    ``Scenario``; its first variant).  The binary is named after the file (``sail.fmu`` ->
    ``binaries/<platform>/sail.so``), for the platform this sailcore was built for.
    """
    path = Path(os.fspath(path))
    if path.suffix != ".fmu":
        raise ValueError(f"invalid path: expected a .fmu file, got {str(path)!r}")
    core_model = _model(model)
    identifier = _identifier(path.stem)
    description, resource, binary_path, binary = _core.fmu_archive(core_model, identifier, model_name or path.stem)
    with atomic_write(path) as fh, zipfile.ZipFile(fh, "w", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", description)
        z.writestr("resources/model.json", resource)
        info = zipfile.ZipInfo(binary_path, date_time=(2020, 1, 1, 0, 0, 0))
        info.external_attr = 0o755 << 16
        info.compress_type = zipfile.ZIP_DEFLATED
        z.writestr(info, binary)
    return path
