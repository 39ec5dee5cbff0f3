"""Modes from other FE programs, and decks for them (``docs/formats.md``).

Every importer returns :class:`ImportedModes`: the arrays of the ``ModalBody(...)``
constructor, in SI units and the body frame (the source model's axes, O at its origin), plus
where they came from.  ``ImportedModes.body()`` builds the ``ModalBody``; modes normalised on
the source program's own (usually consistent) mass matrix are not orthonormal on the lumped
masses, so ``body()`` passes ``orthonormalize=True`` by default (the Ritz re-solve in their
span, ``docs/formulation.md``), and ``ModalBody.frequency_shift`` says how far the frequencies
moved.

Readers, all written here (no third-party code is copied into the project):

- CalculiX: :func:`read_calculix` reads a deck (``.inp``: nodes, elements, sections,
  densities, point masses; lumped masses as sailcore lumps them) and the modes of a
  frequency step from its ASCII ``.frd`` results (``DISP`` blocks of the ``MODAL`` steps, the
  eigenvalue from the ``GK`` record, the modes unit-normalised on CalculiX's mass, ``GM`` = 1).
  CalculiX writes the expanded cross-section nodes of beams, not the beam nodes: a beam
  node's displacement and rotation are the least-squares rigid motion of its section; film
  (shell) nodes' rotations come from the displacement gradient of their elements.
  :func:`write_calculix` writes the deck of a ``SquareSail`` (made in Rust,
  ``sailcore_fe::calculix``).
- NASTRAN: :func:`read_nastran` reads a SOL 103 ``.op2`` (eigenvectors, eigenvalues, grid
  geometry) through pyNastran (the optional extra ``sailcore[nastran]``), the mass from the
  model (CONM2 and element masses of a ``.bdf``) or a given mass file.
- Any other program: the neutral ``.npz`` of :func:`write_modes_npz` / :func:`read_modes_npz`.
"""

from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path
from typing import Optional

import numpy as np

__all__ = [
    "ImportedModes", "read_calculix", "write_calculix", "read_frd", "read_inp",
    "read_nastran", "read_modes_npz", "write_modes_npz", "NEUTRAL_UNITS",
]

#: Units of the neutral ``.npz`` arrays (stored in the file as ``units``).
NEUTRAL_UNITS = {
    "nodes": "m", "mass": "kg", "modes": "m per unit modal coordinate", "omega": "rad/s",
    "rotations": "rad per unit modal coordinate", "area": "m^2", "normals": "1",
}


def _input_error(path, message: str):
    from ._core import InputError

    return InputError(f"{path}: {message}")


@dataclasses.dataclass
class ImportedModes:
    """The arrays of ``ModalBody(nodes, mass, modes, omega, rotations=, area=, normals=,
    probes=)`` read from another program, SI units; ``node_ids`` are the source program's
    node numbers of the rows, ``source`` says what was read."""

    nodes: np.ndarray
    mass: np.ndarray
    modes: np.ndarray
    omega: np.ndarray
    rotations: Optional[np.ndarray] = None
    area: Optional[np.ndarray] = None
    normals: Optional[np.ndarray] = None
    probes: dict = dataclasses.field(default_factory=dict)
    node_ids: Optional[np.ndarray] = None
    source: str = ""
    #: The path tree (N,) (-1 at the root) and the mesh {"film": (F, 3), "beams": (B, 2),
    #: "cables": (C, 2)} when the source has them (the neutral .npz keeps both).
    parents: Optional[np.ndarray] = None
    connectivity: Optional[dict] = None
    #: "mesh" or "geometry" when ``parents`` were guessed by the body that wrote them
    #: (``ModalBody.parents_guessed``), None when given.
    parents_guessed: Optional[str] = None

    def body(self, *, orthonormalize: bool = True, normalize: bool = False):
        """The ``ModalBody`` of these modes (``orthonormalize`` re-solves them on the lumped
        masses; ``normalize`` first scales each to unit lumped modal mass, for modes in an
        arbitrary normalisation)."""
        from ._core import ModalBody

        body = ModalBody(self.nodes, self.mass, self.modes, self.omega, rotations=self.rotations,
                         area=self.area, normals=self.normals, probes=self.probes or None,
                         parents=self.parents, connectivity=self.connectivity,
                         normalize=normalize, orthonormalize=orthonormalize)
        if self.parents is not None and self.parents_guessed is not None:
            body = body._with_parents_guessed(self.parents_guessed)
        return body


# -- CalculiX deck -----------------------------------------------------------------------------
@dataclasses.dataclass
class Deck:
    """What :func:`read_inp` takes from a CalculiX/ABAQUS-style deck."""

    nodes: dict            # id -> (3,) position, m
    elements: list         # (id, type, elset, [node ids])
    densities: dict        # material -> kg/m^3
    sections: dict         # elset -> (kind, material, [values])
    point_masses: dict     # elset -> kg
    probes: dict           # name -> node id (from "** probe NAME = node K" comments)


_LINE = ("B31", "B31R", "B32", "B32R", "T3D2", "T3D3")
_TRI = ("S3", "S3R", "M3D3", "CPS3", "S6", "M3D6", "CPS6")
_SHELL = _TRI + ("S4", "S4R", "M3D4", "CPS4", "S8", "S8R", "M3D8", "CPS8")


def _params(line: str) -> tuple[str, dict]:
    parts = [p.strip() for p in line[1:].split(",")]
    opts = {}
    for p in parts[1:]:
        if "=" in p:
            k, v = p.split("=", 1)
            opts[k.strip().upper()] = v.strip()
        elif p:
            opts[p.upper()] = ""
    return parts[0].upper(), opts


def read_inp(path) -> Deck:
    """Parse the parts of a CalculiX deck that carry geometry and mass (``*NODE``,
    ``*ELEMENT``, ``*MATERIAL``/``*DENSITY``, ``*BEAM``/``*SHELL``/``*MEMBRANE``/``*SOLID
    SECTION``, ``*MASS``); other keywords are skipped.  ``InputError`` naming the file and
    line for what cannot be read (``*INCLUDE`` is refused: pass the flattened deck)."""
    from .io import check_regular_file

    path = check_regular_file(path)
    text = path.read_text(errors="replace").splitlines()
    deck = Deck({}, [], {}, {}, {}, {})
    key, opts, material = "", {}, None
    pending: list = []
    for number, raw in enumerate(text, 1):
        line = raw.strip()
        if line.startswith("**"):
            m = re.match(r"\*\*\s*probe\s+(\S+)\s*=\s*node\s+(\d+)", line)
            if m:
                deck.probes[m.group(1)] = int(m.group(2))
            continue
        if not line:
            continue
        try:
            if line.startswith("*"):
                key, opts = _params(line)
                if key == "INCLUDE":
                    raise ValueError("*INCLUDE is not followed: pass a deck with everything in one file")
                if key == "MATERIAL":
                    material = opts.get("NAME", "").upper()
                pending = []
                continue
            values = [v.strip() for v in line.split(",")]
            if key == "NODE":
                xyz = np.array([float(v) if v else 0.0 for v in (values[1:4] + ["", "", ""])[:3]])
                if not np.all(np.isfinite(xyz)):
                    raise ValueError(f"node coordinates must be finite, got {xyz.tolist()}")
                deck.nodes[int(values[0])] = xyz
            elif key == "ELEMENT":
                pending += [v for v in values if v]
                if line.endswith(","):
                    continue
                etype = opts.get("TYPE", "").upper()
                deck.elements.append((int(pending[0]), etype, opts.get("ELSET", "").upper(), [int(v) for v in pending[1:]]))
                pending = []
            elif key == "DENSITY":
                rho = float(values[0])
                if not (np.isfinite(rho) and rho >= 0.0):
                    raise ValueError(f"a density must be finite and >= 0 kg/m^3, got {rho}")
                deck.densities[material] = rho
            elif key in ("BEAM SECTION", "SHELL SECTION", "MEMBRANE SECTION", "SOLID SECTION"):
                elset = opts.get("ELSET", "").upper()
                if elset not in deck.sections:  # the first data line holds the dimensions
                    deck.sections[elset] = (opts.get("SECTION", key).upper(), opts.get("MATERIAL", "").upper(),
                                            [float(v) for v in values if v])
            elif key == "MASS":
                m = float(values[0])
                if not (np.isfinite(m) and m >= 0.0):
                    raise ValueError(f"a point mass must be finite and >= 0 kg, got {m}")
                deck.point_masses[opts.get("ELSET", "").upper()] = m
        except (ValueError, IndexError) as exc:
            raise _input_error(path, f"line {number}: cannot read {raw.strip()[:60]!r} under *{key}: {exc}") from None
    if not deck.nodes:
        raise _input_error(path, "no *NODE data: not a CalculiX deck")
    return deck


def _section_area(kind: str, dims: list) -> float:
    if kind == "PIPE":
        r, t = dims[0], dims[1]
        return np.pi * (r * r - (r - t) ** 2)
    if kind in ("RECT",):
        return dims[0] * dims[1]
    if kind == "CIRC":
        return np.pi * dims[0] * dims[1] if len(dims) > 1 else np.pi * dims[0] ** 2
    return dims[0]  # a truss's *SOLID SECTION: the area


def _section_size(kind: str, dims: list) -> float:
    """Half-width of a beam section, m (where CalculiX puts the expanded nodes)."""
    if kind == "PIPE" or kind == "CIRC":
        return dims[0]
    if kind == "RECT":
        return 0.5 * max(dims[0], dims[1])
    return np.sqrt(dims[0]) / 2


def lumped_mass(deck: Deck, path="deck") -> tuple[dict, dict]:
    """Translational lumped masses and pressure areas by node id, lumped by sailcore-fe's own
    rule (``sailcore_fe::lump_masses``, through ``_core.lumped_masses``): line elements
    ``ρ A L / 2`` on their end nodes, shells ``ρ t A / n`` on their n corners (midside nodes
    carry none), point masses on their node.  The keys are the nodes the elements name
    (areas: the shells' corners), in the order the deck first names them."""
    from ._core import lumped_masses

    index: dict = {}
    elements = []
    area_nodes: dict = {}
    for eid, etype, elset, conn in deck.elements:
        if etype == "MASS":
            if elset not in deck.point_masses:
                raise _input_error(path, f"element {eid}: MASS element without a *MASS value for ELSET={elset}")
            elements.append(("point", [conn[0]], [float(deck.point_masses[elset])]))
            index.setdefault(conn[0], len(index))
            continue
        sec = deck.sections.get(elset)
        if sec is None:
            raise _input_error(path, f"element {eid} ({etype}, ELSET={elset}) has no section")
        kind, mat, dims = sec
        rho = deck.densities.get(mat)
        if rho is None:
            raise _input_error(path, f"material {mat!r} of ELSET={elset} has no *DENSITY")
        absent = [n for n in conn if n not in deck.nodes]
        if absent or not conn:
            raise _input_error(path, f"element {eid} ({etype}, ELSET={elset}): " + (
                f"node {absent[0]} is not in the deck's *NODE data" if absent else "no nodes"))
        need = 2 if kind in ("PIPE", "RECT") else 1
        if len(dims) < need:
            raise _input_error(path, f"section of ELSET={elset} ({kind}): expected {need} dimension(s) on its first "
                                     f"data line, got {len(dims)}")
        x = [deck.nodes[n] for n in conn]
        if etype in _LINE:
            length = float(np.linalg.norm(x[-1] - x[0]))
            elements.append(("line", [conn[0], conn[-1]], [float(rho), float(_section_area(kind, dims)), length]))
        elif etype in _SHELL:
            corners = conn[:3] if etype in _TRI else conn[:4]
            p = [deck.nodes[n] for n in corners]
            a = 0.5 * np.linalg.norm(np.cross(p[1] - p[0], p[2] - p[0]))
            if len(p) == 4:
                a += 0.5 * np.linalg.norm(np.cross(p[2] - p[0], p[3] - p[0]))
            elements.append(("shell", list(corners), [float(rho), float(dims[0]), float(a)]))
            area_nodes.update(dict.fromkeys(corners))
        else:
            raise _input_error(path, f"element {eid}: type {etype} is not read (line: {', '.join(_LINE)}; "
                                     f"shell: {', '.join(_SHELL)}; MASS)")
        for n in elements[-1][1]:
            index.setdefault(n, len(index))
    mass, area = lumped_masses(len(index), [(k, [index[n] for n in nodes], v) for k, nodes, v in elements])
    return {n: float(mass[i]) for n, i in index.items()}, {n: float(area[index[n]]) for n in area_nodes}


# -- CalculiX results --------------------------------------------------------------------------
def read_frd(path) -> tuple[dict, dict, list]:
    """The node coordinates {id: (3,)}, the elements {id: [node ids]} and the modes [(mode
    number, eigenvalue ω² in (rad/s)², generalized mass, {id: (3,) displacement})] of the
    frequency steps of an ASCII ``.frd`` file."""
    from .io import check_regular_file

    path = check_regular_file(path)
    with open(path, "rb") as fh:
        head = fh.read(4096)
    if b"\0" in head:
        raise _input_error(path, "a binary .frd: write ASCII results (CalculiX's default *NODE FILE)")
    coords: dict = {}
    elements: dict = {}
    modes: list = []
    block = None
    element = None
    meta: dict = {}
    wide = 10
    disp: dict = {}
    with open(path, errors="replace") as fh:
        for number, line in enumerate(fh, 1):
            tag = line[:6]
            try:
                if tag == "    2C":
                    block, wide = "nodes", (10 if line.split()[-1] == "1" else 5)
                elif tag == "    3C":
                    block = "elements"
                elif block == "elements" and line.startswith(" -1"):
                    element = int(line[3:3 + wide])
                    elements[element] = []
                elif block == "elements" and line.startswith(" -2"):
                    elements[element] += [int(line[3 + wide * i:3 + wide * (i + 1)]) for i in range((len(line.rstrip()) - 3) // wide)]
                elif tag == "    1P":
                    key, *rest = line[6:].split()
                    meta[key] = rest[0] if rest else ""
                elif tag == "  100C":
                    block = "result-head"
                    wide = 10 if line.split()[-1] == "1" else 5
                elif line.startswith(" -4") and block == "result-head":
                    name = line.split()[1]
                    block = "disp" if name == "DISP" and "MODE" in meta else "skip"
                    disp = {}
                elif line.startswith(" -1") and block in ("nodes", "disp"):
                    node = int(line[3:3 + wide])
                    vals = line[3 + wide:].rstrip("\n")
                    v = np.array([float(vals[12 * i:12 * i + 12]) for i in range(3)])
                    if block == "nodes":
                        coords[node] = v
                    elif block == "disp":
                        disp[node] = v
                elif line.startswith(" -3"):
                    if block == "disp":
                        modes.append((int(meta["MODE"]), float(meta.get("GK", "nan")), float(meta.get("GM", "nan")), disp))
                        meta = {k: v for k, v in meta.items() if k not in ("MODE", "GK", "GM")}
                    block = None
            except (ValueError, IndexError, KeyError) as exc:
                raise _input_error(path, f"line {number}: cannot read {line.strip()[:60]!r}: {exc}") from None
    # A block still open at the end: the file was cut (a last mode would be dropped silently).
    open_block = {"nodes": "the node block (2C)", "elements": "the element block (3C)",
                  "disp": f"the DISP block of mode {meta.get('MODE', '?')}"}.get(block)
    if open_block is not None:
        raise _input_error(path, f"the file ends inside {open_block}: truncated (no ' -3' closes it)")
    for eid, conn in elements.items():
        if not conn:
            raise _input_error(path, f"element {eid} has no nodes: a truncated element block (3C)")
        absent = next((c for c in conn if c not in coords), None)
        if absent is not None:
            raise _input_error(path, f"element {eid}: node {absent} has no coordinates in the node block (2C)")
    return coords, elements, modes


def _film_rotations(deck: Deck, index: dict, shapes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Area-weighted mean rotation of the shell elements at each node (the sailcore FE
    convention, ``rust/sailcore-fe/src/export.rs``: in the element frame (g1, g2, n),
    θ1 = ∂φn/∂ξ2, θ2 = −∂φn/∂ξ1, θn = ½(∂φ2/∂ξ1 − ∂φ1/∂ξ2)), and the area-weighted normals.
    ``shapes`` (N, 3, n); returns rotations (N, 3, n) and normals (N, 3)."""
    n_nodes, _, n = shapes.shape
    rot = np.zeros_like(shapes)
    weight = np.zeros(n_nodes)
    normal = np.zeros((n_nodes, 3))
    for _, etype, _, conn in deck.elements:
        if etype not in _TRI:
            continue
        ids = [index[c] for c in conn[:3] if c in index]
        if len(ids) != 3:
            continue
        x = np.array([deck.nodes[c] for c in conn[:3]])
        e1, e2 = x[1] - x[0], x[2] - x[0]
        nrm = np.cross(e1, e2)
        a = 0.5 * np.linalg.norm(nrm)
        nz = nrm / (2 * a)
        g1 = e1 / np.linalg.norm(e1)
        g2 = np.cross(nz, g1)
        # gradients of the linear shape functions in (g1, g2)
        xy = np.stack([x @ g1, x @ g2], axis=1)
        jac = np.array([xy[1] - xy[0], xy[2] - xy[0]]).T
        dn = np.linalg.solve(jac.T, np.array([[-1.0, 1.0, 0.0], [-1.0, 0.0, 1.0]]))  # (2, 3): d N_a / d xi_k
        phi = shapes[ids]  # (3 nodes, 3, n)
        p = np.einsum("ajn,cj->acn", phi, np.stack([g1, g2, nz]))  # components in the element frame
        d = np.einsum("ka,acn->ckn", dn, p)  # d[c, k] = d(phi . e_c)/d xi_k
        theta = (g1[:, None] * d[2, 1] - g2[:, None] * d[2, 0] + nz[:, None] * 0.5 * (d[1, 0] - d[0, 1]))
        for i in ids:
            rot[i] += a * theta
            weight[i] += a
            normal[i] += 2 * a * nz
    has = weight > 0
    rot[has] /= weight[has, None, None]
    return rot, normal


def _expanded_nodes(deck: Deck, coords: dict, frd_elements: dict, wanted) -> tuple[dict, dict]:
    """CalculiX expands beams and shells to solids and writes the solids' nodes, not the
    deck's; the expanded element keeps its number.  Each expanded node belongs to the
    nearest node of its deck element.  Returns, for the wanted nodes, {node: ids of its
    expanded shell nodes} and {node: (ids, offsets (k, 3)) of the section nodes of its beam
    of the largest section} (offsets from the node, for the rigid-section fit)."""
    shell: dict = {}
    beam: dict = {}
    beam_size: dict = {}
    for eid, etype, elset, conn in deck.elements:
        if etype == "MASS" or eid not in frd_elements:
            continue
        own = np.array([deck.nodes[c] for c in conn])
        ids = np.array(frd_elements[eid])
        xe = np.array([coords[i] for i in ids])
        owner = np.argmin(np.linalg.norm(xe[:, None, :] - own[None, :, :], axis=2), axis=1)
        size = _section_size(*deck.sections[elset][::2]) if etype in _LINE else 0.0
        for j, c in enumerate(conn):
            if c not in wanted:
                continue
            mine = ids[owner == j]
            if etype in _SHELL:
                shell.setdefault(c, set()).update(mine.tolist())
            elif etype in _LINE and size > beam_size.get(c, 0.0):
                beam_size[c] = size
                beam[c] = (mine, np.array([coords[i] for i in mine]) - deck.nodes[c])
    return {k: sorted(v) for k, v in shell.items()}, beam


def _section_motion(ids, offsets, disp: dict) -> tuple[np.ndarray, np.ndarray]:
    """The rigid motion (u0, θ) of a cross-section from its nodes' displacements, least
    squares: u_i = u0 + θ × d_i (the offsets d_i are centred on the beam node)."""
    d = offsets
    a = np.zeros((len(d), 3, 6))
    a[:, :, :3] = np.eye(3)
    # θ × d = −[d]× θ
    a[:, 0, 4], a[:, 0, 5] = d[:, 2], -d[:, 1]
    a[:, 1, 3], a[:, 1, 5] = -d[:, 2], d[:, 0]
    a[:, 2, 3], a[:, 2, 4] = d[:, 1], -d[:, 0]
    b = np.concatenate([disp[i] for i in ids])
    x = np.linalg.lstsq(a.reshape(-1, 6), b, rcond=None)[0]
    return x[:3], x[3:]


def read_calculix(deck_path, frd_path, *, probes: Optional[dict] = None) -> ImportedModes:
    """The modes of the frequency step of ``frd_path`` with the mass of ``deck_path``'s
    lumped masses (see :func:`lumped_mass`); nodes that carry no mass and are no probe (the
    midside nodes of quadratic beams) are left out.  ``probes`` {name: CalculiX node id}
    adds to those named in the deck's ``** probe`` comments (sailcore's decks have them)."""
    deck = read_inp(deck_path)
    mass_by_id, area_by_id = lumped_mass(deck, deck_path)
    named = dict(deck.probes)
    named.update(probes or {})
    for name, nid in named.items():
        if nid not in deck.nodes:
            raise _input_error(deck_path, f"probe {name!r}: node {nid} is not in the deck")
    keep = sorted(n for n in deck.nodes if mass_by_id.get(n, 0.0) > 0.0 or n in named.values())
    index = {n: i for i, n in enumerate(keep)}
    coords, frd_elements, modes = read_frd(frd_path)
    if not modes:
        raise _input_error(frd_path, "no modes: no DISP results of a *FREQUENCY step (MODE records) in the file "
                                     "(did CalculiX stop before the frequency step? see its .sta and output)")
    modes.sort(key=lambda m: m[0])
    shells, beams = _expanded_nodes(deck, coords, frd_elements, set(keep))
    missing = [n for n in keep if n not in modes[0][3] and n not in beams and n not in shells]
    if missing:
        raise _input_error(frd_path, f"{len(missing)} deck nodes have no displacement (first: node {missing[0]}): "
                                     f"request *NODE FILE U in the frequency step")
    shapes = np.zeros((len(keep), 3, len(modes)))
    beam_rot = {}
    for k, (number, _, _, disp) in enumerate(modes):
        for i, n in enumerate(keep):
            try:
                if n in disp:
                    shapes[i, :, k] = disp[n]
                elif n in shells:  # the mean of the shell's layers: the mid-surface
                    shapes[i, :, k] = np.mean([disp[j] for j in shells[n]], axis=0)
                else:  # the beam node's motion from its expanded section
                    shapes[i, :, k], beam_rot[i, k] = _section_motion(*beams[n], disp)
            except (KeyError, IndexError) as exc:  # a truncated or partial MODE block
                raise _input_error(frd_path, f"mode {number}: no displacement for node {exc.args[0] if exc.args else '?'} "
                                             f"(needed for deck node {n}): a truncated or partial MODE block") from None
    eig = np.array([m[1] for m in modes])
    if np.any(~(eig > 0)):
        k = int(np.argmax(~(eig > 0)))
        raise _input_error(frd_path, f"mode {modes[k][0]} has eigenvalue {eig[k]} (rad/s)^2: rigid-body or "
                                     f"unstable modes are not elastic modes of a body: fix the model's supports")
    rotations, normals = _film_rotations(deck, index, shapes)
    for (i, k), theta in beam_rot.items():
        rotations[i, :, k] = theta
    nrm = np.linalg.norm(normals, axis=1)
    normals = np.where(nrm[:, None] > 0, normals / np.where(nrm > 0, nrm, 1)[:, None], [0.0, 0.0, 1.0])
    return ImportedModes(
        nodes=np.array([deck.nodes[n] for n in keep]), mass=np.array([mass_by_id.get(n, 0.0) for n in keep]),
        modes=shapes, omega=np.sqrt(eig), rotations=rotations, area=np.array([area_by_id.get(n, 0.0) for n in keep]),
        normals=normals, probes={name: index[n] for name, n in named.items() if n in index},
        node_ids=np.array(keep), source=f"CalculiX {Path(deck_path).name} + {Path(frd_path).name}",
    )


def write_calculix(path, sail=None, *, pressure: Optional[float] = None, n_modes: int = 10) -> Path:
    """Write the CalculiX deck of ``sail`` (a ``SquareSail``, the paper's by default) for the
    pretension, ``pressure`` and ``n_modes`` prestressed modes; returns the path."""
    from ._core import PAPER_PRESSURE, SquareSail
    from .io import atomic_write

    sail = SquareSail() if sail is None else sail
    text = sail.calculix_deck(PAPER_PRESSURE if pressure is None else pressure, n_modes)
    path = Path(os.fspath(path))
    with atomic_write(path) as fh:
        fh.write(text.encode())
    return path


# -- neutral .npz --------------------------------------------------------------------------------
_NEUTRAL_REQUIRED = ("nodes", "mass", "modes", "omega")
_NEUTRAL_OPTIONAL = ("rotations", "area", "normals")


def write_modes_npz(path, modes) -> Path:
    """Write :class:`ImportedModes` (or a ``ModalBody``) as the neutral ``.npz``
    (``docs/formats.md``): ``nodes`` (N, 3) m, ``mass`` (N,) kg, ``modes`` (N, 3, n),
    ``omega`` (n,) rad/s; optional ``rotations`` (N, 3, n), ``area`` (N,) m², ``normals``
    (N, 3); ``probe_names``/``probe_nodes``; ``units`` (name=unit lines)."""
    from .io import write_npz

    path = Path(os.fspath(path))
    arrays = {k: np.asarray(getattr(modes, k), dtype=float) for k in _NEUTRAL_REQUIRED}
    for k in _NEUTRAL_OPTIONAL:
        v = getattr(modes, k, None)
        if v is not None:
            arrays[k] = np.asarray(v, dtype=float)
    parents = getattr(modes, "parents", None)
    if parents is not None:  # the path tree: without it a reader would have to guess one
        arrays["parents"] = np.asarray(parents, dtype=np.int64)
        guessed = getattr(modes, "parents_guessed", None)
        if guessed is not None:  # ... and whether it was itself a guess
            arrays["parents_guessed"] = np.array(guessed)
    for k, v in (getattr(modes, "connectivity", None) or {}).items():
        arrays[f"connectivity_{k}"] = np.asarray(v, dtype=np.int64)
    probes = dict(modes.probes or {})
    arrays["probe_names"] = np.array(list(probes.keys()), dtype=str)
    arrays["probe_nodes"] = np.array(list(probes.values()), dtype=np.int64)
    arrays["units"] = np.array("\n".join(f"{k}={v}" for k, v in NEUTRAL_UNITS.items()))
    write_npz(path, arrays)
    return path


def read_modes_npz(path) -> ImportedModes:
    """Read the neutral ``.npz`` of :func:`write_modes_npz` (any program can write one with
    ``numpy.savez``); ``InputError`` naming the file for a missing array or a wrong shape."""
    from .io import _read_npz

    f = _read_npz(path, "modes")
    missing = [k for k in _NEUTRAL_REQUIRED if k not in f]
    if missing:
        raise _input_error(path, f"not a modes file: missing {', '.join(map(repr, missing))} "
                                 f"(required: {', '.join(_NEUTRAL_REQUIRED)})")
    for k in _NEUTRAL_REQUIRED + _NEUTRAL_OPTIONAL:
        if k in f and f[k].dtype.kind not in "iuf":
            raise _input_error(path, f"array {k!r} has dtype {f[k].dtype}, expected real numbers")
    nodes, modes, omega = f["nodes"], f["modes"], np.atleast_1d(f["omega"])
    if nodes.ndim != 2 or nodes.shape[1] != 3:
        raise _input_error(path, f"array 'nodes' has shape {nodes.shape}, expected (N, 3)")
    n_nodes = len(nodes)
    if modes.shape != (n_nodes, 3, len(omega)):
        raise _input_error(path, f"array 'modes' has shape {modes.shape}, expected ({n_nodes}, 3, {len(omega)})")
    probes = {}
    if ("probe_names" in f) != ("probe_nodes" in f):
        raise _input_error(path, "'probe_names' and 'probe_nodes' come together: one of them is missing")
    if "probe_names" in f:
        names, ids = np.atleast_1d(f["probe_names"]).tolist(), np.atleast_1d(f["probe_nodes"]).tolist()
        if len(names) != len(ids):
            raise _input_error(path, f"{len(names)} probe names but {len(ids)} probe nodes")
        if len(set(names)) != len(names):
            raise _input_error(path, f"probe name {next(k for k in names if names.count(k) > 1)!r} appears twice")
        bad = [(k, v) for k, v in zip(names, ids) if not (isinstance(v, int) and 0 <= v < n_nodes)]
        if bad:
            raise _input_error(path, f"probe {bad[0][0]!r}: node {bad[0][1]!r} is not a node index 0..{n_nodes - 1}")
        probes = {str(k): int(v) for k, v in zip(names, ids)}
    units = str(f["units"]) if "units" in f else ""
    for line in units.splitlines():
        k, _, unit = line.partition("=")
        if k in NEUTRAL_UNITS and unit != NEUTRAL_UNITS[k]:
            raise _input_error(path, f"array {k!r} is in {unit!r}; the format's unit is {NEUTRAL_UNITS[k]!r}")
    connectivity = {k[len("connectivity_"):]: v for k, v in f.items() if k.startswith("connectivity_")} or None
    for k, v in (connectivity or {}).items():
        if v.dtype.kind not in "iu":
            raise _input_error(path, f"array 'connectivity_{k}' has dtype {v.dtype}, expected integer node indices")
    parents = f.get("parents")
    if parents is not None and (parents.dtype.kind not in "iu" or parents.shape != (n_nodes,)):
        raise _input_error(path, f"array 'parents' has shape {parents.shape} and dtype {parents.dtype}, "
                                 f"expected ({n_nodes},) integer node indices (-1 at the root)")
    guessed = None
    if "parents_guessed" in f:
        from .io import parents_guessed

        guessed = parents_guessed(path, f)
        if guessed not in ("mesh", "geometry") or parents is None:
            raise _input_error(path, f"array 'parents_guessed' is {guessed!r}"
                                     f"{'' if parents is not None else ' without parents'}: expected \"mesh\" or "
                                     "\"geometry\", beside 'parents'")
    return ImportedModes(nodes=nodes, mass=f["mass"], modes=modes, omega=omega,
                         rotations=f.get("rotations"), area=f.get("area"), normals=f.get("normals"),
                         probes=probes, source=f"neutral .npz {Path(path).name}", parents=parents,
                         connectivity=connectivity, parents_guessed=guessed)


# -- NASTRAN ---------------------------------------------------------------------------------------
def read_nastran(op2_path, *, bdf=None, mass=None, subcase: Optional[int] = None) -> ImportedModes:
    """The modes of a SOL 103 ``.op2`` (eigenvectors, eigenvalues, grid geometry) through
    pyNastran (``pip install 'sailcore[nastran]'``).  The lumped masses come from ``mass``
    (an (N,) array or a ``.npy``/``.txt`` file in the order of the OP2's grids, kg) or else
    from ``bdf`` (a ``.bdf`` deck: CONM2 masses plus element masses lumped on the grids by
    pyNastran's ``mass_properties`` per element, shared equally by its nodes).  Rotations
    are the eigenvectors' R1..R3."""
    try:
        from pyNastran.op2.op2_geom import OP2Geom
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError("reading NASTRAN OP2 files needs pyNastran: pip install 'sailcore[nastran]'") from None
    op2 = OP2Geom(debug=False, log=None)  # the results and the geometry tables (GEOM1 grids)
    try:
        op2.read_op2(os.fspath(op2_path), build_dataframe=False)
    except Exception as exc:
        raise _input_error(op2_path, f"cannot read the OP2: {type(exc).__name__}: {exc}") from None
    vectors = op2.eigenvectors
    if not vectors:
        raise _input_error(op2_path, "no eigenvectors: not the OP2 of a SOL 103 run")
    key = subcase if subcase is not None else sorted(vectors)[0]
    if key not in vectors:
        raise _input_error(op2_path, f"no subcase {key}; the file has {sorted(vectors)}")
    ev = vectors[key]
    grid_ids = ev.node_gridtype[:, 0]
    data = np.asarray(ev.data)  # (n_modes, N, 6)
    eigvals = np.asarray(ev.eigns if hasattr(ev, "eigns") else ev.eigrs, dtype=float)
    if np.any(~(eigvals > 0)):
        raise _input_error(op2_path, "rigid-body or negative eigenvalues: keep only the elastic modes of a supported model")
    geometry = None
    model = None
    if bdf is not None:
        from pyNastran.bdf.bdf import BDF

        model = BDF(debug=False, log=None)
        try:
            model.read_bdf(os.fspath(bdf), xref=True)
        except Exception as exc:
            raise _input_error(bdf, f"cannot read the BDF: {type(exc).__name__}: {' '.join(str(exc).split())[:300]}") from None
        geometry = {nid: np.asarray(model.nodes[nid].get_position()) for nid in grid_ids}
    elif getattr(op2, "nodes", None):
        geometry = {nid: np.asarray(op2.nodes[nid].get_position()) for nid in grid_ids}
    if geometry is None:
        raise _input_error(op2_path, "no grid geometry in the OP2 (write it with PARAM,POST,-1 / the GEOM tables) "
                                     "and no bdf= given")
    if mass is not None:
        m = np.load(mass) if isinstance(mass, (str, os.PathLike)) and str(mass).endswith(".npy") else (
            np.loadtxt(mass) if isinstance(mass, (str, os.PathLike)) else np.asarray(mass, dtype=float))
        if m.shape != (len(grid_ids),):
            raise _input_error(op2_path, f"mass has shape {m.shape}, expected ({len(grid_ids)},) (one per grid)")
    elif model is not None:
        m = _nastran_lumped_mass(model, grid_ids)
    else:
        raise _input_error(op2_path, "no mass: give bdf= (CONM2 and element masses) or mass= (one per grid, kg)")
    return ImportedModes(
        nodes=np.array([geometry[n] for n in grid_ids]), mass=m,
        modes=data[:, :, :3].transpose(1, 2, 0).copy(), omega=np.sqrt(eigvals),
        rotations=data[:, :, 3:6].transpose(1, 2, 0).copy(), node_ids=np.asarray(grid_ids),
        source=f"NASTRAN {Path(op2_path).name}",
    )


def _nastran_lumped_mass(model, grid_ids) -> np.ndarray:
    index = {int(n): i for i, n in enumerate(grid_ids)}
    m = np.zeros(len(grid_ids))
    for mass in model.masses.values():
        if mass.type == "CONM2":
            m[index[mass.nid]] += mass.mass
        elif hasattr(mass, "nid"):
            m[index[mass.nid]] += mass.Mass()
    for elem in model.elements.values():
        try:
            em = elem.Mass()
        except (AttributeError, NotImplementedError):
            continue
        nodes = [n for n in elem.node_ids if n is not None]
        for n in nodes:
            m[index[n]] += em / len(nodes)
    return m
