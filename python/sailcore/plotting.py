"""Figures with matplotlib (Agg), and the quantities they plot (docs/viewers.md).

- :func:`maneuver_figure`: the paper's four-panel figures (Figs. 4, 5, 7) of Results, any
  probes, with optional panels of the hub's deviation from F t²/2m (translational) and of
  the difference of two runs (e.g. "revised" − "original" stiffness);
- :func:`mode_shape_figure` / :func:`mode_shape_figures`: a mode in 3-D, the film coloured
  by its deflection along the normal (one PNG per mode);
- the plotted quantities, without matplotlib: :func:`hub_displacement`,
  :func:`hub_velocity`, :func:`hub_rotation_vector`, :func:`hub_angle`,
  :func:`hub_angular_velocity`, :func:`hub_deviation`, :func:`rigid_acceleration`,
  :func:`attitude_matrix`.

matplotlib is optional (``pip install 'sailcore[plot]'``); it is imported only when a figure
is made, and figures are written atomically.
"""

from __future__ import annotations

import functools
from typing import Mapping

import numpy as np

from .io import atomic_write
from .kinematics import attitude_matrix, hub_displacement, hub_rotation_vector, hub_velocity
from .loads import rigid_acceleration
from .viewers import mode_display_scale

__all__ = ["require_matplotlib", "attitude_matrix", "hub_displacement", "hub_velocity", "hub_rotation_vector",
           "hub_angle", "hub_angular_velocity", "hub_deviation", "rigid_acceleration", "maneuver_figure",
           "mode_shape_figure", "mode_shape_figures"]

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


def hub_angle(result, axis: str = "y") -> np.ndarray:
    """Rotation of the body frame from its initial attitude (T,), rad: the component along
    the initial body ``axis`` of :func:`hub_rotation_vector`."""
    return hub_rotation_vector(result)[:, _axis(axis)]


def _axis(axis: str) -> int:
    try:
        return _AXIS[axis]
    except (KeyError, TypeError):
        raise ValueError(f"invalid axis: expected 'x', 'y' or 'z', got {axis!r}") from None


def hub_angular_velocity(result, axis: str = "y") -> np.ndarray:
    """Body-frame angular velocity component about ``axis`` (T,), rad/s."""
    return result.omega[:, _axis(axis)]


def mode_shape_figure(body, k: int, *, mode_scale: float | None = None, path=None, dpi: int = 100,
                      elev: float = 28.0, azim: float = -60.0):
    """Mode ``k`` (0-based) of ``body`` in 3-D: the undeformed mesh in light grey, the
    deformed one (exaggerated so that the largest nodal displacement is ``mode_scale`` m,
    default 10 % of the body size: :func:`sailcore.viewers.mode_display_scale`) with its
    film coloured by the mode's deflection along the nodal normal, Φ_k · n in m kg^-0.5 per
    unit modal coordinate (by |Φ_k| when the mode moves mostly in plane), beams in black,
    cables in grey; a body without connectivity is drawn as coloured points.  Saved to
    ``path`` (PNG, ``dpi``) when given; returns the matplotlib Figure."""
    plt = require_matplotlib()
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k < body.n_modes:
        raise ValueError(f"invalid mode: expected an index from 0 to {body.n_modes - 1}, got {k!r}")
    nodes = np.asarray(body.nodes)
    phi = np.asarray(body.modes)[:, :, k]
    normal_part = np.einsum("ij,ij->i", phi, np.asarray(body.normals))
    mostly_normal = np.sum(normal_part ** 2) >= 0.5 * np.sum(phi ** 2)
    value = normal_part if mostly_normal else np.linalg.norm(phi, axis=1)
    scale = mode_display_scale(body, k, mode_scale)
    x = nodes + scale * phi
    vmax = float(np.max(np.abs(value))) or 1.0
    norm = plt.Normalize(-vmax if mostly_normal else 0.0, vmax)
    cmap = plt.get_cmap("coolwarm" if mostly_normal else "viridis")
    conn = body.connectivity or {}
    film = np.asarray(conn.get("film", np.zeros((0, 3), dtype=int)))
    fig = plt.figure(figsize=(7.6, 5.4), constrained_layout=True)
    ax = fig.add_subplot(projection="3d")
    if len(film):
        ax.add_collection3d(Poly3DCollection(nodes[film], facecolors=(0.85, 0.85, 0.85, 0.25), edgecolors="none"))
        surface = Poly3DCollection(x[film], facecolors=cmap(norm(value[film].mean(axis=1))),
                                   edgecolors=(0, 0, 0, 0.15), linewidths=0.2)
        ax.add_collection3d(surface)
    for kind, color, width in (("beams", "black", 1.6), ("cables", "0.45", 0.8)):
        lines = np.asarray(conn.get(kind, np.zeros((0, 2), dtype=int)))
        if len(lines):
            ax.add_collection3d(Line3DCollection(nodes[lines], colors=[(0.6, 0.6, 0.6, 0.5)], linewidths=0.6))
            ax.add_collection3d(Line3DCollection(x[lines], colors=color, linewidths=width))
    if not len(film):
        ax.scatter(*x.T, c=value, cmap=cmap, norm=norm, s=12, depthshade=False)
    lo, hi = np.minimum(nodes.min(0), x.min(0)), np.maximum(nodes.max(0), x.max(0))
    span = hi - lo
    size = max(float(span.max()), 1e-12)
    centre = (lo + hi) / 2
    half = np.maximum(span, 0.3 * size) / 2  # flat bodies keep some height
    for set_lim, c, h in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, half):
        set_lim(c - h, c + h)
    ax.set_box_aspect(tuple(2 * half), zoom=1.15)
    from matplotlib.ticker import MaxNLocator

    for axis, n in ((ax.xaxis, 5), (ax.yaxis, 5), (ax.zaxis, 3)):
        axis.set_major_locator(MaxNLocator(n))
    ax.view_init(elev=elev, azim=azim)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    mappable = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    label = "deflection along the normal, Φ·n" if mostly_normal else "displacement |Φ|"
    fig.colorbar(mappable, ax=ax, shrink=0.6, pad=0.1, label=f"{label} (m kg$^{{-1/2}}$)")
    f_hz = float(body.frequencies_hz[k])
    ax.set_title(f"mode {k + 1}: {f_hz:.6g} Hz (period {1 / f_hz:.4g} s)\n"
                 f"displacements drawn ×{scale:.3g} (largest {scale * np.max(np.linalg.norm(phi, axis=1)):.3g} m)",
                 fontsize="medium")
    if path is not None:
        _save(fig, path, dpi)
    return fig


#: A difference below this fraction of the compared quantity is round-off, drawn as zero.
ROUNDOFF = 1e-12


def _difference_panel(ylabel: str, t, pairs) -> tuple:
    """A difference panel ``(ylabel, [(t, b - a, None, probe)])``; differences at round-off
    level (below :data:`ROUNDOFF` of |a|, |b|) are drawn as zero and said so, not plotted as
    a curve of noise (two formulations that agree exactly, as on the in-plane-free boom
    cross)."""
    lines, noise = [], []
    for b, a, j in pairs:
        d = np.asarray(b) - np.asarray(a)
        scale = max(float(np.max(np.abs(a), initial=0.0)), float(np.max(np.abs(b), initial=0.0)))
        peak = float(np.max(np.abs(d), initial=0.0))
        if peak <= ROUNDOFF * scale:
            noise.append(peak)
            d = np.zeros_like(d)
        lines.append((t, d, None, j))
    if noise and len(noise) == len(pairs):
        ylabel += f"\n(equal to round-off: |Δ| ≤ {max(noise):.1e})"
    return ylabel, lines


def mode_shape_figures(body, directory, *, modes=None, mode_scale: float | None = None, dpi: int = 100,
                       prefix: str = "mode") -> list:
    """One PNG per mode of ``body`` (all, or the 0-based indices ``modes``), drawn by
    :func:`mode_shape_figure`, written to ``directory`` as ``<prefix>_<k>.png`` (k from 1; the folder is created
    if missing, its parent must exist); returns the paths."""
    from pathlib import Path

    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise NotADirectoryError(f"{directory}: cannot write the mode figures: not a folder")
    if not directory.parent.is_dir():
        raise FileNotFoundError(f"{directory}: cannot write the mode figures: no such folder {str(directory.parent)!r}")
    directory.mkdir(exist_ok=True)  # as write_vtk: the folder is created, its parent must exist
    plt = require_matplotlib()
    indices = range(body.n_modes) if modes is None else list(modes)
    width = len(str(body.n_modes))
    paths = []
    for k in indices:
        path = directory / f"{prefix}_{int(k) + 1:0{width}d}.png"
        fig = mode_shape_figure(body, k, mode_scale=mode_scale, path=path, dpi=dpi)
        plt.close(fig)
        paths.append(path)
    return paths


def _save(fig, path, dpi: int) -> None:
    """Write ``fig`` to ``path`` atomically (its format from the suffix) and close it."""
    from pathlib import Path

    plt = require_matplotlib()
    fmt = Path(path).suffix.lstrip(".").lower() or None
    with atomic_write(path) as fh:
        fig.savefig(fh, dpi=dpi, format=fmt)
    plt.close(fig)


def hub_deviation(result, acceleration: float) -> np.ndarray:
    """Hub displacement minus the rigid parabola, x_O(t) − a t²/2 (T,), m, along the initial
    sail normal, for a rigid acceleration ``acceleration`` = F/m (m/s²) of the constant
    load F on the total mass m: the elastic lag of the hub behind the rigid motion (the
    centre of mass follows the parabola; the hub trails by the sail's deflection)."""
    t = result.t - result.t[0]
    return hub_displacement(result) - 0.5 * float(acceleration) * t ** 2


_STYLES = ["-", "--", "-.", ":"]
#: Line styles by probe when a figure shows several (solid, dashes, dots, dash-dots, long dashes).
_PROBE_STYLES = ["-", (0, (6, 3)), (0, (1, 2)), (0, (6, 2, 1, 2)), (0, (10, 4))]


def maneuver_figure(results: Mapping[str, object], *, kind: str = "translational", probe="tip1",
                    angle_axis: str = "y", title: str | None = None, path=None, dpi: int = 90,
                    difference: tuple | None = None, rigid_acceleration: float | None = None):
    """The paper's four-panel figure of a maneuver, the runs of ``results`` (label -> Result)
    overlaid (one line style per run): a) hub displacement (m) or angle (deg) about
    ``angle_axis``, b) hub velocity (m/s) or angular velocity (deg/s), c) stretching u_x
    (mm) and d) deflection u_z (m) of ``probe`` (body frame) -- a probe name or a list of
    them (one colour per probe).  Extra panels below, when asked for:

    - ``rigid_acceleration`` = F/m (m/s², :func:`rigid_acceleration`), translational only:
      e) the hub's deviation from F t²/2m (mm, :func:`hub_deviation`), where the elastic
      lag lives;
    - ``difference=(a, b)``, two labels of ``results`` sampled at the same times: the
      difference b − a of the hub quantity of a) (rotational) and of the deflection d),
      which is too small to see between the overlaid curves.

    Saved to ``path`` (PNG, PDF or SVG; ``dpi`` for PNG) when given; returns the matplotlib
    Figure."""
    probes, difference = _check_figure_arguments(results, kind, probe, difference, rigid_acceleration)
    plt = require_matplotlib()
    _axis(angle_axis)
    extras = _extra_panels(results, kind, angle_axis, probes, difference, rigid_acceleration)
    rows = 2 + (len(extras) + 1) // 2
    fig, axes = plt.subplots(rows, 2, figsize=(9.0, 3.2 * rows), sharex=True, constrained_layout=True)
    many = len(probes) > 1
    style = functools.partial(_line_style, many=many, colors=plt.rcParams["axes.prop_cycle"].by_key()["color"])
    for i, res in enumerate(results.values()):
        a, b = _hub_series(res, kind, angle_axis)
        axes[0, 0].plot(res.t, a, **style(i, None))
        axes[0, 1].plot(res.t, b, **style(i, None))
        for j, p in enumerate(probes):
            u = res.probe(p)
            axes[1, 0].plot(res.t, u[:, 0] * 1e3, **style(i, j))
            axes[1, 1].plot(res.t, u[:, 2], **style(i, j))
    where = probes[0] if not many else "probes"
    if kind == "translational":
        ylabels = ["hub displacement (m)", "hub velocity (m/s)"]
    else:
        ylabels = [f"hub angle about {angle_axis} (deg)", f"hub angular velocity ω_{angle_axis} (deg/s)"]
    ylabels += [f"stretching at {where}, u_x (mm)", f"deflection at {where}, u_z (m)"]
    for n, (ylabel, lines) in enumerate(extras):
        ax = axes.flat[4 + n]
        for t, y, run, j in lines:
            ax.plot(t, y, **style(run, j))
        ylabels.append(ylabel)
    _label_panels(axes, ylabels, len(extras))
    _legend(axes[0, 0], list(results), probes, style)
    if title:
        fig.suptitle(title, fontsize="medium")
    if path is not None:  # atomically, like the results: a failed write leaves an old figure as it was
        _save(fig, path, dpi)
    return fig


def _check_figure_arguments(results, kind, probe, difference, rigid_acceleration) -> tuple[list, tuple | None]:
    """The probes (a list) and the ``difference`` pair of :func:`maneuver_figure`, checked;
    ``ValueError`` naming the argument otherwise."""
    if kind not in ("translational", "rotational"):
        raise ValueError(f"invalid kind: expected 'translational' or 'rotational', got {kind!r}")
    probes = [probe] if isinstance(probe, str) else list(probe)
    if not probes:
        raise ValueError("invalid probe: expected a probe name or a non-empty list of them")
    if difference is not None:
        difference = tuple(difference)
        missing = [d for d in difference if d not in results]
        if len(difference) != 2 or missing:
            raise ValueError(f"invalid difference: expected two of {list(results)}, got {difference!r}")
        ta, tb = results[difference[0]].t, results[difference[1]].t
        if ta.shape != tb.shape or not np.allclose(ta, tb, rtol=0, atol=1e-9 * max(1.0, float(np.max(np.abs(ta))))):
            raise ValueError(f"invalid difference: {difference[0]!r} and {difference[1]!r} are not sampled "
                             "at the same times")
    if rigid_acceleration is not None and kind != "translational":
        raise ValueError("invalid rigid_acceleration: only for the translational figure")
    return probes, difference


def _hub_series(res, kind: str, angle_axis: str) -> tuple[np.ndarray, np.ndarray]:
    """The hub quantities of panels a) and b): displacement and velocity (translational), or
    angle and angular velocity about ``angle_axis`` in degrees (rotational)."""
    if kind == "translational":
        return hub_displacement(res), hub_velocity(res)
    return np.degrees(hub_angle(res, angle_axis)), np.degrees(hub_angular_velocity(res, angle_axis))


def _extra_panels(results, kind, angle_axis, probes, difference, rigid_acceleration) -> list:
    """The panels below the four of the paper: ``(y label, [(t, y, run index or None, probe
    index or None)])`` for the rigid deviation and the differences asked for."""
    extras = []
    if rigid_acceleration is not None:
        extras.append((f"hub displacement − F t²/2m (mm)\n(F/m = {rigid_acceleration:.4g} m/s²)",
                       [(r.t, 1e3 * hub_deviation(r, rigid_acceleration), i, None)
                        for i, r in enumerate(results.values())]))
    if difference is not None:
        a, b = (results[d] for d in difference)
        short = f"{_short_label(difference[1])} − {_short_label(difference[0])}"
        if kind == "rotational":
            extras.append(_difference_panel(f"hub angle difference (deg)\n{short}", a.t,
                                            [(_hub_series(b, kind, angle_axis)[0], _hub_series(a, kind, angle_axis)[0], None)]))
        extras.append(_difference_panel(f"deflection difference u_z (m)\n{short}", a.t,
                                        [(b.probe(p)[:, 2], a.probe(p)[:, 2], j) for j, p in enumerate(probes)]))
    return extras


def _line_style(run, j, *, many: bool, colors: list) -> dict:
    """One probe: line style and colour by run, the difference curves (run None) solid
    black.  Several probes: colour by run (black for differences), line style by probe,
    so that probes moving alike (tip2 and tip4) stay visible as interleaved dashes."""
    color = "k" if run is None else colors[run % len(colors)]
    if many:
        return {"linestyle": "-" if j is None else _PROBE_STYLES[j % len(_PROBE_STYLES)], "linewidth": 1.3,
                "color": color}
    return {"linestyle": "-" if run is None else _STYLES[run % len(_STYLES)], "linewidth": 1.3, "color": color}


def _label_panels(axes, ylabels: list, n_extras: int) -> None:
    """Y labels, the panel letters a), b), ... and grids; the unused last panel hidden and
    the time axis labelled under the lowest panel of each column."""
    for n, (ax, ylabel) in enumerate(zip(axes.flat, ylabels)):
        ax.set_ylabel(ylabel)
        ax.set_title(f"{'abcdefgh'[n]})", loc="left", fontsize="medium")
        ax.grid(True, alpha=0.3)
    for ax in list(axes.flat)[4 + n_extras:]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    if n_extras % 2:
        axes[-2, 1].xaxis.set_tick_params(labelbottom=True)
        axes[-2, 1].set_xlabel("time (s)")


def _legend(ax, labels: list, probes: list, style) -> None:
    """The runs' legend (several runs or probes) and the probes' line styles (several probes)."""
    from matplotlib.lines import Line2D

    many = len(probes) > 1
    handles = []
    if len(labels) > 1 or many:
        handles += [Line2D([], [], **dict(style(i, None), linestyle="-" if many else style(i, None)["linestyle"]),
                           label=label) for i, label in enumerate(labels)]
    if many:
        handles += [Line2D([], [], color="0.4", linewidth=1.3, linestyle=_PROBE_STYLES[j % len(_PROBE_STYLES)], label=p)
                    for j, p in enumerate(probes)]
    if handles:
        ax.legend(handles=handles, fontsize="small")


def _short_label(label: str) -> str:
    """"foreshortening, revised (...)" -> "revised": the part that tells two runs apart."""
    head = label.split(" (")[0]
    return head.rsplit(", ", 1)[-1]
