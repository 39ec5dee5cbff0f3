"""The nonlinear reduced body's static path against the FE's own statics (docs/validation.md
§12.2): hub fixed, uniform pressure at five levels, tip-1 deflection and stretching of the
reduced equilibrium g(q) = Ψ(q)ᵀ F (solved in NumPy from the body's arrays) against
``SquareSail.analyze(λ p, reference="loaded")``.

    python benches/nonlinear_static_path.py [tiny|coarse|default] [--patterns loads|modal]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import sailcore

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from nonlinear_vs_full import MESHES  # noqa: E402
from test_nonlinear import displacement, rom_static  # noqa: E402

P = sailcore.PAPER_PRESSURE


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mesh", nargs="?", default="default", choices=sorted(MESHES))
    ap.add_argument("--patterns", default="loads", choices=("loads", "modal"))
    args = ap.parse_args()
    sail = sailcore.SquareSail(**MESHES[args.mesh])
    loads = [sailcore.SolarPressure(P), sailcore.PointForce("tip3", (0, 0, 0.01), follower=True)]
    cpu = time.process_time()
    body = sail.nonlinear_body(3, loads, patterns=args.patterns)
    print(f"{args.mesh}: {body}, fit {time.process_time() - cpu:.1f} CPU s")
    tip = body.probes["tip1"]
    flat = sail.analyze(0.0, 1).body.nodes[tip]
    for lam in (0.2, 0.5, 1.0, 1.5, 2.0):
        fe = sail.analyze(lam * P, 1, reference="loaded").body.nodes[tip] - flat
        u = displacement(body, tip, rom_static(body, lam * P))
        F = lam * P * body.area[:, None] * body.normals
        u_lin = body.modes[tip] @ (np.einsum("iak,ia->k", body.modes, F) / body.omega**2)
        print(f"λ = {lam}: FE u_z {fe[2]:.5f} m, reduced {u[2]:.5f} m ({100 * (u[2] - fe[2]) / fe[2]:+.2f} %), "
              f"linear {100 * (u_lin[2] - fe[2]) / fe[2]:+.1f} %; u_x FE {1e3 * fe[0]:.3f} mm, reduced {1e3 * u[0]:.3f} mm "
              f"({100 * (u[0] - fe[0]) / fe[0]:+.1f} %)")


if __name__ == "__main__":
    main()
