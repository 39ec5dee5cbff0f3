"""Reading back what sailcore wrote: :func:`load` looks at what a file holds and returns it.

========================================  ==========================================
file                                      ``sailcore.load(path)`` returns
========================================  ==========================================
``Result.save`` (``.npz``)                a :class:`~sailcore.Result`
``sailcore run --out`` / ``RunSet.save``  a :class:`~sailcore.scenario.RunSet` (runs by
(``.npz`` with ``variants``)              formulation: ``runs["conventional"]``)
``ModalBody.save``, ``sailcore modes``,   a :class:`~sailcore.ModalBody`
``sailcore import`` (``.npz``)
``Checkpoint.save`` (``.ckpt``)           a :class:`~sailcore.Checkpoint`
========================================  ==========================================

The ``.npz`` files are read as :mod:`sailcore.io` reads them (no pickles, headers checked
before data, one ``InputError`` naming the file for anything damaged).  A checkpoint file is
a pickle behind a sailcore header (it holds the model and the prescribed-motion callables,
which only pickle can carry): load only checkpoint files you wrote or trust, as with any
pickle.  A ``.csv`` cannot be read back (no probe names, counts or formulation).

>>> import os, tempfile
>>> import numpy as np
>>> import sailcore
>>> from sailcore import examples
>>> body = examples.boom_cross(n_modes=2)
>>> result = sailcore.Simulator(body, loads=[sailcore.SolarPressure(9.12e-6)]).run(10.0, t_eval=[0.0, 5.0, 10.0])
>>> folder = tempfile.mkdtemp()
>>> result.save(os.path.join(folder, "run.npz"))
>>> back = sailcore.load(os.path.join(folder, "run.npz"))
>>> type(back).__name__, back.success, back.status, np.array_equal(back.q, result.q)
('Result', True, 0, True)
>>> body.save(os.path.join(folder, "body.npz"))
>>> sailcore.load(os.path.join(folder, "body.npz")).n_modes
2
"""

from __future__ import annotations

import os
import pickle
from pathlib import Path

import numpy as np

from . import io

__all__ = ["load", "load_result", "load_runset", "save_checkpoint", "load_checkpoint", "CHECKPOINT_MAGIC"]

#: The first line of a checkpoint file (then a pickle of the Checkpoint).
CHECKPOINT_MAGIC = b"sailcore checkpoint 1\n"

_RUNSET_KEYS = ("variants", "labels")


def _str(a) -> str:
    return str(a.item() if isinstance(a, np.ndarray) else a)


def _result(path, f: dict):
    """A Result from the arrays ``f`` of one result (prefix taken off), checked as
    :func:`sailcore.io.read_result_npz` checks a file."""
    from .result import Result

    arrays, probes, meta = io.read_result_npz(path, f)
    extra: dict = {}
    status = f.get("status")
    if status is not None:
        if status.shape != () or status.dtype.kind not in "iu" or int(status) not in (-1, 0, 1):
            raise io._input_error(path, f"not a Result file: 'status' is {io._short(status)}, expected -1, 0 or 1")
        extra["status"] = int(status)
    message = f.get("message")
    if message is not None:
        if message.shape != () or message.dtype.kind not in "US":
            raise io._input_error(path, f"not a Result file: 'message' is {io._short(message)}, expected a string")
        extra["message"] = _str(message)
    n_t = len(arrays["t"])
    n = arrays["q"].shape[1]
    for k, width in (("force", 3), ("torque", 3), ("modal_force", n)):
        a = f.get(k)
        if a is not None:
            if a.shape != (n_t, width) or a.dtype.kind not in "iuf":
                raise io._input_error(path, f"not a Result file: array {k!r} has shape {io._shape(a)}, expected "
                                            f"({n_t}, {width}) real numbers")
            extra[k] = a
    mesh = {k[len("mesh_"):]: v for k, v in f.items() if k.startswith("mesh_")}
    nodal = f.get("nodal_displacements")
    if nodal is not None or mesh:
        nodes = mesh.get("nodes")
        if nodal is None or nodes is None:
            raise io._input_error(path, "not a Result file: 'nodal_displacements' and 'mesh_nodes' come together")
        if nodes.ndim != 2 or nodes.shape[1] != 3 or nodes.dtype.kind != "f":
            raise io._input_error(path, f"not a Result file: 'mesh_nodes' has shape {io._shape(nodes)}, expected (N, 3)")
        if nodal.shape != (n_t, len(nodes), 3) or nodal.dtype.kind != "f":
            raise io._input_error(path, f"not a Result file: 'nodal_displacements' has shape {io._shape(nodal)}, "
                                        f"expected ({n_t}, {len(nodes)}, 3)")
        for kind, width in (("film", 3), ("beams", 2), ("cables", 2)):
            cells = mesh.get(kind)
            if cells is not None and (cells.ndim != 2 or cells.shape[1] != width or cells.dtype.kind not in "iu"
                                      or (cells.size and (cells.min() < 0 or cells.max() >= len(nodes)))):
                raise io._input_error(path, f"not a Result file: 'mesh_{kind}' is not a (k, {width}) array of node "
                                            f"indices below {len(nodes)}")
        extra["nodal_displacements"], extra["mesh"] = nodal, mesh
    return Result(**arrays, probes=probes, **meta, **extra)


def _pick(path, names: list, labels: list, formulation: str | None) -> int:
    """The index of the run ``formulation`` names (a key, a label or a formulation)."""
    if formulation is None:
        if len(names) == 1:
            return 0
        raise io._input_error(path, f"a run set of {len(names)} runs ({', '.join(names)}): name one "
                                    "(Result.load(path, formulation=...), or sailcore.load(path) for all)")
    for i, (k, label) in enumerate(zip(names, labels)):
        if formulation in (k, label):
            return i
    matches = [i for i, k in enumerate(names) if k.split("_")[0] == formulation]
    if len(matches) == 1:
        return matches[0]
    import difflib

    close = difflib.get_close_matches(formulation, names, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise ValueError(f"invalid formulation: expected one of {names} (the runs of {os.fspath(path)}), "
                     f"got {formulation!r}{hint}")


def _runset_parts(path, f: dict) -> tuple[list, list, str]:
    names, labels = f["variants"], f.get("labels", f["variants"])
    for key, a in (("variants", names), ("labels", labels)):
        if a.ndim != 1 or a.dtype.kind not in "US":
            raise io._input_error(path, f"not a run set file: {key!r} is {io._short(a)}, expected a 1-D array of strings")
    names, labels = [str(s) for s in names.tolist()], [str(s) for s in labels.tolist()]
    if len(labels) != len(names) or len(set(names)) != len(names) or not names:
        raise io._input_error(path, f"not a run set file: variants {names} and labels {labels} do not match")
    scenario = f.get("scenario")
    return names, labels, "" if scenario is None else _str(scenario)


def _variant(f: dict, key: str) -> dict:
    prefix = f"{key}/"
    return {k[len(prefix):]: v for k, v in f.items() if k.startswith(prefix)}


def load_result(path, formulation: str | None = None):
    """A Result from a ``Result.save`` file, or the run ``formulation`` names in a run set
    (``sailcore run --out``; a set of one run needs no name)."""
    path = Path(os.fspath(path))
    if path.suffix != ".npz":
        raise ValueError(f"invalid path: only .npz results can be read back, got {str(path)!r}")
    f = io._read_npz(path, "Result")
    if "variants" in f:
        names, labels, _ = _runset_parts(path, f)
        i = _pick(path, names, labels, formulation)
        return _result(path, _variant(f, names[i]))
    if formulation is not None and "formulation" in f and formulation != _str(f["formulation"]):
        raise ValueError(f"invalid formulation: {path} holds one {_str(f['formulation'])!r} run, got {formulation!r}")
    return _result(path, f)


def load_runset(path):
    """The :class:`~sailcore.scenario.RunSet` of a ``RunSet.save`` / ``sailcore run --out``
    ``.npz`` (its ``scenario`` and ``body`` are None: the file holds the runs)."""
    from .scenario import RunSet

    path = Path(os.fspath(path))
    if path.suffix != ".npz":
        raise ValueError(f"invalid path: only .npz run sets can be read back, got {str(path)!r}")
    f = io._read_npz(path, "run set")
    if "variants" not in f:
        hint = " (a single Result: read it with Result.load or sailcore.load)" if "t" in f else ""
        raise io._input_error(path, f"not a run set file: missing array 'variants'{hint}")
    return _runset(path, f)


def _runset(path, f: dict):
    from .scenario import RunSet

    names, labels, scenario = _runset_parts(path, f)
    results, cpu = {}, {}
    for key, label in zip(names, labels):
        part = _variant(f, key)
        results[label] = _result(path, part)
        c = part.get("cpu_seconds")
        cpu[label] = float(c) if c is not None and c.shape == () and c.dtype.kind == "f" else float("nan")
    t_end = max((float(r.t[-1]) for r in results.values() if len(r.t)), default=0.0)
    return RunSet(None, None, results, cpu, t_end, name=scenario, keys=dict(zip(labels, names)))


def save_checkpoint(checkpoint, path) -> None:
    """Write a :class:`~sailcore.Checkpoint` to ``path`` (a pickle behind
    :data:`CHECKPOINT_MAGIC`), atomically; its prescribed-motion callables must pickle."""
    try:
        data = pickle.dumps(checkpoint, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError) as exc:
        raise ValueError(f"invalid checkpoint: it does not pickle ({exc}); a prescribed motion must be "
                         "module-level functions") from exc
    with io.atomic_write(path) as fh:
        fh.write(CHECKPOINT_MAGIC + data)


def load_checkpoint(path):
    """The :class:`~sailcore.Checkpoint` of a :func:`save_checkpoint` file (a pickle: load only
    files you trust)."""
    from .simulator import Checkpoint

    with open(path, "rb") as fh:
        head = fh.read(len(CHECKPOINT_MAGIC))
        if head != CHECKPOINT_MAGIC:
            raise io._input_error(path, "not a sailcore checkpoint file (no checkpoint header)")
        try:
            value = pickle.load(fh)
        except Exception as exc:
            raise io._input_error(path, f"damaged checkpoint file: {type(exc).__name__}: {exc}") from exc
    if not isinstance(value, Checkpoint):
        raise io._input_error(path, f"not a sailcore checkpoint file: it holds a {type(value).__name__}")
    return value


def load(path):
    """Whatever sailcore wrote at ``path``: a ``Result``, a ``RunSet`` (runs by formulation),
    a ``ModalBody`` or a ``Checkpoint``, told apart by what the file holds (the table in
    :mod:`sailcore.files`).  ``InputError`` (a ``ValueError``, naming the file) for a file
    sailcore did not write or that is damaged; ``OSError`` when it cannot be opened."""
    path = Path(os.fspath(path))
    with open(path, "rb") as fh:  # OSError (missing, a folder, no permission) as it is
        head = fh.read(len(CHECKPOINT_MAGIC))
    if head == CHECKPOINT_MAGIC:
        return load_checkpoint(path)
    if path.suffix == ".csv":
        raise io._input_error(path, "a .csv cannot be read back (no probe names, counts or formulation): "
                                    "write a .npz to load it again")
    f = io._read_npz(path, "sailcore")
    if "variants" in f:
        return _runset(path, f)
    if "t" in f:
        return _result(path, f)
    if "nodes" in f and "modes" in f:
        return io.load_body(path)
    raise io._input_error(path, f"not a file sailcore wrote: arrays {sorted(f)[:8]} are neither a Result, a run "
                                "set nor a ModalBody")
