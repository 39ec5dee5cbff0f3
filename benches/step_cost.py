"""The control loop at many modes: ``Simulator.step(0.1, torque=u)`` plus one sensor read,
RK45 against LAWSON45, at n = 3, 10, 20 (issue 24 item 1), in one process.

    python benches/step_cost.py [--calls 5000] [--batches 9] [--agreement 100000]

Body: the boom cross with in- and out-of-plane beam modes (``examples.boom_cross(n_modes=n,
in_plane=True)``; n = 20 reaches 0.96 Hz) under the solar pressure, a new torque every call
(a bounded pattern), ``sim.omega`` read after each step.  Each figure is the fastest of
``--batches`` batches of ``--calls`` calls (the fastest batch is the one least disturbed on
a shared machine), and the batches of the methods and sizes are interleaved, so each ratio
compares figures of the same minutes.  The default sail at n = 3 with RK45 (the loop of
``bench_python.py``) is measured beside them as the baseline of earlier rounds.

``--agreement N`` also runs N steps of 0.1 s at n = 20 with each method and prints the
largest modal-coordinate difference from one tight adaptive run of the same span (the held
torque in both), relative to the largest |q| of that run.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import sailcore
from sailcore import examples


def loop(sim: sailcore.Simulator, torques: list[np.ndarray]) -> float:
    """Seconds per call of step(0.1, torque=u) + sim.omega over ``torques``."""
    t0 = time.perf_counter()
    for u in torques:
        sim.step(0.1, torque=u)
        sim.omega
    return (time.perf_counter() - t0) / len(torques)


def agreement(n_steps: int) -> dict[str, float]:
    """Relative modal-coordinate error of n_steps fixed steps of 0.1 s at n = 20, per method."""
    body = examples.boom_cross(n_modes=20, in_plane=True)
    sim = sailcore.Simulator(body, loads=[sailcore.SolarPressure()])
    sim.set_state(omega=[1e-4, -2e-4, 5e-4], q=np.r_[0.05, np.zeros(19)])
    sim.set_controls(torque=[0.0, 2e-6, 0.0])
    start = sim.checkpoint()
    t_end = 0.1 * n_steps
    ref = sailcore.Simulator.restore(start).run(t_end, rtol=1e-12, atol=1e-14, method="LAWSON45",
                                                t_eval=[t_end])
    scale = float(np.max(np.abs(ref.q[-1])))
    errors = {}
    for method in ("LAWSON45", "RK45"):
        s = sailcore.Simulator.restore(start)
        s.step(0.1, method=method)
        for _ in range(n_steps - 1):
            s.step(0.1)
        errors[method] = float(np.max(np.abs(s.state["q"] - ref.q[-1]))) / scale
    return errors


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--calls", type=int, default=5000)
    ap.add_argument("--batches", type=int, default=9)
    ap.add_argument("--sizes", default="3,10,20")
    ap.add_argument("--agreement", type=int, default=0, metavar="N")
    args = ap.parse_args()
    rng = np.random.default_rng(3)
    torques = [np.ascontiguousarray(1e-5 * np.sin(0.37 * k + rng.uniform(0, 0.1, 3))) for k in range(args.calls)]
    cases: dict[str, sailcore.Simulator] = {}
    base = sailcore.Simulator(sailcore.default_sail(3), loads=[sailcore.SolarPressure()])
    cases["default sail, n = 3, RK45 (baseline)"] = base
    for n in (int(s) for s in args.sizes.split(",")):
        body = examples.boom_cross(n_modes=n, in_plane=True)
        for method in ("RK45", "LAWSON45"):
            cases[f"boom cross, n = {n}, {method}"] = sailcore.Simulator(body, loads=[sailcore.SolarPressure()],
                                                                          method=method)
    best = {name: float("inf") for name in cases}
    for _ in range(args.batches):
        for name, sim in cases.items():
            best[name] = min(best[name], loop(sim, torques))
    print(f"step(0.1, torque=u) + sim.omega, fastest of {args.batches} batches of {args.calls} calls "
          f"(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs)")
    ref = best["default sail, n = 3, RK45 (baseline)"]
    for name, t in best.items():
        print(f"  {name:40s} {t * 1e6:7.2f} us   {t / ref:5.2f}x the baseline")
    for n in (int(s) for s in args.sizes.split(",")):
        r = best[f"boom cross, n = {n}, LAWSON45"] / best[f"boom cross, n = {n}, RK45"]
        print(f"RATIO LAWSON45 / RK45 per step at n = {n}: {r:5.2f}")
    if args.agreement:
        errors = agreement(args.agreement)
        print(f"{args.agreement} steps of 0.1 s at n = 20 against a tight run (rtol 1e-12), max |dq| / max |q|: "
              + ", ".join(f"{m} {e:.1e}" for m, e in errors.items()))


if __name__ == "__main__":
    main()
