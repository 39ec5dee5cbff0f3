"""Example lumped-mass modal bodies built with a small Euler-Bernoulli finite-element model.

Everything here is plain numpy.  Each generator returns a ``dict`` of arrays with the keys

``nodes``      (N, 3) m      node positions in the body frame, relative to O (the hub)
``mass``       (N,) kg       lumped nodal masses
``modes``      (N, 3, n) m   translational mode shapes per unit modal coordinate q,
                             mass-normalised: ``sum_i m_i modes[i].T @ modes[i] = I_n``
``rotations``  (N, 3, n) rad nodal rotation vectors per unit q (FE convention: for a
                             deflection w along z, theta_x = dw/dy, theta_y = -dw/dx)
``omega``      (n,) rad/s    natural circular frequencies (hub fixed)
``area``       (N,) m^2      area carried by each node (for solar pressure)
``normals``    (N, 3)        unit normals of those areas, body frame (+z)
``probes``     dict          name -> node index
``parents``    (N,) int      foreshortening path tree (-1 = root), each node's neighbour
                             towards the hub along the structure

so that they do not depend on ``sailcore.ModalBody``; ``to_modal_body(d)`` builds one.

The modes are hub-fixed ("clamped at O") cantilever modes: the FE model clamps the root
node (deflection and slope zero).  Each beam element has the consistent Hermite bending
stiffness; the mass is lumped on the translational degrees of freedom (half of each
element's mass to each of its end nodes, plus point masses); the rotational degrees of
freedom carry no mass and are condensed out statically (Guyan condensation, exact for
this mass model); the eigenproblem ``K_c w = Omega^2 M w`` is solved with
``numpy.linalg.eigh`` of the mass-scaled matrix ``M^-1/2 K_c M^-1/2``, and the nodal
rotations are recovered from the condensation, ``s = -K_ss^-1 K_sw w``.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "cantilever_fe",
    "cantilever_beam",
    "boom_cross",
    "pipe_section",
    "to_modal_body",
]

_AXES = {"x": 0, "y": 1, "z": 2}


def _unit(axis: str) -> np.ndarray:
    try:
        e = np.zeros(3)
        e[_AXES[axis]] = 1.0
        return e
    except KeyError:
        raise ValueError(f"axis must be one of 'x', 'y', 'z', not {axis!r}") from None


def pipe_section(radius: float, wall: float, density: float, youngs_modulus: float):
    """Thin-walled circular pipe: returns ``(EI [N m^2], mass_per_length [kg/m])``.

    ``radius`` and ``wall`` in m, ``density`` in kg/m^3, ``youngs_modulus`` in Pa; thin-wall
    formulas I = pi r^3 t, A = 2 pi r t.
    """
    second_moment = np.pi * radius**3 * wall
    area = 2.0 * np.pi * radius * wall
    return youngs_modulus * second_moment, density * area


def cantilever_fe(length: float, n_elements: int, EI: float, mass_per_length: float,
                  tip_mass: float = 0.0):
    """Hub-fixed modes of a uniform Euler-Bernoulli cantilever (one bending plane).

    Nodes 0..n_elements at s = k * length / n_elements; node 0 is clamped.

    Returns ``(s, m, W, S, Omega)``:
    ``s`` (n_elements+1,) m node abscissae; ``m`` (n_elements+1,) kg lumped masses (node 0
    gets half of the first element's mass, the tip node gets ``tip_mass`` in addition);
    ``W`` (n_elements+1, n_elements) deflections per unit q, mass-normalised
    (``W.T @ diag(m) @ W = I``), zero at node 0; ``S`` (same shape) slopes dw/ds per unit q;
    ``Omega`` (n_elements,) rad/s ascending.  Sign: each mode's tip deflection is positive.
    """
    ne = int(n_elements)
    if ne < 1:
        raise ValueError("n_elements must be >= 1")
    if length <= 0 or EI <= 0 or mass_per_length < 0 or tip_mass < 0:
        raise ValueError("length, EI must be > 0; masses >= 0")
    h = length / ne
    nn = ne + 1
    ndof = 2 * nn  # (w_k, s_k) for each node
    k = EI / h**3 * np.array([
        [12.0, 6 * h, -12.0, 6 * h],
        [6 * h, 4 * h * h, -6 * h, 2 * h * h],
        [-12.0, -6 * h, 12.0, -6 * h],
        [6 * h, 2 * h * h, -6 * h, 4 * h * h],
    ])
    K = np.zeros((ndof, ndof))
    for e in range(ne):
        idx = np.arange(2 * e, 2 * e + 4)
        K[np.ix_(idx, idx)] += k
    m = np.zeros(nn)
    m[:-1] += 0.5 * mass_per_length * h
    m[1:] += 0.5 * mass_per_length * h
    m[-1] += tip_mass
    # clamp node 0: drop w_0, s_0
    free = np.arange(2, ndof)
    Kf = K[np.ix_(free, free)]
    iw = np.arange(0, Kf.shape[0], 2)  # w_1..w_ne
    is_ = np.arange(1, Kf.shape[0], 2)  # s_1..s_ne
    Kww = Kf[np.ix_(iw, iw)]
    Kws = Kf[np.ix_(iw, is_)]
    Kss = Kf[np.ix_(is_, is_)]
    Kc = Kww - Kws @ np.linalg.solve(Kss, Kws.T)
    Kc = 0.5 * (Kc + Kc.T)
    mw = m[1:]
    if np.any(mw <= 0):
        raise ValueError("every free node needs a positive mass (mass_per_length > 0)")
    d = 1.0 / np.sqrt(mw)
    lam, V = np.linalg.eigh(d[:, None] * Kc * d[None, :])
    Wf = d[:, None] * V  # mass-normalised
    Sf = -np.linalg.solve(Kss, Kws.T @ Wf)
    sign = np.sign(Wf[-1, :])
    sign[sign == 0] = 1.0
    Wf = Wf * sign
    Sf = Sf * sign
    W = np.zeros((nn, ne))
    S = np.zeros((nn, ne))
    W[1:] = Wf
    S[1:] = Sf
    s = np.linspace(0.0, length, nn)
    return s, m, W, S, np.sqrt(np.maximum(lam, 0.0))


def cantilever_beam(length: float = 10.0, n_elements: int = 20, EI: float = 1.0e4,
                    mass_per_length: float = 1.0, n_modes: int = 3, axis: str = "x",
                    bending: str = "z", tip_mass: float = 0.0, hub_mass: float = 0.0,
                    cross_mass: float = 0.0, cross_half_width: float = 1.0):
    """A uniform cantilever from the hub O along ``axis``, bending along ``bending``.

    Parameters: ``length`` m; ``n_elements`` beam elements; ``EI`` N m^2;
    ``mass_per_length`` kg/m; ``n_modes`` number of (lowest) bending modes kept;
    ``axis`` the beam direction and ``bending`` the deflection direction ('x','y','z',
    different); ``tip_mass`` kg point mass at the tip; ``hub_mass`` kg added at the root
    node (at O).

    A bare beam has all its masses on one line, so its rigid inertia about ``axis`` is
    zero (singular mass matrix: it cannot be simulated as a free body).  ``cross_mass``
    > 0 adds a rigid cross-piece at the hub: two point masses of ``cross_mass`` kg each at
    +-``cross_half_width`` m along the third axis (perpendicular to ``axis`` and
    ``bending``).  They are rigidly attached to the hub, so they do not move in the
    hub-fixed modes and do not change the frequencies, but they make the inertia positive
    definite.

    Nodes: 0 = root (at O), 1..n_elements along the beam (n_elements = tip), then the two
    cross-piece nodes if any.  Probes: "hub" (0), "tip" (n_elements), "root" (0).
    Areas are 0 (no pressure surface); normals +z.  See the module docstring for the keys.
    """
    e = _unit(axis)
    b = _unit(bending)
    if abs(e @ b) > 0:
        raise ValueError("bending must differ from axis")
    if not 1 <= n_modes <= n_elements:
        raise ValueError("need 1 <= n_modes <= n_elements")
    s, m, W, S, Om = cantilever_fe(length, n_elements, EI, mass_per_length, tip_mass)
    W, S, Om = W[:, :n_modes], S[:, :n_modes], Om[:n_modes]
    nb = n_elements + 1
    m = m.copy()
    m[0] += hub_mass
    rot_dir = np.cross(e, b)  # rotation vector per unit slope dw/ds
    nodes = [s[:, None] * e[None, :]]
    masses = [m]
    modes = [W[:, None, :] * b[None, :, None]]
    rots = [S[:, None, :] * rot_dir[None, :, None]]
    parents = [np.arange(-1, nb - 1)]
    if cross_mass > 0:
        c = np.cross(e, b)
        nodes.append(np.array([c, -c]) * cross_half_width)
        masses.append(np.full(2, float(cross_mass)))
        modes.append(np.zeros((2, 3, n_modes)))
        rots.append(np.zeros((2, 3, n_modes)))
        parents.append(np.zeros(2, dtype=int))
    nodes = np.concatenate(nodes)
    N = nodes.shape[0]
    return {
        "nodes": nodes,
        "mass": np.concatenate(masses),
        "modes": np.concatenate(modes),
        "rotations": np.concatenate(rots),
        "omega": Om.copy(),
        "area": np.zeros(N),
        "normals": np.tile([0.0, 0.0, 1.0], (N, 1)),
        "probes": {"hub": 0, "root": 0, "tip": n_elements},
        "parents": np.concatenate(parents).astype(int),
    }


_BOOM_DIRS = np.array([[1.0, 0, 0], [0, 1.0, 0], [-1.0, 0, 0], [0, -1.0, 0]])
# combinations of the four booms' identical cantilever modes (hub fixed, booms
# uncoupled): umbrella, rocking about y (tips 1/3), rocking about x (tips 2/4), saddle
_PATTERNS = np.array([
    [0.5, 0.5, 0.5, 0.5],
    [1 / np.sqrt(2), 0.0, -1 / np.sqrt(2), 0.0],
    [0.0, 1 / np.sqrt(2), 0.0, -1 / np.sqrt(2)],
    [0.5, -0.5, 0.5, -0.5],
])


def boom_cross(boom_length: float = 106.0, n_elements: int = 6, EI: float | None = None,
               mass_per_length: float | None = None, tip_mass: float = 0.58,
               hub_mass: float = 54.84, payload_mass: float = 228.0,
               mast_length: float = 2.0, n_modes: int = 3, in_plane: bool = False,
               EI_in_plane: float | None = None, sail_area: float | None = None):
    """Four cantilever booms along +x, +y, -x, -y from a hub, with a mast and payload.

    A valid free body resembling the paper's sail without its membranes (defaults: the
    paper's booms, tip plates, stowage and payload; thin-walled pipe booms of radius
    0.229 m, wall 7.5 um, density 1908 kg/m^3, E = 124 GPa, so EI ~ 3.5e4 N m^2 and
    mu ~ 0.0206 kg/m; first bending frequency ~ 0.03 Hz with the tip plates).

    Parameters: ``boom_length`` m; ``n_elements`` beam elements per boom; ``EI`` N m^2 and
    ``mass_per_length`` kg/m of the booms (default: the pipe above); ``tip_mass`` kg at each
    boom tip; ``hub_mass`` kg at O; ``payload_mass`` kg at (0, 0, ``mast_length``) on a rigid
    mast (the mast's own mass neglected); ``n_modes`` modes kept (lowest first);
    ``in_plane``: also include in-plane bending (deflection along e_z x e_boom) with
    ``EI_in_plane`` (default EI); ``sail_area`` m^2 notional pressure area carried by the
    boom nodes, distributed over the free boom nodes in proportion to their tributary
    length (default 2 * boom_length^2, the square sail spanned by the tips); hub and mast
    carry none.

    Modes are hub-fixed: the hub and the payload do not move.  The four booms are
    uncoupled, so each cantilever frequency is 4-fold (8-fold with in_plane and equal EI)
    degenerate; the modes are returned as the symmetric combinations, for each cantilever
    mode in ascending order: out-of-plane umbrella (all tips +z), rocking (tips 1, 3
    opposite), rocking (tips 2, 4 opposite), saddle; then, if ``in_plane``, the in-plane
    combinations with the same patterns (the first is the rotation-like "swirl" mode);
    sorted stably by frequency.

    Nodes: 0 = hub (at O); then boom k (k = 1..4) nodes 1..n_elements at indices
    1 + (k-1) n_elements ... k n_elements (tip last); last node = payload.
    Probes: "hub", "tip1".."tip4", "payload".  Parents: along each boom towards the hub;
    payload -> hub.  Normals +z.  See the module docstring for the keys.
    """
    pipe_EI, pipe_mu = pipe_section(0.229, 7.5e-6, 1908.0, 124e9)
    EI = pipe_EI if EI is None else float(EI)
    mu = pipe_mu if mass_per_length is None else float(mass_per_length)
    EI_ip = EI if EI_in_plane is None else float(EI_in_plane)
    ne = int(n_elements)
    s, m, W, S, Om = cantilever_fe(boom_length, ne, EI, mu, tip_mass)
    families = [(W, S, Om, "out")]
    if in_plane:
        s2, m2, W2, S2, Om2 = cantilever_fe(boom_length, ne, EI_ip, mu, tip_mass)
        families.append((W2, S2, Om2, "in"))
    N = 1 + 4 * ne + 1
    nodes = np.zeros((N, 3))
    mass = np.zeros(N)
    parents = np.zeros(N, dtype=int)
    parents[0] = -1
    mass[0] = hub_mass + 4 * m[0]
    area = np.zeros(N)
    trib = np.full(ne, boom_length / ne)
    trib[-1] *= 0.5
    total_area = 2.0 * boom_length**2 if sail_area is None else float(sail_area)
    for k in range(4):
        idx = 1 + k * ne + np.arange(ne)
        nodes[idx] = s[1:, None] * _BOOM_DIRS[k][None, :]
        mass[idx] = m[1:]
        parents[idx] = np.concatenate([[0], idx[:-1]])
        area[idx] = total_area / 4.0 * trib / trib.sum()
    nodes[-1] = [0.0, 0.0, mast_length]
    mass[-1] = payload_mass
    parents[-1] = 0
    ez = np.array([0.0, 0.0, 1.0])
    cols = []  # (frequency, family order, mode index, pattern index, shape, rotation)
    for fam, (Wf, Sf, Omf, kind) in enumerate(families):
        for j in range(ne):
            for p, pat in enumerate(_PATTERNS):
                shape = np.zeros((N, 3))
                rot = np.zeros((N, 3))
                for k in range(4):
                    e = _BOOM_DIRS[k]
                    b = ez if kind == "out" else np.cross(ez, e)
                    idx = 1 + k * ne + np.arange(ne)
                    shape[idx] = pat[k] * Wf[1:, j, None] * b[None, :]
                    rot[idx] = pat[k] * Sf[1:, j, None] * np.cross(e, b)[None, :]
                cols.append((Omf[j], fam, j, p, shape, rot))
    cols.sort(key=lambda c: (round(c[0], 9), c[2], c[1], c[3]))
    if not 0 <= n_modes <= len(cols):
        raise ValueError(f"n_modes must be between 0 and {len(cols)}")
    cols = cols[:n_modes]
    modes = np.zeros((N, 3, n_modes))
    rotations = np.zeros((N, 3, n_modes))
    omega = np.zeros(n_modes)
    for c, col in enumerate(cols):
        omega[c] = col[0]
        modes[:, :, c] = col[4]
        rotations[:, :, c] = col[5]
    probes = {"hub": 0, "payload": N - 1}
    for k in range(4):
        probes[f"tip{k + 1}"] = (k + 1) * ne
    return {
        "nodes": nodes,
        "mass": mass,
        "modes": modes,
        "rotations": rotations,
        "omega": omega,
        "area": area,
        "normals": np.tile(ez, (N, 1)),
        "probes": probes,
        "parents": parents,
    }


def to_modal_body(d: dict):
    """Build a ``sailcore.ModalBody`` from one of the dicts above (imports lazily)."""
    from sailcore import ModalBody

    kwargs = {k: d[k] for k in ("rotations", "area", "normals", "probes", "parents") if k in d}
    return ModalBody(d["nodes"], d["mass"], d["modes"], d["omega"], **kwargs)
