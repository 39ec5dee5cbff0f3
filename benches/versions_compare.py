"""The same Python workloads under two installed versions of sailcore, for "none worse"
(docs/performance.md, "Against the round's start"): run it once per environment, in
alternation, and compare the printed figures of the same minutes.

    python benches/versions_compare.py            # in each environment, several times

Workloads: ``step(0.1, torque=u)`` + ``sim.omega`` on the default sail (n = 3) and on the
boom cross at n = 20 (RK45), fastest of 9 batches of 5000 calls; maneuver 1 on the default
sail through ``Simulator.run`` (RK45, rtol 1e-8, atol 1e-10, 1000 s), fastest of 15.
Only names every version since the second round has are used.
"""

from __future__ import annotations

import time

import numpy as np

import sailcore
from sailcore import examples


def step_loop(sim, torques) -> float:
    t0 = time.perf_counter()
    for u in torques:
        sim.step(0.1, torque=u)
        sim.omega
    return (time.perf_counter() - t0) / len(torques)


def main() -> None:
    torques = [np.ascontiguousarray(1e-5 * np.sin(0.37 * k + np.arange(3.0))) for k in range(5000)]
    sail = sailcore.default_sail(3)
    sims = {"step, default sail, n = 3": sailcore.Simulator(sail, loads=[sailcore.SolarPressure()]),
            "step, boom cross, n = 20": sailcore.Simulator(examples.boom_cross(n_modes=20, in_plane=True),
                                                             loads=[sailcore.SolarPressure()])}
    best = {k: float("inf") for k in sims}
    for _ in range(9):
        for k, sim in sims.items():
            best[k] = min(best[k], step_loop(sim, torques))
    run = sailcore.Simulator(sail, loads=[sailcore.SolarPressure()])
    start = run.checkpoint()
    t_run = float("inf")
    for _ in range(15):
        s = sailcore.Simulator.restore(start)
        t0 = time.perf_counter()
        s.run(1000.0, rtol=1e-8, atol=1e-10, t_eval=[1000.0])
        t_run = min(t_run, time.perf_counter() - t0)
    print(f"sailcore {sailcore.__file__}")
    for k, v in best.items():
        print(f"  {k:28s} {v * 1e6:7.2f} us")
    print(f"  {'maneuver 1, Simulator.run':28s} {t_run * 1e3:7.3f} ms")


if __name__ == "__main__":
    main()
