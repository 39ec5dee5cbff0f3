"""The cost of a sweep over 64 pressures against run_batch with per-run loads, per-run models, one
model and a Python loop of Simulator.run (docs/performance.md, "Batch runs and sweeps")."""
import time, numpy as np, sailcore
from sailcore.sweeps import Case, SailStructure, grid
import warnings; warnings.simplefilter("ignore")
P = sailcore.PAPER_PRESSURE
body = sailcore.default_sail(3)
ps = np.linspace(0.5, 2.0, 64) * P
cases = grid(Case(body, t_end=1000.0, loads=(sailcore.SolarPressure(P),)), pressure=ps)
def best(f, k=5):
    ts = []
    for _ in range(k):
        t0 = time.perf_counter(); f(); ts.append(time.perf_counter() - t0)
    return min(ts)
opts = dict(rtol=1e-8, atol=1e-10, t_eval=[0.0, 1000.0])
t_sweep = best(lambda: sailcore.sweep(cases, n_threads=1, **opts))
sim = sailcore.Simulator(body, loads=[sailcore.SolarPressure(P)])
loads = [[sailcore.SolarPressure(p)] for p in ps]
t_loads = best(lambda: sailcore.run_batch(sim, [{}] * 64, 1000.0, loads_per_run=loads, n_threads=1, **opts))
t_models = best(lambda: sailcore.run_batch(sim, [{}] * 64, 1000.0, models=[sailcore.Model(body, loads=(sailcore.SolarPressure(p),)) for p in ps], n_threads=1, **opts))
t_same = best(lambda: sailcore.run_batch(sim, [{}] * 64, 1000.0, n_threads=1, **opts))
t_loop = best(lambda: [sailcore.Simulator(body, loads=[sailcore.SolarPressure(p)]).run(1000.0, **opts) for p in ps], 3)
print(f"64 pressures x 1000 s, 1 thread: sweep {t_sweep*1e3:.1f} ms; run_batch loads_per_run {t_loads*1e3:.1f} ms; "
      f"models built per run {t_models*1e3:.1f} ms; one model (no per-run loads) {t_same*1e3:.1f} ms; Python loop of Simulator.run {t_loop*1e3:.1f} ms")
a = sailcore.run_batch(sim, [{}] * 64, 1000.0, loads_per_run=loads, n_threads=1, **opts)
b = sailcore.run_batch(sim, [{}] * 64, 1000.0, n_threads=1, **opts)
print("nfev per-run loads", sum(r.nfev for r in a), "one model", sum(r.nfev for r in b))
