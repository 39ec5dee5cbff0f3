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
from pathlib import Path

from . import io
from .result import _result, load_result
from .scenario import _runset, load_runset
from .simulator import CHECKPOINT_MAGIC, load_checkpoint, save_checkpoint

__all__ = ["load", "load_result", "load_runset", "save_checkpoint", "load_checkpoint", "CHECKPOINT_MAGIC"]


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
