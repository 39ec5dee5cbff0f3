"""Independent, slow, obviously-correct NumPy/SciPy reference of the reduced flexible-body model.

Test helper only.  Everything is computed from brute-force nodal sums at every evaluation
(no modal integral constants, no closed-form Q vectors of the paper's Eqs. 35-37):

* kinematics of node i (body frame, relative to O):
  rho_i(q) = r_i + Phi_i q - 1/2 h_i(q),  h_i(q)_a = q^T H_i^a q  (a = x, y, z),
  Psi_i(q) = d rho_i / dq = Phi_i - [q^T H_i^a]_a          (3 x n);
  H_i^a is accumulated along the path tree (``foreshortening_H``); H = 0 for the
  conventional formulation.
* generalised velocities v = (V_b, omega, qdot), V_b = A^T Rdot_O; node velocity in body
  components B_i(q) v with B_i = [I, -[rho_i]x, Psi_i]; exact mass matrix
  M(q) = sum_i m_i B_i^T B_i.
* truncated mass matrix Mt(q): write B_i = B_i^(0) + B_i^(1) + B_i^(2) by order in q, so
  M = sum_{a,b} sum_i m_i B_i^(a)T B_i^(b) has terms of order a + b; keep orders <= 2 in
  the rigid-rigid 6x6 block, <= 1 in the rigid-flexible blocks, 0 in the flexible block.
* equations of motion: Lagrange's equations in quasi-velocities of
  L = 1/2 v^T M v - 1/2 q^T K q (M = Mt or the exact M):
      d/dt P + omega x P = F_b
      d/dt Hh + omega x Hh + V_b x P = tau_b
      d/dt p_q - dT/dq + K q = F_q
  with (P, Hh, p_q) = M v, d/dt (M v) = M vdot + Mdot v, Mdot and dT/dq by complex-step
  differentiation of M(q) (exact to rounding for this polynomial M).
* state y = [R_O (3, inertial), Lambda (4), q (n), Rdot_O (3, inertial), omega (3, body),
  qdot (n)];  Rdot_O = A V_b, Lambda_dot = 1/2 L^T omega (Eq. 50),
  Rddot_O = A (dV_b/dt + omega x V_b).

Bodies are given as dicts (``sailcore.examples``) or objects with the same attribute
names (nodes, mass, modes, omega, rotations, area, normals, probes, parents).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

I_SUN = 4.0e26  # W
C_LIGHT = 3.0e8  # m/s
_CS = 1e-30  # complex-step size

FORMULATIONS = ("conventional", "foreshortening")


# --------------------------------------------------------------------------------- bodies
@dataclass
class RefBody:
    nodes: np.ndarray  # (N,3)
    mass: np.ndarray  # (N,)
    modes: np.ndarray  # (N,3,n)
    omega: np.ndarray  # (n,)
    rotations: np.ndarray  # (N,3,n)
    area: np.ndarray  # (N,)
    normals: np.ndarray  # (N,3)
    probes: dict
    parents: np.ndarray  # (N,) int
    H: np.ndarray = field(default=None)  # (N,3,n,n) foreshortening coefficients

    @property
    def N(self):
        return self.nodes.shape[0]

    @property
    def n(self):
        return self.modes.shape[2]

    @property
    def K(self):
        return np.diag(self.omega**2)

    def node_index(self, node):
        if isinstance(node, str):
            return int(self.probes[node])
        return int(node)

    def H_for(self, formulation):
        if formulation == "conventional":
            return np.zeros_like(self.H)
        if formulation == "foreshortening":
            return self.H
        raise ValueError(f"unknown formulation {formulation!r}")


def _get(obj, key, default=None):
    if isinstance(obj, dict):
        return obj.get(key, default)
    return getattr(obj, key, default)


def as_body(obj) -> RefBody:
    """A ``RefBody`` from a dict of arrays or an object with the same attributes."""
    if isinstance(obj, RefBody):
        return obj
    nodes = np.array(_get(obj, "nodes"), dtype=float)
    N = nodes.shape[0]
    mass = np.array(_get(obj, "mass"), dtype=float)
    modes = np.array(_get(obj, "modes"), dtype=float).reshape(N, 3, -1)
    n = modes.shape[2]
    omega = np.array(_get(obj, "omega"), dtype=float).reshape(n)
    rot = _get(obj, "rotations")
    rot = np.zeros((N, 3, n)) if rot is None else np.array(rot, dtype=float).reshape(N, 3, n)
    area = _get(obj, "area")
    area = np.zeros(N) if area is None else np.array(area, dtype=float)
    normals = _get(obj, "normals")
    normals = np.tile([0.0, 0.0, 1.0], (N, 1)) if normals is None else np.array(normals, float)
    probes = dict(_get(obj, "probes") or {})
    parents = _get(obj, "parents")
    if parents is None:
        parents = default_parents(nodes, probes)
    parents = np.array(parents, dtype=int)
    body = RefBody(nodes, mass, modes, omega, rot, area, normals, probes, parents)
    body.H = foreshortening_H(nodes, modes, parents)
    return body


def default_parents(nodes, probes=None):
    """Default path tree: root = probe "hub" if present, else the node nearest O; each other
    node's parent is the nearest node strictly closer to the root (distance to the root);
    nodes at the root's position are roots (-1).  Ties: the lowest index."""
    nodes = np.asarray(nodes, float)
    probes = probes or {}
    if "hub" in probes:
        root = int(probes["hub"])
    else:
        root = int(np.argmin(np.linalg.norm(nodes, axis=1)))
    dr = np.linalg.norm(nodes - nodes[root], axis=1)
    parents = np.full(nodes.shape[0], -1, dtype=int)
    for i in range(nodes.shape[0]):
        if dr[i] == 0.0:
            continue
        cand = np.flatnonzero(dr < dr[i])
        dist = np.linalg.norm(nodes[cand] - nodes[i], axis=1)
        parents[i] = cand[np.argmin(dist)]  # argmin: first (lowest index) of ties
    return parents


def foreshortening_H(nodes, modes, parents):
    """H (N,3,n,n): H_i^a = H_parent^a + e_a L g^T g per segment p -> i,
    d = r_i - r_p, L = |d|, e = d/L, g = (I - e e^T)(Phi_i - Phi_p)/L; roots 0."""
    nodes = np.asarray(nodes, float)
    modes = np.asarray(modes, float)
    N, _, n = modes.shape
    H = np.zeros((N, 3, n, n))
    done = np.zeros(N, dtype=bool)

    def visit(i, stack=()):
        if done[i]:
            return
        if i in stack:
            raise ValueError("parents contain a cycle")
        p = int(parents[i])
        if p >= 0:
            visit(p, stack + (i,))
            d = nodes[i] - nodes[p]
            L = np.linalg.norm(d)
            H[i] = H[p]
            if L > 0:
                e = d / L
                g = (np.eye(3) - np.outer(e, e)) @ (modes[i] - modes[p]) / L
                H[i] = H[p] + e[:, None, None] * L * (g.T @ g)[None, :, :]
        done[i] = True

    for i in range(N):
        visit(i)
    return H


# ----------------------------------------------------------------------------- kinematics
def skew(v):
    """[v]x for v (...,3) -> (...,3,3)."""
    v = np.asarray(v)
    z = np.zeros_like(v[..., 0])
    return np.stack([
        np.stack([z, -v[..., 2], v[..., 1]], -1),
        np.stack([v[..., 2], z, -v[..., 0]], -1),
        np.stack([-v[..., 1], v[..., 0], z], -1),
    ], -2)


def rotation_matrix(lam):
    """Body -> inertial A from Euler parameters (l0, l1, l2, l3), scalar first."""
    l0, l = lam[0], np.asarray(lam[1:4])
    return (l0 * l0 - l @ l) * np.eye(3) + 2.0 * np.outer(l, l) + 2.0 * l0 * skew(l)


def L_matrix(lam):
    """L of the paper's Eq. 50 (3 x 4): Lambda_dot = 1/2 L^T omega."""
    l0, l1, l2, l3 = lam
    return np.array([[-l1, l0, l3, -l2], [-l2, -l3, l0, l1], [-l3, l2, -l1, l0]])


def rodrigues(theta):
    """Rotation matrix of the rotation vector theta (3,)."""
    th = np.linalg.norm(theta)
    W = skew(theta)
    if th < 1e-8:
        return np.eye(3) + W + 0.5 * W @ W
    return np.eye(3) + np.sin(th) / th * W + (1 - np.cos(th)) / th**2 * W @ W


def h_of(H, q):
    """h_i(q)_a = q^T H_i^a q, (N,3)."""
    return np.einsum("k,iakl,l->ia", q, H, q)


def displacement(body, q, formulation="foreshortening"):
    """u_i(q) = Phi_i q - 1/2 h_i(q) for all nodes, (N,3) body frame."""
    body = as_body(body)
    H = body.H_for(formulation)
    return body.modes @ q - 0.5 * h_of(H, q)


def rho_psi(body, q, formulation="foreshortening"):
    """Exact rho_i (N,3) and Psi_i = d rho_i/dq (N,3,n)."""
    body = as_body(body)
    H = body.H_for(formulation)
    rho = body.nodes + body.modes @ q - 0.5 * h_of(H, q)
    psi = body.modes - np.einsum("iakl,l->iak", H, q)
    return rho, psi


def _B_parts(body, q, H):
    """B_i split by order in q: B0, B1, B2 (each (N,3,6+n)); works for complex q."""
    N, n = body.N, body.n
    D = 6 + n
    dt = np.result_type(q, float)
    B0 = np.zeros((N, 3, D), dt)
    B1 = np.zeros((N, 3, D), dt)
    B2 = np.zeros((N, 3, D), dt)
    B0[:, :, 0:3] = np.eye(3)
    B0[:, :, 3:6] = -skew(body.nodes)
    B0[:, :, 6:] = body.modes
    Hq = H @ q  # (N,3,n): [H_i^a q]
    B1[:, :, 3:6] = -skew(body.modes @ q)
    B1[:, :, 6:] = -Hq
    B2[:, :, 3:6] = -skew(-0.5 * (Hq @ q))
    return B0, B1, B2


def _order_mask(n, order):
    """Which entries of M keep a term of total order ``order`` in the truncated model."""
    D = 6 + n
    mask = np.zeros((D, D), bool)
    if order <= 2:
        mask[:6, :6] = True
    if order <= 1:
        mask[:6, 6:] = True
        mask[6:, :6] = True
    if order <= 0:
        mask[6:, 6:] = True
    return mask


def mass_matrix(body, q, truncated=True, formulation="foreshortening"):
    """Mt(q) (truncated=True) or the exact M(q), (6+n)x(6+n), for v = (V_b, omega, qdot).
    ``q`` may be complex (complex-step differentiation)."""
    body = as_body(body)
    q = np.asarray(q)
    H = body.H_for(formulation)
    B = _B_parts(body, q, H)
    m = body.mass
    D = 6 + body.n
    M = np.zeros((D, D), np.result_type(q, float))
    flat = [Ba.reshape(-1, D) for Ba in B]
    mw = np.repeat(m, 3)[:, None]
    for a in range(3):
        for b in range(3):
            Mab = (mw * flat[a]).T @ flat[b]  # sum_i m_i B_i^(a)T B_i^(b)
            if truncated:
                Mab = np.where(_order_mask(body.n, a + b), Mab, 0.0)
            M = M + Mab
    return M


def dM_dq(body, q, truncated=True, formulation="foreshortening"):
    """dM/dq_k (n, D, D) by complex step."""
    body = as_body(body)
    q = np.asarray(q, float)
    out = np.zeros((body.n, 6 + body.n, 6 + body.n))
    for k in range(body.n):
        dq = np.zeros(body.n, complex)
        dq[k] = 1j * _CS
        out[k] = mass_matrix(body, q + dq, truncated, formulation).imag / _CS
    return out


def node_B(body, q, formulation="foreshortening"):
    """Exact B_i(q) (N,3,6+n): body-frame velocity of node i = B_i v."""
    body = as_body(body)
    return sum(_B_parts(body, np.asarray(q), body.H_for(formulation)))


# ---------------------------------------------------------------------------------- loads
@dataclass
class SolarPressure:
    """f_i = p_eff A_i n_i (body frame); p_eff = pressure, or with ``varying`` the Eq. 54-55
    value 2 I_s/(4 pi c |R_O|^2) (n_z . R_O/|R_O|), n_z = A e_z (``pressure`` unused)."""
    pressure: float = 9.12e-6
    varying: bool = False

    def nodal_forces(self, body, t, R, lam, q, formulation):
        if self.varying:
            r = np.linalg.norm(R)
            nz = rotation_matrix(lam)[:, 2]
            p = 2.0 * I_SUN / (4.0 * np.pi * C_LIGHT * r * r) * (nz @ R / r)
        else:
            p = self.pressure
        return p * body.area[:, None] * body.normals


@dataclass
class PointForce:
    """Body-frame force ``force`` (N) at ``node`` (index or probe name); with ``follower`` it
    is rotated by R(Theta_node q) (Rodrigues)."""
    node: object
    force: tuple
    follower: bool = False

    def nodal_forces(self, body, t, R, lam, q, formulation):
        i = body.node_index(self.node)
        f = np.asarray(self.force, float)
        if self.follower:
            f = rodrigues(body.rotations[i] @ q) @ f
        out = np.zeros((body.N, 3))
        out[i] = f
        return out


def generalized_forces(body, t, R, lam, q, loads, formulation):
    """(F_b, tau_b, F_q) stacked (6+n,) from the nodal forces of ``loads``."""
    f = np.zeros((body.N, 3))
    for load in loads:
        f = f + load.nodal_forces(body, t, R, lam, q, formulation)
    rho, psi = rho_psi(body, q, formulation)
    return np.concatenate([f.sum(0), np.cross(rho, f).sum(0), np.einsum("iak,ia->k", psi, f)])


# -------------------------------------------------------------------------------- dynamics
def split(body, y):
    n = as_body(body).n
    R = y[0:3]
    lam = y[3:7]
    q = y[7:7 + n]
    Rd = y[7 + n:10 + n]
    w = y[10 + n:13 + n]
    qd = y[13 + n:13 + 2 * n]
    return R, lam, q, Rd, w, qd


def state(body, position=(0, 0, 0), quaternion=(1, 0, 0, 0), q=None, velocity=(0, 0, 0),
          omega=(0, 0, 0), qdot=None):
    """Assemble y from its parts (defaults: at rest, identity, undeformed)."""
    n = as_body(body).n
    q = np.zeros(n) if q is None else q
    qdot = np.zeros(n) if qdot is None else qdot
    return np.concatenate([position, quaternion, q, velocity, omega, qdot]).astype(float)


def quasi_velocities(body, y):
    R, lam, q, Rd, w, qd = split(body, y)
    return np.concatenate([rotation_matrix(lam).T @ Rd, w, qd])


def rhs(t, y, body, formulation="foreshortening", loads=(), truncated=True,
        prescribed_omega=None, prescribed_omega_dot=None):
    """dy/dt for the state y.  With ``prescribed_omega`` (callable t -> (3,)) the frame
    rotates as prescribed about the fixed point O (V_b = 0) and only q responds."""
    body = as_body(body)
    n = body.n
    R, lam, q, Rd, w, qd = split(body, y)
    A = rotation_matrix(lam)
    if prescribed_omega is not None:
        w = np.asarray(prescribed_omega(t), float)
        wdot = _omega_dot(prescribed_omega, prescribed_omega_dot, t)
        Vb = np.zeros(3)
    else:
        Vb = A.T @ Rd
    v = np.concatenate([Vb, w, qd])
    M = mass_matrix(body, q, truncated, formulation)
    dM = dM_dq(body, q, truncated, formulation)
    Mdot = np.einsum("krs,k->rs", dM, qd)
    dTdq = 0.5 * np.einsum("r,krs,s->k", v, dM, v)
    mom = M @ v
    P, Hh = mom[0:3], mom[3:6]
    rhs_vec = generalized_forces(body, t, R, lam, q, loads, formulation) - Mdot @ v
    rhs_vec[0:3] -= np.cross(w, P)
    rhs_vec[3:6] -= np.cross(w, Hh) + np.cross(Vb, P)
    rhs_vec[6:] += dTdq - body.K @ q
    if prescribed_omega is not None:
        rigid_dot = np.concatenate([np.zeros(3), wdot])
        qdd = np.linalg.solve(M[6:, 6:], rhs_vec[6:] - M[6:, :6] @ rigid_dot)
        vdot = np.concatenate([rigid_dot, qdd])
        Rdd = np.zeros(3)
        Rdot = np.zeros(3)
    else:
        vdot = np.linalg.solve(M, rhs_vec)
        Rdd = A @ (vdot[0:3] + np.cross(w, Vb))
        Rdot = Rd
    lamdot = 0.5 * L_matrix(lam).T @ w
    return np.concatenate([Rdot, lamdot, qd, Rdd, vdot[3:6], vdot[6:]])


def _omega_dot(f, fdot, t):
    if fdot is not None:
        return np.asarray(fdot(t), float)
    h = 1e-4 * max(1.0, abs(t))
    # 4th-order central difference
    return (-np.asarray(f(t + 2 * h)) + 8 * np.asarray(f(t + h)) - 8 * np.asarray(f(t - h))
            + np.asarray(f(t - 2 * h))) / (12 * h)


def energy(body, y, formulation="foreshortening", truncated=True):
    """E = 1/2 v^T M v + 1/2 q^T K q."""
    body = as_body(body)
    v = quasi_velocities(body, y)
    q = split(body, y)[2]
    return 0.5 * v @ mass_matrix(body, q, truncated, formulation) @ v + 0.5 * q @ body.K @ q


def momenta(body, y, formulation="foreshortening", truncated=True):
    """(p, h): inertial linear momentum A P and angular momentum R_O x p + A Hh."""
    body = as_body(body)
    R, lam, q, Rd, w, qd = split(body, y)
    A = rotation_matrix(lam)
    mom = mass_matrix(body, q, truncated, formulation) @ quasi_velocities(body, y)
    p = A @ mom[0:3]
    return p, np.cross(R, p) + A @ mom[3:6]


def center_of_mass(body, y, formulation="foreshortening"):
    """Inertial centre of mass R_O + A sum m rho / m (exact kinematics)."""
    body = as_body(body)
    R, lam, q = split(body, y)[:3]
    rho, _ = rho_psi(body, q, formulation)
    return R + rotation_matrix(lam) @ (body.mass @ rho) / body.mass.sum()


# ------------------------------------------------------------------------------ simulate
class RefResult:
    def __init__(self, body, sol, formulation, truncated, prescribed_omega):
        self.body = body
        self.formulation = formulation
        self.truncated = truncated
        self.sol = sol
        self.t = sol.t
        self.y = sol.y.T
        n = body.n
        self.position = self.y[:, 0:3]
        self.quaternion = self.y[:, 3:7]
        self.q = self.y[:, 7:7 + n]
        self.velocity = self.y[:, 7 + n:10 + n]
        self.omega = self.y[:, 10 + n:13 + n].copy()
        if prescribed_omega is not None:
            self.omega = np.array([prescribed_omega(t) for t in self.t], float)
            self.y[:, 10 + n:13 + n] = self.omega
        self.qdot = self.y[:, 13 + n:]
        self.nfev = sol.nfev

    @property
    def energy(self):
        return np.array([energy(self.body, y, self.formulation, self.truncated) for y in self.y])

    def _momenta(self):
        pm = [momenta(self.body, y, self.formulation, self.truncated) for y in self.y]
        return np.array([a for a, _ in pm]), np.array([b for _, b in pm])

    @property
    def linear_momentum(self):
        return self._momenta()[0]

    @property
    def angular_momentum(self):
        return self._momenta()[1]

    def probe(self, name):
        i = self.body.node_index(name)
        return np.array([displacement(self.body, q, self.formulation)[i] for q in self.q])


def simulate(body, y0, t_end, t_eval=None, formulation="foreshortening", loads=(),
             rtol=1e-6, atol=1e-9, method="RK45", truncated=True, prescribed_omega=None,
             prescribed_omega_dot=None, max_step=np.inf):
    """Integrate from t = 0 to ``t_end`` with scipy ``solve_ivp`` (RK45, or DOP853 for tight
    references).  Returns a ``RefResult`` (t, position, velocity, quaternion, omega, q,
    qdot, energy, linear_momentum, angular_momentum, probe(name))."""
    body = as_body(body)
    y0 = np.array(y0, float)
    if prescribed_omega is not None:
        n = body.n
        y0[10 + n:13 + n] = prescribed_omega(0.0)
        y0[7 + n:10 + n] = 0.0
    sol = solve_ivp(rhs, (0.0, t_end), y0, method=method, t_eval=t_eval, rtol=rtol,
                    atol=atol, max_step=max_step,
                    args=(body, formulation, tuple(loads), truncated, prescribed_omega,
                          prescribed_omega_dot))
    if not sol.success:
        raise RuntimeError(sol.message)
    return RefResult(body, sol, formulation, truncated, prescribed_omega)
