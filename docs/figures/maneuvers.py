"""Regenerate the figures and the measured values of docs/maneuvers.md.

    python docs/figures/maneuvers.py            # on the scenarios' body (default_sail)
    python docs/figures/maneuvers.py --body B.npz

Runs each shipped maneuver as ``sailcore run`` does (a fresh process, so the CPU time is
that of the whole command: imports, body, runs, files) and prints the numbers the document
quotes, in Markdown.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import sailcore
from sailcore.plotting import hub_angle, hub_angular_velocity, hub_displacement, hub_velocity
from sailcore.scenario import load_scenario

HERE = Path(__file__).resolve().parent
EXAMPLES_DIR = HERE.parents[1] / "examples"
TABLE2_IYY = 1.92267e5  # kg m², Table 2


class _Loaded:
    """A Result-like view of one variant of a saved RunSet (.npz)."""

    def __init__(self, f, key):
        for name in ("t", "position", "velocity", "quaternion", "omega", "q"):
            setattr(self, name, f[f"{key}/{name}"])
        self._f, self._key = f, key
        self.nsteps = int(f[f"{key}/nsteps"])
        self.cpu = float(f[f"{key}/cpu_seconds"])

    def probe(self, name):
        return self._f[f"{self._key}/probe_{name}"]


def cli(args):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "sailcore", *map(str, args)], capture_output=True, text=True)
    wall = time.perf_counter() - wall
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode:
        sys.exit(out.stderr)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return out.stdout, cpu, wall


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--body", help="saved ModalBody (.npz) instead of the scenarios' body")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp())
    body_path = Path(args.body) if args.body else tmp / "sail.npz"
    if not args.body:
        stdout, cpu, wall = cli(["modes", "--out", body_path])
        print(f"`sailcore modes`: {cpu:.2f} s CPU, {wall:.2f} s wall\n\n```\n{stdout.strip()}\n```\n")
    body = sailcore.ModalBody.load(body_path)
    m, c = body.total_mass, body.center_of_mass
    iyy_o = body.inertia[1, 1]
    iyy_c = iyy_o - m * (c[0] ** 2 + c[2] ** 2)
    area = body.area.sum()
    print(f"body: {m:.2f} kg, c = ({c[0]:.3g}, {c[1]:.3g}, {c[2]:.5g}) m, I_yy(O) = {iyy_o:.6g}, "
          f"I_yy(CM) = {iyy_c:.6g} kg m², area {area:.1f} m², modes {np.round(body.frequencies_hz, 6)} Hz\n")
    fe_table = tmp / "long_term_fe.toml"
    fe_table.write_text((EXAMPLES_DIR / "long_term.toml").read_text().replace(
        'stiffness_table = "paper_table_3_relative"', 'stiffness_table = "fe"'))
    for name, path in (("translational", EXAMPLES_DIR / "translational.toml"),
                       ("rotational", EXAMPLES_DIR / "rotational.toml"),
                       ("long_term", EXAMPLES_DIR / "long_term.toml"),
                       ("long_term_fe", fe_table)):
        sc = load_scenario(path)
        out = tmp / f"{name}.npz"
        run_args = ["run", path, "--out", out]
        if name != "long_term_fe":
            run_args += ["--plot", HERE / f"{name}.png"]
        if args.body:
            run_args += ["--body", body_path]
        stdout, cpu, wall = cli(run_args)
        print(f"## {name}\n\n`sailcore run {path.name} --out --plot`: {cpu:.2f} s CPU, {wall:.2f} s wall "
              f"(whole process)\n\n```\n{stdout.strip()}\n```\n")
        with np.load(out) as f:
            runs = {str(k): _Loaded(f, str(k)) for k in f["variants"]}
            print("| variant | run CPU (s) | steps | hub end | hub rate end | peak tip1 u_x (mm) | peak tip1 u_z (m) |")
            print("|---|---|---|---|---|---|---|")
            for key, r in runs.items():
                u = r.probe("tip1")
                if sc.kind == "translational":
                    hub, rate = f"{hub_displacement(r)[-1]:.5g} m", f"{hub_velocity(r)[-1]:.5g} m/s"
                else:
                    hub = f"{np.degrees(hub_angle(r, 'y')[-1]):.5g} deg"
                    rate = f"{np.degrees(hub_angular_velocity(r, 'y')[-1]):.5g} deg/s"
                print(f"| {key} | {r.cpu:.4f} | {r.nsteps} | {hub} | {rate} | {1e3 * np.min(u[:, 0]):.4g} .. "
                      f"{1e3 * np.max(u[:, 0]):.4g} | {np.min(u[:, 2]):.4g} .. {np.max(u[:, 2]):.4g} |")
            r = next(iter(runs.values()))
            t = r.t
            if name == "translational":
                force = 9.12e-6 * area
                rigid = force * t**2 / (2 * m)
                dev = hub_displacement(r) - rigid
                print(f"\nrigid: F = {force:.5g} N, F t²/2m at {t[-1]:g} s = {rigid[-1]:.5g} m; hub - rigid in "
                      f"[{dev.min():.4g}, {dev.max():.4g}] m ({100 * np.max(np.abs(dev)) / rigid[-1]:.3g} % of the end value)")
            else:
                L = -body.nodes[body.probes["tip3"], 0]
                th = hub_angle(r, "y")
                for label, iyy in (("Table 2 I_yy", TABLE2_IYY), ("body I_yy about CM", iyy_c)):
                    rigid = 0.01 * L * t**2 / (2 * iyy)
                    k = np.searchsorted(t, 100.0)
                    print(f"\nrigid ({label} = {iyy:.6g}): τ t²/2I at 100 s = {np.degrees(rigid[k]):.5g} deg "
                          f"(sim {np.degrees(th[k]):.5g}), at {t[-1]:g} s = {np.degrees(rigid[-1]):.5g} deg "
                          f"(sim {np.degrees(th[-1]):.5g})")
                    if name.startswith("long_term"):  # torque ∝ cos θ (Eq. 54): a rigid pendulum
                        from scipy.integrate import solve_ivp

                        a = 0.01 * L / iyy
                        sol = solve_ivp(lambda _, y: [y[1], a * np.cos(y[0])], (0, t[-1]), [0.0, 0.0], rtol=1e-10)
                        print(f"  rigid with torque τ cos θ: {np.degrees(sol.y[0, -1]):.5g} deg at {t[-1]:g} s")
            if name.startswith("long_term"):
                o, v = runs["foreshortening"], runs["foreshortening_revised"]
                du = v.probe("tip1") - o.probe("tip1")
                print(f"\nrevised - original: Δθ end {np.degrees(hub_angle(v, 'y')[-1] - hub_angle(o, 'y')[-1]):.4g} deg, "
                      f"max |Δu_z| {np.max(np.abs(du[:, 2])):.4g} m (peak |u_z| {np.max(np.abs(o.probe('tip1')[:, 2])):.4g}), "
                      f"max |Δu_x| {1e3 * np.max(np.abs(du[:, 0])):.4g} mm; cos α at end {np.cos(hub_angle(o, 'y')[-1]):.3f}")
        print()


if __name__ == "__main__":
    main()
