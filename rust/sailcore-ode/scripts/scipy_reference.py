"""Reference figures for tests/scipy_counts.rs, from scipy.integrate (RK45, DOP853).

Run: python3 scipy_reference.py  (needs numpy, scipy). Prints, per problem and method, the
accepted steps, rejected attempts, nfev, the first step size, the final state and the
solution at a few t_eval points (solve_ivp, dense output), as Rust literals.
"""
import numpy as np
import scipy
from scipy.integrate import RK45, DOP853, solve_ivp

MU = 0.012277471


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


if __name__ == "__main__":
    main()
