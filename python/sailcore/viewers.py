"""VTK files of a body, its modes and a run, for ParaView (through meshio).

:func:`write_vtk` writes, into one folder:

- ``body.vtu``: the undeformed mesh (nodes r_f in the body frame, m), with the lumped
  ``mass`` (kg), the nodal ``area`` (m²), the unit ``normal`` and every mode shape
  ``mode_<k>`` (m kg^-0.5, per unit modal coordinate) as point data, so that ParaView's
  *Warp By Vector* can draw any mode at any scale;
- ``mode_<k>.vtu`` for each mode: the mesh deformed by the mode shape, scaled so that its
  largest nodal displacement is ``mode_scale`` m (default 10 % of the body size), with the
  point data ``mode_shape`` (the unscaled Φ_k), ``displacement`` (the drawn one, m) and
  ``normal_deflection`` (its component along the nodal normal, m); and ``modes.pvd``, a
  collection whose "time" is the mode number (ParaView's time slider steps through them);
- with a ``Result``: ``<name>_<i>.vtu`` for each (``stride``-th) sample, the deformed body
  in the inertial frame, each node at R_O + A (r_f + u_f), with u_f = Φ q − ½ qᵀ H q the
  elastic displacement of the run's formulation (Eq. 10; the probes' own field, from
  ``Model.nodal_displacements``), and the point data ``elastic_displacement`` (u_f, body
  frame, m) and ``normal_deflection`` (u_f · n, m); and ``<name>.pvd``, the time series
  (timesteps in s) that ParaView animates; the positions are relative to the first
  sample's R_O unless ``shift_origin=False`` (a viewer renders in single precision: the
  long-term maneuver runs 1.5e11 m from the inertial origin).  ``frame="body"`` draws
  r_f + u_f instead (the elastic motion alone, without the rigid motion).

A full FE run (``SquareSail.transient``) carries its own mesh and the displacement of every
node (``Result.mesh``, ``Result.nodal_displacements``): its time series is written on that
mesh, from those displacements (``body`` may then be None, and only the run is written).

The cells are the body's ``connectivity`` (film triangles, beams and cables, with a cell
datum ``part``: 1 film, 2 beam, 3 cable); a body without one is written as points
(vertex cells).  Every file is written atomically (a temporary file moved over the
target).
"""

from __future__ import annotations

import contextlib
import os
import secrets
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

__all__ = ["write_vtk", "deformed_positions", "elastic_displacements", "mode_display_scale", "require_meshio",
           "PART_IDS"]

#: The ``part`` cell datum of each kind of cell.
PART_IDS = {"film": 1, "beams": 2, "cables": 3, "points": 0}


def require_meshio():
    """The meshio module; ImportError saying how to install it if missing."""
    try:
        import meshio
    except ImportError:
        raise ImportError("VTK output needs meshio: pip install 'sailcore[vtk]'") from None
    return meshio


def _cells(body) -> tuple[list, list]:
    """meshio cell blocks and their ``part`` ids: the connectivity's cells, or one vertex
    cell per node for a body without connectivity."""
    conn = body.connectivity
    blocks, parts = [], []
    if conn is not None:
        for kind, cell_type in (("film", "triangle"), ("beams", "line"), ("cables", "line")):
            cells = np.asarray(conn[kind], dtype=np.int64)
            if len(cells):
                blocks.append((cell_type, cells))
                parts.append(np.full(len(cells), PART_IDS[kind], dtype=np.int32))
    if not blocks:  # no connectivity (or an empty one): the nodes alone
        blocks.append(("vertex", np.arange(body.n_nodes, dtype=np.int64)[:, None]))
        parts.append(np.zeros(body.n_nodes, dtype=np.int32))
    return blocks, parts


def mode_display_scale(body, k: int, mode_scale: float | None = None) -> float:
    """The factor s that draws mode ``k`` with its largest nodal displacement
    max_i |s Φ_k(r_i)| equal to ``mode_scale`` m (default: 10 % of the body size, the largest
    |r_f|); 0 for a mode that does not move any node."""
    phi = np.asarray(body.modes)[:, :, k]
    peak = float(np.max(np.linalg.norm(phi, axis=1)))
    if mode_scale is None:
        mode_scale = 0.1 * max(float(np.max(np.linalg.norm(body.nodes, axis=1))), 1e-300)
    elif not (np.isfinite(mode_scale) and mode_scale > 0):
        raise ValueError(f"invalid mode_scale: expected a length > 0 (m), got {mode_scale!r}")
    return mode_scale / peak if peak > 0 else 0.0


def deformed_positions(body, result, *, frame: str = "inertial", formulation: str | None = None) -> np.ndarray:
    """Nodal positions (T, N, 3), m, of ``body`` along ``result``: R_O + A (r_f + u_f) in the
    inertial frame (``frame="inertial"``) or r_f + u_f in the body frame (``frame="body"``),
    with u_f the elastic displacement of ``formulation`` (default the result's own,
    "foreshortening" when it has none): :func:`elastic_displacements`."""
    if frame not in ("inertial", "body"):
        raise ValueError(f"invalid frame: expected 'inertial' or 'body', got {frame!r}")
    return _place(body, result, elastic_displacements(body, result, formulation=formulation), frame)


def _place(body, result, u_f: np.ndarray, frame: str, origin=None) -> np.ndarray:
    """r_f + u_f (body frame) or (R_O − origin) + A (r_f + u_f) (inertial frame), (T, N, 3);
    the origin is taken off R_O first, so that no precision is lost far from it."""
    x = np.asarray(body.nodes)[None, :, :] + u_f
    if frame == "body":
        return x
    from .plotting import attitude_matrix

    a = attitude_matrix(result.quaternion)  # (T, 3, 3), body -> inertial (Eq. 50)
    r_o = np.asarray(result.position, dtype=float)
    if origin is not None:
        r_o = r_o - np.asarray(origin, dtype=float)
    return r_o[:, None, :] + np.einsum("tij,tnj->tni", a, x)


def elastic_displacements(body, result, *, formulation: str | None = None) -> np.ndarray:
    """The elastic displacement u_f (T, N, 3) of every node, body frame, m, from the modal
    coordinates of ``result`` (Eq. 10 in the result's formulation: the probes' field)."""
    from ._core import Model

    q = np.asarray(result.q, dtype=float)
    if q.ndim != 2 or q.shape[1] != body.n_modes:
        raise ValueError(f"invalid result: its q has shape {q.shape}, the body has {body.n_modes} modes")
    formulation = formulation or getattr(result, "formulation", "") or "foreshortening"
    return np.asarray(Model(body, formulation=formulation).nodal_displacements(q))


def _write_mesh(meshio, path: Path, points, blocks, parts, point_data: dict) -> None:
    """One ``.vtu`` (binary, zlib-compressed), atomically (meshio's VTU writer takes a file
    name, not a handle: a temporary name in the same folder, then ``os.replace``)."""
    mesh = meshio.Mesh(np.ascontiguousarray(points, dtype=float), blocks,
                       point_data={k: np.ascontiguousarray(v, dtype=float) for k, v in point_data.items()},
                       cell_data={"part": parts})
    tmp = path.with_name(f".{path.stem}.{secrets.token_hex(4)}.tmp.vtu")
    try:
        meshio.write(tmp, mesh, file_format="vtu")
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _write_pvd(path: Path, entries: list) -> None:
    """A ParaView collection of ``(timestep, file name)`` entries, the names relative to it."""
    from .io import atomic_write

    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    for step, name in entries:
        lines.append(f'    <DataSet timestep="{step!r}" group="" part="0" file={quoteattr(name)}/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    with atomic_write(path) as fh:
        fh.write("\n".join(lines).encode())


class _Mesh:
    """The mesh a full FE run carries (``Result.mesh``), as the body-like object the writers
    read: ``nodes``, ``n_nodes``, ``connectivity``, ``normals`` (area-weighted film normals,
    +z where no film)."""

    def __init__(self, mesh: dict):
        self.nodes = np.asarray(mesh["nodes"], dtype=float)
        self.n_nodes = len(self.nodes)
        self.connectivity = {k: np.asarray(mesh.get(k, np.zeros((0, w), dtype=np.int64)), dtype=np.int64)
                             for k, w in (("film", 3), ("beams", 2), ("cables", 2))}
        acc = np.zeros_like(self.nodes)
        tri = self.connectivity["film"]
        if len(tri):
            x = self.nodes
            n2a = np.cross(x[tri[:, 1]] - x[tri[:, 0]], x[tri[:, 2]] - x[tri[:, 0]])
            for k in range(3):
                np.add.at(acc, tri[:, k], n2a)
        norm = np.linalg.norm(acc, axis=1)
        self.normals = np.where(norm[:, None] > 0, acc / np.where(norm > 0, norm, 1.0)[:, None], [0.0, 0.0, 1.0])


def write_vtk(directory, body, result=None, *, name: str = "result", stride: int = 1, frame: str = "inertial",
              mode_scale: float | None = None, shift_origin: bool = True, modes: bool = True) -> list:
    """Write ``body.vtu``, ``mode_<k>.vtu`` and ``modes.pvd`` of ``body``, and with a
    ``result`` the time series ``<name>_<i>.vtu`` (every ``stride``-th sample, the last one
    always) and ``<name>.pvd``, into ``directory`` (created if missing, its parent must
    exist); returns the written paths (the module docstring says what each holds).

    ``shift_origin`` (inertial frame): write the positions relative to the first sample's
    R_O, i.e. in the inertial axes with their origin moved to where O starts, so that a run
    far from the inertial origin (maneuver 3 starts 1.5e11 m from the sun) stays within the
    single precision a viewer renders with; ``False`` writes R_O + A (r_f + u_f) as is.
    A full FE run's Result carries its mesh and nodal displacements and is written on them
    (``body`` may be None: then only the run is written).  ``modes=False`` writes the run
    alone (no ``body.vtu``, no modes: several runs into one folder).  Needs meshio
    (``pip install 'sailcore[vtk]'``)."""
    meshio = require_meshio()
    own = result is not None and getattr(result, "mesh", None) is not None and getattr(result, "nodal_displacements", None) is not None
    if body is None and not own:
        raise ValueError("invalid body: None needs a result that carries its own mesh (a full FE run, "
                         "SquareSail.transient)")
    if not isinstance(name, str) or not name or any(c in name for c in '/\\:*?"<>|') or name.startswith("."):
        raise ValueError(f"invalid name: expected a plain file name stem, got {name!r}")
    if isinstance(stride, bool) or not isinstance(stride, (int, np.integer)) or stride < 1:
        raise ValueError(f"invalid stride: expected an integer >= 1, got {stride!r}")
    if frame not in ("inertial", "body"):
        raise ValueError(f"invalid frame: expected 'inertial' or 'body', got {frame!r}")
    directory = Path(os.fspath(directory))
    if directory.exists() and not directory.is_dir():
        raise NotADirectoryError(f"{directory}: cannot write VTK files: not a folder")
    if not directory.parent.is_dir():
        raise FileNotFoundError(f"{directory}: cannot write VTK files: no such folder {str(directory.parent)!r}")
    if result is not None and not own:  # a full run drawn on its own mesh is its own body
        _check_result_of(body, result)
    directory.mkdir(exist_ok=True)
    written = [] if body is None or not modes else _write_body(meshio, directory, body, mode_scale)
    if result is not None:
        written += _write_series(meshio, directory, body, result, name, int(stride), frame, shift_origin)
    return written


def _write_body(meshio, directory: Path, body, mode_scale) -> list:
    """``body.vtu``, ``mode_<k>.vtu`` and ``modes.pvd``."""
    blocks, parts = _cells(body)
    nodes = np.asarray(body.nodes)
    normals = np.asarray(body.normals)
    modes = np.asarray(body.modes)
    written = []

    base = {"mass": body.mass, "area": body.area, "normal": normals}
    base.update({f"mode_{k + 1}": modes[:, :, k] for k in range(body.n_modes)})
    path = directory / "body.vtu"
    _write_mesh(meshio, path, nodes, blocks, parts, base)
    written.append(path)

    width = len(str(body.n_modes))
    entries = []
    for k in range(body.n_modes):
        s = mode_display_scale(body, k, mode_scale)
        u = s * modes[:, :, k]
        path = directory / f"mode_{k + 1:0{width}d}.vtu"
        _write_mesh(meshio, path, nodes + u, blocks, parts,
                    {"mode_shape": modes[:, :, k], "displacement": u,
                     "normal_deflection": np.einsum("ij,ij->i", u, normals)})
        written.append(path)
        entries.append((k + 1, path.name))
    if entries:
        path = directory / "modes.pvd"
        _write_pvd(path, entries)
        written.append(path)
    return written


def _write_series(meshio, directory: Path, body, result, name: str, stride: int, frame: str, shift_origin: bool) -> list:
    """``<name>_<i>.vtu`` for every ``stride``-th sample (and the last) and ``<name>.pvd``:
    on the run's own mesh when it carries one, else on ``body``'s."""
    t = np.asarray(result.t)
    samples = list(range(0, len(t), stride))
    if len(t) and samples[-1] != len(t) - 1:
        samples.append(len(t) - 1)
    picked = _Samples(result, samples)
    if getattr(result, "nodal_displacements", None) is not None and getattr(result, "mesh", None) is not None:
        body = _Mesh(result.mesh)
        u_f = np.asarray(result.nodal_displacements)[samples]
    else:
        u_f = elastic_displacements(body, picked)
    blocks, parts = _cells(body)
    normals = np.asarray(body.normals)
    origin = np.asarray(result.position)[0] if shift_origin and len(t) else None
    x = _place(body, picked, u_f, frame, origin)
    width = max(len(str(len(t) - 1)), 4)
    written, entries = [], []
    for j, i in enumerate(samples):
        path = directory / f"{name}_{i:0{width}d}.vtu"
        _write_mesh(meshio, path, x[j], blocks, parts,
                    {"elastic_displacement": u_f[j], "normal_deflection": np.einsum("ij,ij->i", u_f[j], normals)})
        written.append(path)
        entries.append((float(t[i]), path.name))
    path = directory / f"{name}.pvd"
    _write_pvd(path, entries)
    written.append(path)
    return written


def _check_result_of(body, result) -> None:
    """``ValueError`` unless ``result`` can be a run of ``body``: as many modal coordinates,
    and its recorded probe displacements equal to the body's own nodal field at the same q
    (a run of another body with the same mode count would otherwise be drawn silently)."""
    q = np.asarray(result.q)
    if q.ndim != 2 or q.shape[1] != body.n_modes:
        raise ValueError(f"invalid result: expected a run of this body ({body.n_modes} modal coordinates), "
                         f"got one with q of shape {q.shape}")
    names = [n for n in result.probe_names if n in body.probes]
    if len(q) == 0 or not result.probe_names:
        return
    if not names:
        raise ValueError(f"invalid result: expected a run of this body (probes {sorted(body.probes)}), "
                         f"got one with probes {list(result.probe_names)}")
    picked = _Samples(result, [int(np.argmax(np.linalg.norm(q, axis=1)))])
    u = elastic_displacements(body, picked)[0]
    for name in names:
        recorded = np.asarray(result.probe(name))[picked.index[0]]
        expected = u[body.probes[name]]
        scale = max(float(np.linalg.norm(recorded)), float(np.linalg.norm(expected)), 1e-300)
        if np.linalg.norm(recorded - expected) > 1e-6 * scale + 1e-15:
            raise ValueError(f"invalid result: expected a run of this body, got one whose probe {name!r} moved "
                             f"{np.linalg.norm(recorded):.4g} m where this body's modes give {np.linalg.norm(expected):.4g} m "
                             f"at the same q (the run of another body?)")


class _Samples:
    """The samples ``index`` of a result (the arrays the deformed positions need)."""

    def __init__(self, result, index):
        self.index = index
        self.q = np.asarray(result.q)[index]
        self.position = np.asarray(result.position)[index]
        self.quaternion = np.asarray(result.quaternion)[index]
        self.formulation = getattr(result, "formulation", "")
