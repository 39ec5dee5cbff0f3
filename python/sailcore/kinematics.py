"""Kinematics of a run, without matplotlib or SciPy: the attitude matrix of the core, the hub's
motion along the initial sail normal and its rotation from the initial attitude, and the
deformed positions of every node (docs/formulation.md §1 and §8).

The figures (:mod:`sailcore.plotting`), the derived arrays of saved results
(:func:`sailcore.io.derived_arrays`) and the VTK files (:func:`sailcore.io.write_vtk`) read
them from here; :mod:`sailcore.plotting` and :mod:`sailcore.viewers` also export them under
their old names.  (``hub_rotation_vector`` is the rotation vector that
:func:`sailcore.attitude.attitude_error` gives for ``(q, q[0])``, to 4e-16 rad; it is kept in
plain NumPy so that ``import sailcore`` does not load SciPy and saved ``hub_angle`` arrays keep
their bits.)
"""

from __future__ import annotations

import numpy as np

__all__ = ["attitude_matrix", "hub_displacement", "hub_velocity", "hub_rotation_vector", "deformed_positions",
           "elastic_displacements"]


def attitude_matrix(lam: np.ndarray) -> np.ndarray:
    """Rotation matrices A (..., 3, 3), body -> inertial, of Euler parameters (..., 4)
    (λ0, λ1, λ2, λ3), normalised first: the core's own attitude matrix (Eq. 50;
    docs/formulation.md §1)."""
    from ._core import attitude_matrices

    lam = np.asarray(lam, dtype=float)
    return attitude_matrices(lam.reshape(-1, 4)).reshape(lam.shape[:-1] + (3, 3))


def hub_displacement(result) -> np.ndarray:
    """Displacement of the hub O (T,), m, along the initial body z axis (the sail normal)."""
    n0 = attitude_matrix(result.quaternion[0])[:, 2]
    return (result.position - result.position[0]) @ n0


def hub_velocity(result) -> np.ndarray:
    """Velocity of the hub O (T,), m/s, along the initial body z axis."""
    n0 = attitude_matrix(result.quaternion[0])[:, 2]
    return result.velocity @ n0


def hub_rotation_vector(result) -> np.ndarray:
    """Rotation of the body frame from its initial attitude (T, 3), rad: the rotation
    vector 2 atan2(|λ_vec|, λ0) λ_vec/|λ_vec| of the relative Euler parameters λ(0)* ⊗ λ(t),
    in the initial body axes (the shorter way round: angles in [-π, π])."""
    lam = result.quaternion / np.linalg.norm(result.quaternion, axis=1, keepdims=True)
    c = lam[0] * np.array([1.0, -1.0, -1.0, -1.0])  # conjugate of the initial attitude
    rel = np.column_stack([  # c ⊗ λ (Hamilton product, scalar first)
        c[0] * lam[:, 0] - lam[:, 1:] @ c[1:],
        c[0] * lam[:, 1:] + lam[:, :1] * c[1:] + np.cross(c[1:], lam[:, 1:]),
    ])
    rel *= np.where(rel[:, :1] < 0, -1.0, 1.0)
    s = np.linalg.norm(rel[:, 1:], axis=1)
    angle = 2 * np.arctan2(s, rel[:, 0])
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(s[:, None] > 0, rel[:, 1:] / s[:, None], 0.0)
    return angle[:, None] * unit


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
