"""Reference figures for tests/scipy_counts.rs (RK45) and tests/dop853.rs (DOP853).

Run: python3 scipy_reference.py  (needs numpy, scipy). Prints, per problem and method, the
accepted steps, rejected attempts, nfev, the first step size, the final state and the
solution at a few t_eval points (solve_ivp, dense output).

python3 scipy_reference.py --rust METHOD prints the same as `Case` literals for the Rust
tests, with `value_tol` = max(1e-13, 1000 x the largest relative change of scipy's own result
under round-off-sized perturbations; see `sensitivity`), i.e. what round-off alone can
explain with a wide margin: the summation order of numpy's dot products differs from ours,
and the error estimate, a difference of nearly equal sums, carries that round-off into
the step sizes.
"""
import sys
import numpy as np
import scipy
from scipy.integrate import RK45, DOP853, solve_ivp

MU = 0.012277471
EPS = np.finfo(float).eps


def decay(t, y):
    return -y


def vdp(t, y, mu=5.0):
    return [y[1], mu * (1 - y[0] ** 2) * y[1] - y[0]]


def arenstorf(t, y):
    x, v, vx, vy = y[0], y[1], y[2], y[3]
    d1 = ((x + MU) ** 2 + v ** 2) ** 1.5
    d2 = ((x - 1 + MU) ** 2 + v ** 2) ** 1.5
    ax = x + 2 * vy - (1 - MU) * (x + MU) / d1 - MU * (x - 1 + MU) / d2
    ay = v - 2 * vx - (1 - MU) * v / d1 - MU * v / d2
    return [vx, vy, ax, ay]


T_ARENSTORF = 17.0652165601579625588917206249
PROBLEMS = {
    "decay": (decay, 0.0, 10.0, [1.0], [0.5, 1.0, 5.0, 10.0]),
    "vdp5": (vdp, 0.0, 20.0, [2.0, 0.0], [1.0, 7.5, 20.0]),
    "arenstorf": (arenstorf, 0.0, T_ARENSTORF, [0.994, 0.0, 0.0, -2.00158510637908252240537862224],
                  [1.0, 5.0, 10.0]),
}


def count(method, fun, t0, t1, y0, rtol, atol):
    s = method(fun, t0, np.array(y0, float), t1, rtol=rtol, atol=atol)
    h_first = s.h_abs
    nsteps = 0
    while s.status == "running":
        s.step()
        nsteps += 1
    # rejections: each attempt costs n_stages evaluations; 2 evaluations at start.
    attempts = (s.nfev - 2) // s.n_stages
    return nsteps, attempts - nsteps, s.nfev, h_first, s.y, s.status


def main():
    print(f"# scipy {scipy.__version__}, numpy {np.__version__}")
    for name, (fun, t0, t1, y0, t_eval) in PROBLEMS.items():
        for method, mname in ((RK45, "RK45"), (DOP853, "DOP853")):
            for rtol, atol in ((1e-6, 1e-9), (1e-3, 1e-6), (1e-10, 1e-12)):
                nsteps, nrej, nfev, h0, yend, status = count(method, fun, t0, t1, y0, rtol, atol)
                sol = solve_ivp(fun, (t0, t1), y0, method=mname, rtol=rtol, atol=atol, t_eval=t_eval)
                # DOP853's dense output costs 3 evaluations per step holding a t_eval point.
                assert mname == "DOP853" or sol.nfev == nfev, (sol.nfev, nfev)
                print(f"{name} {mname} rtol={rtol:g} atol={atol:g}: nsteps={nsteps} nrejected={nrej} "
                      f"nfev={nfev} nfev_with_t_eval={sol.nfev} h_first={float(h0)!r} status={status}")
                print(f"    y_end = {[float(v) for v in yend]!r}")
                print(f"    y_eval = {[[float(v) for v in col] for col in sol.y.T]!r}")


def sensitivity(mname, fun, t0, t1, y0, t_eval, rtol, atol):
    """Largest relative change of scipy's own result under round-off-sized perturbations:
    y0[0] and y0[-1] moved by one ulp either way, and the right-hand side multiplied by
    (1 + {-1, 0, 1} eps) per component and call (3 seeds); at t_eval and t1."""
    t_eval = sorted(set(t_eval) | {t1})
    ref = solve_ivp(fun, (t0, t1), y0, method=mname, rtol=rtol, atol=atol, t_eval=t_eval).y
    runs = []
    for k in (0, len(y0) - 1):
        for d in (np.inf, -np.inf):
            y1 = list(y0)
            y1[k] = float(np.nextafter(y1[k], d))
            runs.append((fun, y1))
    for seed in range(3):
        rng = np.random.default_rng(seed)
        noisy = lambda t, y, rng=rng: np.asarray(fun(t, y)) * (1 + rng.choice([-1, 0, 1], len(y)) * EPS)
        runs.append((noisy, y0))
    worst = 0.0
    for f, y in runs:
        b = solve_ivp(f, (t0, t1), y, method=mname, rtol=rtol, atol=atol, t_eval=t_eval).y
        worst = max(worst, float(np.max(np.abs(ref - b) / (1 + np.abs(ref)))))
    return worst


def rust(mname):
    method = {"RK45": RK45, "DOP853": DOP853}[mname]
    lst = lambda v: "&[" + ", ".join(repr(float(x)) for x in v) + "]"
    for name, (fun, t0, t1, y0, t_eval) in PROBLEMS.items():
        print(f"// {name}")
        for rtol, atol in ((1e-6, 1e-9), (1e-3, 1e-6), (1e-10, 1e-12)):
            nsteps, nrej, nfev, h0, yend, _ = count(method, fun, t0, t1, y0, rtol, atol)
            sol = solve_ivp(fun, (t0, t1), y0, method=mname, rtol=rtol, atol=atol, t_eval=t_eval)
            tol = max(1e-13, 1000 * sensitivity(mname, fun, t0, t1, y0, t_eval, rtol, atol))
            print(f"""Case {{
    rtol: {rtol!r},
    atol: {atol!r},
    nsteps: {nsteps},
    nrejected: {nrej},
    nfev: {nfev},
    nfev_t_eval: {sol.nfev},
    h_first: {float(h0)!r},
    y_end: {lst(yend)},
    y_eval: &[{", ".join(lst(col) for col in sol.y.T)}],
    value_tol: {tol:.1e},
}},""")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--rust":
        rust(sys.argv[2])
    else:
        main()
