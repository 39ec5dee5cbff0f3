"""The paper's four-panel figures (Figs. 4, 5, 7) from Results, with matplotlib (Agg).

matplotlib is optional (``pip install 'sailcore[plot]'``); it is imported only when a figure
is made.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

__all__ = ["require_matplotlib", "attitude_matrix", "hub_displacement", "hub_velocity", "hub_angle", "hub_angular_velocity", "maneuver_figure"]

_AXIS = {"x": 0, "y": 1, "z": 2}


def require_matplotlib():
    """matplotlib.pyplot on the Agg backend; ImportError saying how to install it if missing."""
    try:
        import matplotlib
    except ImportError:
        raise ImportError("plotting needs matplotlib: pip install 'sailcore[plot]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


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


def hub_angle(result, axis: str = "y") -> np.ndarray:
    """Rotation of the body frame from its initial attitude (T,), rad: the component along
    the initial body ``axis`` of the rotation vector 2 atan2(|λ_vec|, λ0) λ_vec/|λ_vec| of
    the relative Euler parameters."""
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
    return angle * unit[:, _AXIS[axis]]


def hub_angular_velocity(result, axis: str = "y") -> np.ndarray:
    """Body-frame angular velocity component about ``axis`` (T,), rad/s."""
    return result.omega[:, _AXIS[axis]]


def maneuver_figure(results: Mapping[str, object], *, kind: str = "translational", probe: str = "tip1",
                    angle_axis: str = "y", title: str | None = None, path=None, dpi: int = 90):
    """The paper's four-panel figure of a maneuver, the runs of ``results`` (label -> Result)
    overlaid: a) hub displacement (or angle), b) hub velocity (or angular velocity),
    c) stretching u_x and d) deflection u_z of ``probe`` (body frame).  Saved to ``path``
    (PNG) when given; returns the matplotlib Figure."""
    if kind not in ("translational", "rotational"):
        raise ValueError(f"invalid kind: expected 'translational' or 'rotational', got {kind!r}")
    plt = require_matplotlib()
    fig, axes = plt.subplots(2, 2, figsize=(9.0, 6.4), sharex=True, constrained_layout=True)
    styles = ["-", "--", "-.", ":"]
    for i, (label, res) in enumerate(results.items()):
        style = {"linestyle": styles[i % len(styles)], "linewidth": 1.3, "label": label}
        if kind == "translational":
            a, b = hub_displacement(res), hub_velocity(res)
        else:
            a, b = np.degrees(hub_angle(res, angle_axis)), np.degrees(hub_angular_velocity(res, angle_axis))
        u = res.probe(probe)
        for ax, y in zip(axes.flat, (a, b, u[:, 0] * 1e3, u[:, 2])):
            ax.plot(res.t, y, **style)
    if kind == "translational":
        ylabels = ("hub displacement (m)", "hub velocity (m/s)")
    else:
        ylabels = (f"hub angle about {angle_axis} (deg)", f"hub angular velocity ω_{angle_axis} (deg/s)")
    ylabels += (f"stretching at {probe}, u_x (mm)", f"deflection at {probe}, u_z (m)")
    for ax, letter, ylabel in zip(axes.flat, "abcd", ylabels):
        ax.set_ylabel(ylabel)
        ax.set_title(f"{letter})", loc="left", fontsize="medium")
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    if len(results) > 1:
        axes[0, 0].legend(fontsize="small")
    if title:
        fig.suptitle(title, fontsize="medium")
    if path is not None:  # atomically, like the results: a failed write leaves an old figure as it was
        from pathlib import Path

        from .io import atomic_write

        fmt = Path(path).suffix.lstrip(".").lower() or None
        with atomic_write(path) as fh:
            fig.savefig(fh, dpi=dpi, format=fmt)
        plt.close(fig)
    return fig
