"""The full nonlinear FE sail against the reduced model (docs/validation.md, "Full FE model
against the reduced model"; issue 9).

For maneuvers 1 and 2, the long-term case and a spinning sail, on the default sail: one full
FE run (``SquareSail().transient``) and reduced runs with 3, 6 and 12 modes in both
formulations, on the same sample times; the errors of ``sailcore.comparison.errors``; the
step, mass-scaling and rotary-inertia checks of the full model on the first 100 s of
maneuver 2.  Writes ``summary.json``, ``summary.md`` and the figures into ``--out``; the full
runs are saved there as ``full_<case>.npz`` and reused when present (``--fresh`` reruns).

    python benches/full_vs_reduced.py [--out DIR] [--cases m1,m2,long,spin] [--long-t-end 700]
        [--spin-t-end 300] [--checks] [--check-t-end 100] [--fresh]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import sailcore
from sailcore.comparison import comparison_figure, errors

P = sailcore.PAPER_PRESSURE
AU = 1.5254e11
MODES = (3, 6, 12)
FORMULATIONS = ("conventional", "foreshortening")
SPIN = 0.03  # rad/s about the sail normal: the "faster spin" case


def cases(long_t_end: float, spin_t_end: float = 300.0) -> dict:
    tip = sailcore.PointForce("tip3", [0.0, 0.0, 0.01], follower=True)
    p0 = sailcore.SolarPressure(varying=True).pressure_at([0.0, 0.0, AU], [1.0, 0.0, 0.0, 0.0])
    tip_varying = sailcore.PointForce("tip3", [0.0, 0.0, 0.01], follower=True, solar=sailcore.SolarPressure(p0, varying=True))
    return {
        "m1": dict(loads=[sailcore.SolarPressure(P)], t_end=400.0, kind="translational", state={}),
        "m2": dict(loads=[sailcore.SolarPressure(P), tip], t_end=400.0, kind="rotational", state={}),
        "long": dict(loads=[sailcore.SolarPressure(P, varying=True), tip_varying], t_end=long_t_end, kind="rotational",
                     state={"position": [0.0, 0.0, AU]}),
        "spin": dict(loads=[sailcore.SolarPressure(P)], t_end=spin_t_end, kind="translational",
                     state={"omega": [0.0, 0.0, SPIN]}),
    }


def full_run(out: Path, name: str, case: dict, t: np.ndarray, fresh: bool, **options):
    path = out / f"full_{name}.npz"
    if path.exists() and not fresh and not options:
        res = sailcore.Result.load(path)
        if len(res.t) == len(t) and np.allclose(res.t, t):
            meta = json.loads((out / f"full_{name}.json").read_text())
            return res, meta
    cpu = time.process_time()
    res = sailcore.SquareSail().transient(case["t_end"], loads=case["loads"], t_eval=t, **case["state"], **options)
    cpu = time.process_time() - cpu
    rep = res.report
    meta = {k: float(rep[k]) for k in ("dt", "stable_step", "steps", "added_mass", "total_mass", "equilibrium_residual", "seconds")}
    meta["cpu_seconds"] = cpu
    meta["cpu_per_100s"] = cpu * 100.0 / case["t_end"]
    meta["energy_balance"] = float(np.max(np.abs(res.energy - rep["work"])) / max(1e-300, np.max(np.abs(rep["work"]))))
    if not options:
        res.save(path)
        (out / f"full_{name}.json").write_text(json.dumps(meta, indent=1))
    return res, meta


_BODIES: dict = {}
#: Which equilibrium the reduced model's modes are taken about: "loaded" (default_sail: the
#: pressure step with the hub fixed), "flat" (the pretensioned state, no pressure step),
#: "relief" (the pressure step with pseudo inertia relief: the free sail's quasi-static state).
MODE_STATES = {"loaded": "", "flat": " (flat-state modes)", "relief": " (inertia-relief modes)"}


def sail_body(n: int, state: str):
    """The default sail's first n modes about the equilibrium ``state`` (MODE_STATES)."""
    if state == "loaded":
        return sailcore.default_sail(n)
    if (n, state) not in _BODIES:
        sail = sailcore.SquareSail()
        _BODIES[n, state] = (sail.analyze(0.0, n) if state == "flat" else sail.analyze(P, n, inertia_relief=True)).body
    return _BODIES[n, state]


def reduced_run(n: int, formulation: str, case: dict, t: np.ndarray, state: str = "loaded"):
    body = sail_body(n, state)
    sim = sailcore.Simulator(body, formulation=formulation, loads=case["loads"])
    if case["state"]:
        sim.set_state(**case["state"])
    cpu = time.process_time()
    res = sim.run(case["t_end"], rtol=1e-8, atol=1e-10, t_eval=t)
    return res, time.process_time() - cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="/tmp/sailcore-full-vs-reduced")
    ap.add_argument("--cases", default="m1,m2,long,spin")
    ap.add_argument("--long-t-end", type=float, default=700.0)
    ap.add_argument("--dt", type=float, default=0.5, help="sample interval, s")
    ap.add_argument("--checks", action="store_true", help="also the step / mass scaling / rotary inertia checks")
    ap.add_argument("--check-t-end", type=float, default=100.0, help="duration of the checks' runs, s")
    ap.add_argument("--spin-t-end", type=float, default=300.0)
    ap.add_argument("--fresh", action="store_true")
    ap.add_argument("--mode-states", default="loaded",
                    help="comma-separated equilibria the reduced model's modes are taken about: loaded, flat, relief "
                         "(loaded with 3, 6, 12 modes; the others with 3 and 12)")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    f1 = float(sailcore.default_sail(3).frequencies_hz[0])
    summary = {"f1_hz": f1, "cases": {}}
    lines = []
    for name in args.cases.split(","):
        case = cases(args.long_t_end, args.spin_t_end)[name]
        t = np.arange(0.0, case["t_end"] + 0.5 * args.dt, args.dt)
        full, meta = full_run(out, name, case, t, args.fresh)
        print(f"{name}: full model {meta['steps']:.0f} steps of {meta['dt']:.3e} s, {meta['cpu_per_100s']:.1f} CPU s per 100 s", flush=True)
        entry = {"full": meta, "reduced": {}}
        results = {"full": full}
        states = args.mode_states.split(",")
        variants = [(n, form, "loaded") for n in MODES for form in FORMULATIONS if "loaded" in states]
        variants += [(n, form, st) for st in states if st != "loaded" for n in (3, 12) for form in FORMULATIONS]
        for n, form, state in variants:
            res, cpu = reduced_run(n, form, case, t, state)
            e = errors(full, res, kind=case["kind"], frequency_hz=f1)
            e["cpu_seconds"] = cpu
            tag = f"{form} {n}" + ("" if state == "loaded" else f" {state}")
            entry["reduced"][tag] = e
            if n in (3, 12) and state == "loaded":
                results[f"{form}, {n} modes"] = res
            lines.append(f"| {name} | {form}{MODE_STATES[state]} | {n} | {100 * e['deflection_rel']:.1f} % ({e['deflection_peak']:.3f} m) | "
                         f"{e['deflection_rms']:.3f} | {100 * e['stretching_rel']:.0f} % ({1e3 * e['stretching_peak']:.1f} mm) | "
                         + (f"{e['angle_peak']:.3f} / {e['angle_rms']:.3f} deg" if case["kind"] == "rotational"
                            else f"{e['displacement_peak']:.3f} / {e['displacement_rms']:.3f} m")
                         + f" | {e['phase_deg']:+.1f} |")
            print(lines[-1], flush=True)
        summary["cases"][name] = entry
        comparison_figure(results, kind=case["kind"], title=f"{name}: reduced against full FE (default sail)",
                          path=out / f"full_vs_reduced_{name}.png")
        (out / "summary.json").write_text(json.dumps(summary, indent=1))
    if args.checks:
        case = cases(args.long_t_end)["m2"]
        case = dict(case, t_end=args.check_t_end)
        t = np.arange(0.0, args.check_t_end + 0.25, 0.5)
        base, mb = full_run(out, f"m2_{args.check_t_end:g}", case, t, args.fresh)
        w = base.probe("tip1")[:, 2]
        peak = np.max(np.abs(w))
        checks = {}
        for label, opts in (("dt/2", {"dt": 0.5 * mb["dt"]}), ("mass_scaling 1e-3 s", {"mass_scaling": 1e-3}),
                            ("rotary_inertia x2", {"rotary_inertia": 2.0})):
            res, meta = full_run(out, f"m2_{args.check_t_end:g}", case, t, True, **opts)
            d = res.probe("tip1")[:, 2] - w
            checks[label] = {"deflection_peak_rel": float(np.max(np.abs(d)) / peak), "angle_diff_deg": float(np.max(np.abs(
                np.degrees(sailcore.plotting.hub_angle(res) - sailcore.plotting.hub_angle(base))))), **meta}
            print(f"check {label}: tip-1 deflection differs by {100 * checks[label]['deflection_peak_rel']:.4f} % of the peak, "
                  f"dt {meta['dt']:.3e} s, added mass {meta['added_mass']:.3g} kg, {meta['cpu_per_100s']:.1f} CPU s per 100 s", flush=True)
        summary["checks"] = checks
        (out / "summary.json").write_text(json.dumps(summary, indent=1))
    header = ("| case | formulation | modes | tip-1 deflection, peak error (abs) | RMS (m) | stretching, peak error | "
              "hub angle (or displacement), peak / RMS error | first-mode phase (deg) |\n|---|---|---|---|---|---|---|---|")
    (out / "summary.md").write_text(header + "\n" + "\n".join(lines) + "\n")
    print(f"written: {out}")


if __name__ == "__main__":
    main()
