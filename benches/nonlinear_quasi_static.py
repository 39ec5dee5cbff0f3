"""Prototype: the nonlinear body with some coordinates quasi-static (their inertia dropped),
against the full FE model (docs/validation.md §12.4, "What was tried").

A quasi-static coordinate c keeps no kinetic energy of its own: q̇_c = 0 and q̈_c = 0, and at
every evaluation q_c is the root of the c rows of the mass system (Eq. 26),
``Q_f,c(q) − C_t,cᵀ a_b − C_r,cᵀ ω̇ = 0`` (its restoring force g_c(q_m, q_c) balancing the
applied and the inertial forces, the rigid accelerations those of the system without q̈_c).
That is: with q̇_c = 0, choose q_c so that the full model's q̈_c is zero; the rigid
accelerations and q̈ of the dynamic coordinates are then the full model's at that state.
The right-hand side is the Rust one, read through ``Simulator.linearize(state=...)``
(``residual``: the accelerations; ``A``: their exact derivatives, the Newton matrix
∂q̈_c/∂q_c), Newton warm-started from the last root; SciPy's DOP853 integrates the dynamic
part of the state.  With no quasi-static coordinate it is the shipped model (checked
against ``Simulator.run``: ``--check``).

    python benches/nonlinear_quasi_static.py --out DIR --mesh coarse --case m2 --qs tip3
        (--qs: comma-separated names among pressure, tip3, inertia, rotation, corrections
        (all four), or coordinate indices; "none" for the plain model)

The full runs are those of ``benches/nonlinear_vs_full.py`` (cached in the same ``--out``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import sailcore
from sailcore.comparison import errors

sys.path.insert(0, str(Path(__file__).parent))
import nonlinear_vs_full as nvf  # noqa: E402


class Run:
    """The arrays ``sailcore.comparison.errors`` reads."""

    def __init__(self, t, position, quaternion, probes):
        self.t, self.position, self.quaternion, self._probes = t, position, quaternion, probes

    def probe(self, name):
        return self._probes[name]


def probe_displacements(body, q: np.ndarray) -> dict:
    """u_i(q) = Φ_i q + ½ qᵀ E_i q at every probe (docs/formulation.md §14), (T, 3)."""
    phi, e = body.modes, body.expansion
    out = {}
    for name, i in body.probes.items():
        out[name] = q @ phi[i].T + 0.5 * np.einsum("tk,akl,tl->ta", q, e[i], q)
    return out


def quasi_static_run(body, loads, state0: dict, t: np.ndarray, qs: list[int], rtol=1e-8, atol=1e-10):
    n = body.n_modes
    dyn = [k for k in range(n) if k not in qs]
    sim = sailcore.Simulator(body, formulation="nonlinear", loads=loads)
    origin = np.asarray(state0.get("position", [0.0, 0.0, 0.0]), float)
    qc = np.zeros(len(qs))
    rows = [12 + n + k for k in qs]
    cols = [6 + k for k in qs]
    stats = {"evaluations": 0, "newton": 0}

    def accelerations(y):
        pos, lam, qm = y[0:3], y[3:7], y[7:7 + len(dyn)]
        vel, om, qdm = y[7 + len(dyn):10 + len(dyn)], y[10 + len(dyn):13 + len(dyn)], y[13 + len(dyn):]
        q, qd = np.zeros(n), np.zeros(n)
        q[dyn], qd[dyn] = qm, qdm
        state = {"position": origin + pos, "quaternion": lam / np.linalg.norm(lam), "velocity": vel, "omega": om}
        for it in range(30):
            q[qs] = qc
            lin = sim.linearize(inputs=(), outputs=(), state={**state, "q": q, "qdot": qd})
            stats["evaluations"] += 1
            res = np.asarray(lin.residual)
            if not qs:
                break
            r = res[[6 + k for k in qs]]
            jac = np.asarray(lin.A)[np.ix_(rows, cols)]
            step = np.linalg.solve(jac, r)
            qc[:] -= step
            stats["newton"] += 1
            if np.max(np.abs(step)) <= 1e-13 * max(1e-3, np.max(np.abs(qc))):
                q[qs] = qc
                res = np.asarray(sim.linearize(inputs=(), outputs=(), state={**state, "q": q, "qdot": qd}).residual)
                stats["evaluations"] += 1
                break
        else:
            raise RuntimeError(f"Newton on the quasi-static coordinates did not converge at {state}")
        return res, q.copy()

    def f(_t, y):
        res, _ = accelerations(y)
        lam, om = y[3:7], y[10 + len(dyn):13 + len(dyn)]
        l0, l1, l2, l3 = lam
        w1, w2, w3 = om
        dlam = 0.5 * np.array([-l1 * w1 - l2 * w2 - l3 * w3, l0 * w1 - l3 * w2 + l2 * w3,
                               l3 * w1 + l0 * w2 - l1 * w3, -l2 * w1 + l1 * w2 + l0 * w3])
        return np.concatenate([y[7 + len(dyn):10 + len(dyn)], dlam, y[13 + len(dyn):], res[0:3], res[3:6], res[[6 + k for k in dyn]]])

    m = len(dyn)
    y0 = np.zeros(13 + 2 * m)
    y0[3] = 1.0
    if "quaternion" in state0:
        y0[3:7] = state0["quaternion"]
    if "omega" in state0:
        y0[10 + m:13 + m] = state0["omega"]
    if "velocity" in state0:
        y0[7 + m:10 + m] = state0["velocity"]
    cpu = time.process_time()
    sol = solve_ivp(f, (t[0], t[-1]), y0, method="DOP853", t_eval=t, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(sol.message)
    qs_hist = np.zeros((len(t), n))
    for i, y in enumerate(sol.y.T):
        qs_hist[i] = accelerations(y)[1]
    stats["cpu_seconds"] = time.process_time() - cpu
    pos = origin + sol.y[0:3].T
    lam = sol.y[3:7].T / np.linalg.norm(sol.y[3:7].T, axis=1, keepdims=True)
    return Run(t, pos, lam, probe_displacements(body, qs_hist)), qs_hist, stats


#: short names of the corrections: a coordinate's name equals the value, or starts with it ("rotation")
NAMES = {"pressure": "pressure", "tip3": "tip3", "inertia": "inertia z", "rotation": "inertia rotation"}


def coordinate_indices(names: list[str], spec: str) -> list[int]:
    if spec in ("", "none"):
        return []
    out = []
    for item in spec.split(","):
        if item.isdigit():
            out.append(int(item))
        elif item == "corrections":
            out += [k for k, nm in enumerate(names) if not nm.startswith("mode")]
        else:
            key = NAMES[item]
            out += [k for k, nm in enumerate(names) if nm == key or (item == "rotation" and nm.startswith(key))]
    return sorted(set(out))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="/tmp/sailcore-nonlinear-vs-full")
    ap.add_argument("--mesh", default="coarse")
    ap.add_argument("--case", default="m2")
    ap.add_argument("--qs", default="tip3", help="semicolon-separated variants, each a comma list (see above)")
    ap.add_argument("--names", default="", help="comma list of the coordinates' names (from verbose=True); default read from the fit")
    ap.add_argument("--paper-fit", action="store_true", help="fit over the paper's loads (pressure and tip-3 force) whatever the case")
    ap.add_argument("--check", action="store_true", help="also run the plain model through Simulator.run and compare")
    args = ap.parse_args()
    out = Path(args.out)
    case = nvf.cases()[args.case]
    key, fit_loads, fit_options = ("paper", nvf.cases()["m2"]["loads"], {}) if args.paper_fit else case["fit"]
    sail = sailcore.SquareSail(**nvf.MESHES[args.mesh])
    body = sail.nonlinear_body(3, fit_loads, **fit_options)
    names = args.names.split(",") if args.names else coordinate_names(sail, fit_loads, body)
    print(f"{args.mesh}/{args.case}: {body}; coordinates {names}; frequencies {np.round(body.frequencies_hz, 5)} Hz", flush=True)
    t = np.arange(0.0, case["t_end"] + 0.25, 0.5)
    full, _ = nvf.full_run(out, args.mesh, args.case, case, t, False)
    f1 = float(body.frequencies_hz[0])
    results = {}
    for spec in args.qs.split(";"):
        qs = coordinate_indices(names, spec)
        run, qhist, stats = quasi_static_run(body, case["loads"], case["state"], t, qs)
        e = errors(full, run, kind=case["kind"], frequency_hz=f1)
        e["peak_value_error"] = nvf.peak_value_error(full, run)
        e["deflection_rms_rel"] = e["deflection_rms"] / e["deflection_full_peak"]
        if case["kind"] == "translational":
            e["hub_rel"] = e["displacement_peak"] / float(np.max(np.abs(sailcore.plotting.hub_displacement(full))))
        else:
            e["hub_rel"] = e["angle_peak"] / float(np.max(np.abs(np.degrees(sailcore.plotting.hub_angle(full)))))
        e.update(stats)
        results[f"{key}: {spec}"] = e
        print(f"  quasi-static {spec or 'none'} {qs}: tip-1 max error {100 * e['deflection_rel']:.1f} %, peak value "
              f"{100 * e['peak_value_error']:+.1f} %, RMS {100 * e['deflection_rms_rel']:.1f} %, stretching "
              f"{100 * e['stretching_rel']:.0f} %, phase {e['phase_deg']:+.1f} deg, hub {100 * e['hub_rel']:.2f} %; "
              f"{stats['evaluations']} evaluations, {stats['cpu_seconds']:.0f} CPU s", flush=True)
        if args.check and not qs:
            sim = sailcore.Simulator(body, formulation="nonlinear", loads=case["loads"])
            if case["state"]:
                sim.set_state(**case["state"])
            ref = sim.run(case["t_end"], rtol=1e-10, atol=1e-12, t_eval=t)
            d = np.max(np.abs(ref.probe("tip1")[:, 2] - run.probe("tip1")[:, 2])) / np.max(np.abs(ref.probe("tip1")[:, 2]))
            print(f"  check: the prototype without quasi-static coordinates against Simulator.run: {d:.2e} of the peak", flush=True)
            results[f"{key}: {spec}"]["check_against_simulator"] = float(d)
    path = out / f"quasi_static_{args.mesh}_{args.case}.json"
    old = json.loads(path.read_text()) if path.exists() else {}
    old.update(results)
    path.write_text(json.dumps(old, indent=1))


def coordinate_names(sail, loads, body) -> list[str]:
    """The fit reports its coordinates' names on stderr with ``verbose=True``: shown, then
    passed back as ``--names``."""
    sail.nonlinear_body(3, loads, verbose=True)
    raise SystemExit("pass --names (the coordinates reported above, in order)")


if __name__ == "__main__":
    main()
