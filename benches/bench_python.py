"""Python-side benchmarks of sailcore against the SciPy baseline, in one process.

    python benches/bench_python.py [--quick] [--n-modes 3] [--t-end 1000]

Measures, for maneuver 1 (the sail at rest under 9.12e-6 Pa along body z; rtol 1e-8,
atol 1e-10; output at t_end only) on the default sail (``sailcore.default_sail``):

* ``Simulator.run`` (wall and CPU medians) against ``scipy.integrate.solve_ivp`` (RK45, and
  DOP853) over the vectorised NumPy transcription in ``benches/scipy_baseline.py``; the
  answers are checked against each other to 1e-6 and the right-hand-side evaluations
  (nfev) of both are printed;
* ``Simulator.step(dt, force=...)`` in a Python loop with a new control input every call,
  against one hand-written Dormand-Prince step on the NumPy right-hand side;
* ``sailcore.run_batch`` of B runs on 1 and 2 threads (the scaling) and against a Python
  loop of ``Simulator.run``.

Timings on a shared machine are noisy: every figure is a median of repeats, and every ratio
compares figures measured in this one run.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import scipy

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scipy_baseline as sb  # noqa: E402

import sailcore  # noqa: E402

RTOL, ATOL = 1e-8, 1e-10


def timed(fn, repeats):
    """Median wall and CPU seconds of ``fn()`` over ``repeats`` calls, and its last value."""
    wall, cpu, out = [], [], None
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return statistics.median(wall), statistics.median(cpu), out


def body_under_test(n_modes):
    body = sailcore.default_sail(n_modes)
    data = {k: getattr(body, k) for k in ("nodes", "mass", "modes", "omega", "rotations", "area", "normals", "probes", "parents")}
    return "default_sail", body, data


def state_vector(res, i=-1):
    y = np.concatenate([res.position[i], res.quaternion[i], res.q[i], res.velocity[i], res.omega[i], res.qdot[i]])
    return y


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-modes", type=int, default=3)
    ap.add_argument("--t-end", type=float, default=1000.0)
    ap.add_argument("--quick", action="store_true", help="fewer repeats (a smoke test)")
    args = ap.parse_args(argv)
    n, t_end = args.n_modes, args.t_end
    reps = 3 if args.quick else 15
    scipy_reps = 1 if args.quick else 3

    name, body, data = body_under_test(n)
    print(f"sailcore {sailcore.__version__}, numpy {np.__version__}, scipy {scipy.__version__}, "
          f"Python {platform.python_version()}, {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs")
    print(f"body: {name}, n_modes = {n}, {len(data['mass'])} nodes; maneuver 1, {t_end:g} s, rtol {RTOL:g}, atol {ATOL:g}")

    # --- the whole maneuver -----------------------------------------------------------
    # The model (integral constants) is built once, as the baseline's constants are: a run
    # starts from rest by resetting the state.
    w_build, _, sim = timed(lambda: sailcore.Simulator(body, loads=[sailcore.SolarPressure()]), 3)
    rest = dict(t=0.0, position=np.zeros(3), velocity=np.zeros(3), quaternion=[1.0, 0.0, 0.0, 0.0], omega=np.zeros(3),
                q=np.zeros(n), qdot=np.zeros(n))

    def sailcore_run(t_eval=(t_end,), method="RK45"):
        sim.set_state(**rest)
        return sim.run(t_end, rtol=RTOL, atol=ATOL, t_eval=t_eval, method=method)

    options = sailcore._core.RunOptions(rtol=RTOL, atol=ATOL, t_eval=[t_end])

    def core_run():
        sim.set_state(**rest)
        return sim._core.run(t_end, options)

    w_sc, c_sc, res = timed(sailcore_run, reps)
    w_core, _, _ = timed(core_run, reps)
    w_dense, _, res_dense = timed(lambda: sailcore_run(np.linspace(0.0, t_end, 1001)), reps)
    w_every, _, res_every = timed(lambda: sailcore_run(None), reps)
    w_sc8, c_sc8, res8 = timed(lambda: sailcore_run(method="DOP853"), reps)
    consts = sb.Constants(data)
    y0 = np.zeros(13 + 2 * n)
    y0[3] = 1.0
    w_sp, c_sp, sol = timed(lambda: sb.solve(data, y0, t_end, rtol=RTOL, atol=ATOL, constants=consts), scipy_reps)
    w_sp8, c_sp8, sol8 = timed(lambda: sb.solve(data, y0, t_end, rtol=RTOL, atol=ATOL, method="DOP853", constants=consts), scipy_reps)
    ys = state_vector(res)
    yb = sol.y[:, -1].copy()
    yb[3:7] /= np.linalg.norm(yb[3:7])
    scale = max(1.0, float(np.max(np.abs(ys))))
    diff = float(np.max(np.abs(ys - yb))) / scale
    diff8 = float(np.max(np.abs(state_vector(res8) - yb))) / scale
    t_rhs = timed(lambda: [sb.rhs(0.0, yb, consts, sailcore.PAPER_PRESSURE) for _ in range(200)], 5)[0] / 200
    print("\n== maneuver 1 (whole run) ==")
    print(f"sailcore Simulator.run        {w_sc * 1e3:9.3f} ms wall, {c_sc * 1e3:8.3f} ms CPU   nfev {res.nfev}, nsteps {res.nsteps}")
    print(f"sailcore run(method=DOP853)   {w_sc8 * 1e3:9.3f} ms wall, {c_sc8 * 1e3:8.3f} ms CPU   nfev {res8.nfev}, nsteps {res8.nsteps}")
    print(f"  _core.Simulator.run (RK45)  {w_core * 1e3:9.3f} ms wall (Python wrapper overhead {100 * (w_sc / w_core - 1):+.1f} %)")
    print(f"  with 1001 t_eval samples    {w_dense * 1e3:9.3f} ms wall (nfev {res_dense.nfev}: dense output does not shorten steps)")
    print(f"  output at every step        {w_every * 1e3:9.3f} ms wall ({len(res_every)} samples)")
    print(f"  (building the Simulator: integral constants of {len(data['mass'])} nodes, {w_build * 1e3:.2f} ms, not in the runs)")
    print(f"scipy solve_ivp RK45 + NumPy  {w_sp * 1e3:9.1f} ms wall, {c_sp * 1e3:8.1f} ms CPU   nfev {sol.nfev}; "
          f"NumPy rhs {t_rhs * 1e6:.1f} us/eval")
    print(f"scipy solve_ivp DOP853 + NumPy{w_sp8 * 1e3:9.1f} ms wall, {c_sp8 * 1e3:8.1f} ms CPU   nfev {sol8.nfev}")
    print(f"answer: max |y_sailcore - y_scipy RK45| / max(1, |y|) at t_end: RK45 {diff:.2e}, sailcore DOP853 {diff8:.2e}  (required <= 1e-6)")
    print(f"RATIO scipy RK45 / sailcore RK45:     {w_sp / w_sc:7.0f}x wall, {c_sp / c_sc:7.0f}x CPU  (same method, nfev {sol.nfev} vs {res.nfev})")
    print(f"RATIO scipy DOP853 / sailcore DOP853: {w_sp8 / w_sc8:7.0f}x wall, {c_sp8 / c_sc8:7.0f}x CPU  (same method, nfev {sol8.nfev} vs {res8.nfev})")
    print(f"RATIO scipy RK45 / sailcore DOP853:   {w_sp / w_sc8:7.0f}x wall  (the user's default against sailcore's best, same answer)")
    if max(diff, diff8) > 1e-6:
        print("WARNING: the answers differ by more than 1e-6")

    # --- the control path -------------------------------------------------------------
    sim = sailcore.Simulator(body, loads=[sailcore.SolarPressure()])
    n_calls = 2000 if args.quick else 20000
    forces = 1e-3 * np.sin(np.arange(n_calls))[:, None] * np.array([1.0, 0.5, 0.0])
    tuples = [tuple(f) for f in forces]

    def loop_array():
        for f in forces:
            sim.step(0.1, force=f)

    def loop_tuple():
        for f in tuples:
            sim.step(0.1, force=f)

    def loop_plain():
        for _ in range(n_calls):
            sim.step(0.1)

    w_arr = timed(loop_array, 5)[0] / n_calls
    w_tup = timed(loop_tuple, 5)[0] / n_calls
    w_plain = timed(loop_plain, 5)[0] / n_calls
    print("\n== Simulator.step(0.1, force=...) from Python, control input each call ==")
    print(f"force as (3,) ndarray {w_arr * 1e6:6.2f} us/call; as tuple {w_tup * 1e6:6.2f} us/call; no input {w_plain * 1e6:6.2f} us/call")
    print(f"RATIO one NumPy DP5 step (6 rhs evaluations, {6 * t_rhs * 1e6:.0f} us) / sailcore step: {6 * t_rhs / w_arr:7.0f}x")

    # A controller's loop: the torque in, then what it senses (issue 10: <= 3 us for n = 3).
    torques = [np.ascontiguousarray(f) for f in forces]

    def loop_rates():
        for u in torques:
            sim.step(0.1, torque=u)
            sim.omega

    def loop_attitude_rates_probe():
        for u in torques:
            sim.step(0.1, torque=u)
            sim.quaternion, sim.omega, sim.probe("tip1")

    w_rates = timed(loop_rates, 5)[0] / n_calls
    w_sense = timed(loop_attitude_rates_probe, 5)[0] / n_calls
    print(f"step(torque=u) + omega read {w_rates * 1e6:6.2f} us/call; + quaternion, omega, probe('tip1') {w_sense * 1e6:6.2f} us/call")

    # --- batch ---------------------------------------------------------------------------
    n_runs = 8 if args.quick else 16
    t_batch = t_end
    rng = np.random.default_rng(5)
    states = [{"q": 0.05 * rng.standard_normal(n), "omega": 1e-4 * rng.standard_normal(3)} for _ in range(n_runs)]
    tmpl = sailcore.Simulator(body, loads=[sailcore.SolarPressure()])
    sim = sailcore.Simulator(body, loads=[sailcore.SolarPressure()])

    def serial():
        out = []
        for st in states:
            sim.set_state(**rest)
            sim.set_state(**st)
            out.append(sim.run(t_batch, rtol=RTOL, atol=ATOL, t_eval=[t_batch]))
        return out

    def batch(threads):
        return lambda: sailcore.run_batch(tmpl, states, t_batch, rtol=RTOL, atol=ATOL, t_eval=[t_batch], n_threads=threads)

    w_serial, _, ref = timed(serial, 3)
    w_b1, c_b1, out1 = timed(batch(1), 5)
    w_b2, c_b2, out2 = timed(batch(2), 5)
    same = all(np.array_equal(a.q, b.q) for a, b in zip(ref, out2))
    print(f"\n== run_batch: {n_runs} runs of {t_batch:g} s ==")
    print(f"Python loop of Simulator.run {w_serial * 1e3:8.2f} ms; run_batch 1 thread {w_b1 * 1e3:8.2f} ms; "
          f"2 threads {w_b2 * 1e3:8.2f} ms wall ({c_b2 * 1e3:.2f} ms CPU); identical results: {same}")
    print(f"RATIO batch scaling, 1 -> 2 threads: {w_b1 / w_b2:5.2f}x (threads used {out1.n_threads} and {out2.n_threads}; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs)")
    nfev_batch = sum(r.nfev for r in out2)
    print(f"RATIO SciPy RK45 at its measured {w_sp / sol.nfev * 1e6:.0f} us/evaluation x the batch's {nfev_batch} evaluations "
          f"/ run_batch on 2 threads: {w_sp / sol.nfev * nfev_batch / w_b2:7.0f}x (an estimate: SciPy's runs are not repeated here)")


if __name__ == "__main__":
    main()
