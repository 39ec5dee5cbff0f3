"""File formats: bodies and results as ``.npz`` (and results as ``.csv``).

The objects are the Rust core's (``ModalBody``) or plain arrays (``Result``); this module
only writes and reads them.  ``.npz`` files are read with ``allow_pickle=False``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["save_body", "load_body", "save_result", "read_result_npz"]

_RESULT_ARRAYS = ("t", "position", "velocity", "quaternion", "omega", "q", "qdot", "energy",
                  "linear_momentum", "angular_momentum")


def save_body(body, path) -> None:
    """Write a ``ModalBody`` to an ``.npz`` file (the arrays of its constructor)."""
    extra = {}
    if body.rotations is not None:
        extra["rotations"] = body.rotations
    probes = body.probes
    np.savez_compressed(
        Path(path), nodes=body.nodes, mass=body.mass, modes=body.modes, omega=body.omega,
        area=body.area, normals=body.normals, parents=body.parents,
        probe_names=np.array(list(probes.keys()), dtype=str),
        probe_nodes=np.array(list(probes.values()), dtype=np.int64), **extra,
    )


def load_body(path):
    """Read a ``ModalBody`` written by :func:`save_body` (validated again by the core)."""
    from ._core import ModalBody

    with np.load(Path(path), allow_pickle=False) as f:
        probes = dict(zip((str(s) for s in f["probe_names"]), (int(i) for i in f["probe_nodes"])))
        return ModalBody(
            f["nodes"], f["mass"], f["modes"], f["omega"],
            rotations=f["rotations"] if "rotations" in f else None,
            area=f["area"], normals=f["normals"], probes=probes, parents=f["parents"],
        )


def save_result(result, path) -> None:
    """Write a ``Result`` to ``.npz`` (arrays, probes as ``probe_<name>``, counts and the
    formulation) or ``.csv`` (one column per component)."""
    path = Path(path)
    arrays = result.arrays()
    if path.suffix == ".npz":
        np.savez_compressed(path, nfev=result.nfev, nsteps=result.nsteps, nrejected=result.nrejected,
                            formulation=result.formulation, **arrays)
    elif path.suffix == ".csv":
        cols, names = [], []
        for k, v in arrays.items():
            v = v.reshape(len(result.t), -1)
            cols.append(v)
            names += [k] if v.shape[1] == 1 else [f"{k}_{i}" for i in range(v.shape[1])]
        np.savetxt(path, np.hstack(cols), delimiter=",", header=",".join(names), comments="")
    else:
        raise ValueError(f"invalid path: expected a .npz or .csv file, got {str(path)!r}")


def read_result_npz(path) -> tuple[dict, dict, dict]:
    """The arrays, probes {name: (T, 3)} and metadata (nfev, nsteps, nrejected,
    formulation) of a result ``.npz`` written by :func:`save_result`; only ``.npz`` can be
    read back (a ``.csv`` has no probe names or counts)."""
    path = Path(path)
    if path.suffix != ".npz":
        raise ValueError(f"invalid path: only .npz results can be read back, got {str(path)!r}")
    with np.load(path, allow_pickle=False) as f:
        arrays = {k: f[k] for k in _RESULT_ARRAYS}
        probes = {k[len("probe_"):]: f[k] for k in f.files if k.startswith("probe_")}
        meta: dict = {k: int(f[k]) if k in f.files else 0 for k in ("nfev", "nsteps", "nrejected")}
        meta["formulation"] = str(f["formulation"]) if "formulation" in f.files else ""
    return arrays, probes, meta
