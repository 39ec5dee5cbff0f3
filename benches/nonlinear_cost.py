"""Cost of the nonlinear reduced model on a mesh (issue 24 item 3): the fit's CPU time and the
run time of the reduced cases, nonlinear against the foreshortening model of the same mesh, in
one process.

    python benches/nonlinear_cost.py [--mesh default] [--cases long,m2] [--repeats 7]

The fit is ``SquareSail(**mesh).nonlinear_body(3, loads)`` over the paper's loads (pressure
and the follower tip-3 force; what ``benches/nonlinear_vs_full.py`` fits for m2 and the
long-term case), timed once with ``time.process_time`` (CPU of the process: the machine is
shared).  Each case of ``nonlinear_vs_full.cases()`` (``long``: 700 s under the varying
pressure of Eq. 54 from 1 AU, 1401 samples; ``m1``/``m2``: 400 s, 801 samples) is run with
rtol 1e-8, atol 1e-10 by the nonlinear body (``formulation="nonlinear"``) and by the shipped
linear body of the same mesh (``analyze(P, 3).body``, foreshortening), alternately, and the
median CPU time of ``--repeats`` runs of each is printed with the ratio and the evaluations.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import sailcore

sys.path.insert(0, str(Path(__file__).resolve().parent))
from nonlinear_vs_full import MESHES, P, cases  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh", default="default", choices=sorted(MESHES))
    ap.add_argument("--cases", default="long,m2")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--dt", type=float, default=0.5, help="sample interval, s")
    args = ap.parse_args()
    sail = sailcore.SquareSail(**MESHES[args.mesh])
    paper = cases()["m2"]["loads"]
    cpu = time.process_time()
    body = sail.nonlinear_body(3, paper)
    fit_cpu = time.process_time() - cpu
    print(f"{args.mesh}: {body}, {body.n_modes} coordinates, fit {fit_cpu:.1f} CPU s", flush=True)
    linear = sail.analyze(P, 3).body
    for name in args.cases.split(","):
        case = cases()[name]
        t = np.arange(0.0, case["t_end"] + 0.5 * args.dt, args.dt)
        sims = {label: sailcore.Simulator(b, formulation=form, loads=case["loads"])
                for label, b, form in (("nonlinear", body, "nonlinear"), ("foreshortening", linear, "foreshortening"))}
        times: dict = {label: [] for label in sims}
        nfev: dict = {}
        for _ in range(args.repeats):
            for label, sim in sims.items():
                sim.set_state(t=0.0, position=case["state"].get("position", np.zeros(3)), velocity=np.zeros(3),
                              quaternion=[1.0, 0.0, 0.0, 0.0], omega=case["state"].get("omega", np.zeros(3)),
                              q=np.zeros(sim.n_modes), qdot=np.zeros(sim.n_modes))
                c = time.process_time()
                res = sim.run(case["t_end"], rtol=1e-8, atol=1e-10, t_eval=t)
                times[label].append(time.process_time() - c)
                nfev[label] = res.nfev
        med = {label: statistics.median(v) for label, v in times.items()}
        print(f"{name} ({case['t_end']:g} s, {len(t)} samples): nonlinear {1e3 * med['nonlinear']:.2f} ms CPU "
              f"(nfev {nfev['nonlinear']}), foreshortening {1e3 * med['foreshortening']:.2f} ms (nfev {nfev['foreshortening']}): "
              f"{med['nonlinear'] / med['foreshortening']:.2f}x; medians of {args.repeats}", flush=True)


if __name__ == "__main__":
    main()
