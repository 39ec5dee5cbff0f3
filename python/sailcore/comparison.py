"""The full FE model against the reduced model: error figures and the comparison figure.

``errors(full, reduced, ...)`` measures one reduced run against the full nonlinear FE run
(``SquareSail.transient``) on the paper's outputs: tip deflection u_z and stretching u_x of a
probe (body frame), the hub angle (or, for a translational maneuver, the hub displacement),
and the phase of the first mode in the tip deflection.  ``comparison_figure(results)``
draws the paper's four panels with the full model as the reference and, under each panel, the
reduced runs' difference from it.  The reduced and full runs must share their sample times.
docs/validation.md ("Full FE model against the reduced model") uses these.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from .plotting import hub_angle, hub_displacement, require_matplotlib

__all__ = ["errors", "first_mode_phase", "comparison_figure", "FULL"]

#: The label of the full FE model's run in a scenario's results.
FULL = "full"


def first_mode_phase(t: np.ndarray, w: np.ndarray, frequency_hz: float) -> float:
    """Phase (deg) of the component at ``frequency_hz`` of the signal ``w(t)`` after its
    mean is removed: arg Σ (w − w̄) e^{−2πi f t} Δt (the first mode's phase when f = f1)."""
    t = np.asarray(t, dtype=float)
    w = np.asarray(w, dtype=float) - np.mean(w)
    integrand = w * np.exp(-2j * np.pi * frequency_hz * t)
    c = np.sum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(t))  # trapezoid rule
    return float(np.degrees(np.angle(c)))


def _same_times(full, reduced) -> None:
    if len(full.t) != len(reduced.t) or not np.allclose(full.t, reduced.t, rtol=0, atol=1e-9 * max(1.0, full.t[-1])):
        raise ValueError("invalid runs: the full and reduced runs must share their sample times (t_eval)")


def errors(full, reduced, *, probe: str = "tip1", kind: str = "rotational", angle_axis: str = "y",
           frequency_hz: float | None = None) -> dict:
    """Peak and RMS error of ``reduced`` against ``full`` (both Results on the same times):
    ``deflection_peak``/``deflection_rms`` (m, u_z of ``probe``) and ``deflection_rel``
    (peak error over the full run's peak |u_z|), the same for ``stretching`` (u_x, m),
    ``angle_peak``/``angle_rms`` (deg, rotation about ``angle_axis``; for ``kind`` =
    "translational" ``displacement_peak``/``displacement_rms``, m, of the hub along the
    normal), and with ``frequency_hz`` the first-mode phase difference ``phase_deg``
    (reduced − full, wrapped to (−180, 180])."""
    _same_times(full, reduced)
    out = {}
    uf, ur = full.probe(probe), reduced.probe(probe)
    for name, k in (("deflection", 2), ("stretching", 0)):
        d = ur[:, k] - uf[:, k]
        peak = float(np.max(np.abs(uf[:, k])))
        out[f"{name}_peak"] = float(np.max(np.abs(d)))
        out[f"{name}_rms"] = float(np.sqrt(np.mean(d * d)))
        out[f"{name}_rel"] = out[f"{name}_peak"] / peak if peak > 0 else float("nan")
        out[f"{name}_full_peak"] = peak
    if kind == "translational":
        d = hub_displacement(reduced) - hub_displacement(full)
        out["displacement_peak"] = float(np.max(np.abs(d)))
        out["displacement_rms"] = float(np.sqrt(np.mean(d * d)))
    else:
        d = np.degrees(hub_angle(reduced, angle_axis) - hub_angle(full, angle_axis))
        out["angle_peak"] = float(np.max(np.abs(d)))
        out["angle_rms"] = float(np.sqrt(np.mean(d * d)))
        out["angle_full_end"] = float(np.degrees(hub_angle(full, angle_axis)[-1]))
    if frequency_hz is not None:
        dphi = first_mode_phase(reduced.t, ur[:, 2], frequency_hz) - first_mode_phase(full.t, uf[:, 2], frequency_hz)
        out["phase_deg"] = float(-((-dphi + 180.0) % 360.0 - 180.0))
    return out


def _kind_of(result) -> str:
    """"rotational" when ``result`` turns by more than 1e-6 rad, else "translational"."""
    from .plotting import hub_rotation_vector

    angle = np.linalg.norm(hub_rotation_vector(result), axis=1) if len(result.t) else np.zeros(1)
    return "rotational" if float(np.max(angle)) > 1e-6 else "translational"


def comparison_figure(results: Mapping[str, object], *, reference: str = FULL, kind: str | None = None,
                      probe: str = "tip1", angle_axis: str = "y", title: str | None = None, path=None, dpi: int = 90):
    """Four panels as the paper's (a: hub displacement or angle, b: stretching u_x and
    c: deflection u_z of ``probe``, d: the reduced runs' deflection error), every run of
    ``results`` (label -> Result) overlaid, ``reference`` (the full FE run) drawn in black.
    ``kind``: "translational" (panel a: hub displacement) or "rotational" (hub angle); None
    (default): rotational when the full run turns by more than 1e-6 rad, else translational.
    Saved to ``path`` when given; returns the Figure."""
    if reference not in results:
        raise ValueError(f"invalid results: expected a run labelled {reference!r} (the full FE model), got {list(results)}")
    if kind is None:
        kind = _kind_of(results[reference])
    elif kind not in ("translational", "rotational"):
        raise ValueError(f"invalid kind: expected 'translational', 'rotational' or None, got {kind!r}")
    plt = require_matplotlib()
    full = results[reference]
    fig, axes = plt.subplots(2, 2, figsize=(9.0, 6.4), sharex=True, constrained_layout=True)
    styles = ["--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1))]
    uf = full.probe(probe)
    i = 0
    for label, res in results.items():
        if label == reference:
            style = {"color": "k", "linewidth": 1.8, "label": f"{label} (FE)"}
        else:
            style = {"linestyle": styles[i % len(styles)], "linewidth": 1.2, "label": label}
            i += 1
        a = hub_displacement(res) if kind == "translational" else np.degrees(hub_angle(res, angle_axis))
        u = res.probe(probe)
        axes[0, 0].plot(res.t, a, **style)
        axes[0, 1].plot(res.t, u[:, 0] * 1e3, **style)
        axes[1, 0].plot(res.t, u[:, 2], **style)
        if label != reference:
            _same_times(full, res)
            axes[1, 1].plot(res.t, u[:, 2] - uf[:, 2], **style)
    ylabels = ("hub displacement (m)" if kind == "translational" else f"hub angle about {angle_axis} (deg)",
               f"stretching at {probe}, u_x (mm)", f"deflection at {probe}, u_z (m)",
               f"deflection error at {probe}, reduced − FE (m)")
    for ax, letter, ylabel in zip(axes.flat, "abcd", ylabels):
        ax.set_ylabel(ylabel)
        ax.set_title(f"{letter})", loc="left", fontsize="medium")
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize="small")
    if title:
        fig.suptitle(title, fontsize="medium")
    if path is not None:
        from pathlib import Path

        from .io import atomic_write

        fmt = Path(path).suffix.lstrip(".").lower() or None
        with atomic_write(path) as fh:
            fig.savefig(fh, dpi=dpi, format=fmt)
        plt.close(fig)
    return fig
