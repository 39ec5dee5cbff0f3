"""An FMU co-simulation step beside Simulator.step, in one process (docs/performance.md, "The FMU"):

    python benches/fmu_dostep.py both 100000      # wall clock, rounds interleaved: ratios
    valgrind --tool=callgrind python benches/fmu_dostep.py step 2000   # (and 12000: the
    valgrind --tool=callgrind python benches/fmu_dostep.py fmpy 2000   #  difference / 10000)

The model is the default sail with 3 modes and no loads (the figure of docs/performance.md's
FMU section; the inputs are the loads); each step is 0.1 s with a new torque held (a
bounded alternating pattern, so long loops stay in range), one Dormand-Prince 5 substep.  ``step``: ``Simulator.step(0.1, torque=u)``; ``fmpy``: FMPy's
``FMU3Slave.setFloat64`` + ``doStep`` (ctypes, Python per call) on the FMU of the same model;
``both``: five interleaved rounds of each and the ratio of the best times.  The body is read
from ``/tmp/sail3.npz`` when it exists (no FE run under valgrind), else built.
"""

import os
import shutil
import sys
import tempfile
import time

import numpy as np

import sailcore
import sailcore.fmu


def model():
    path = "/tmp/sail3.npz"
    body = sailcore.ModalBody.load(path) if os.path.exists(path) else sailcore.default_sail(3)
    return sailcore.Model(body)


def torques(steps):
    return [np.array([0.0, 1e-3 * ((k % 7) - 3), 0.0]) for k in range(steps)]


def time_step(m, us):
    sim = sailcore.Simulator(m)
    start = time.perf_counter()
    for u in us:
        sim.step(0.1, torque=u)
    return (time.perf_counter() - start) / len(us)


def fmpy_slave(m, folder):
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    path = str(sailcore.fmu.build(m, os.path.join(folder, "sail.fmu")))
    md = read_model_description(path)
    unzipped = extract(path, unzipdir=os.path.join(folder, "sail"))
    slave = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    slave.instantiate()
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    vr = {v.name: v.valueReference for v in md.modelVariables}["torque"]
    return slave, vr


def time_fmpy(slave, vr, us, t0):
    t = t0
    start = time.perf_counter()
    for u in us:
        slave.setFloat64([vr], list(u))
        slave.doStep(t, 0.1)
        t += 0.1
    return (time.perf_counter() - start) / len(us), t


def main():
    which = sys.argv[1] if len(sys.argv) > 1 else "both"
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 100_000
    m = model()
    us = torques(steps)
    folder = tempfile.mkdtemp()
    try:
        if which == "step":
            print(f"Simulator.step(0.1, torque=u): {time_step(m, us) * 1e6:.3f} us per step ({steps} steps)")
        elif which == "fmpy":
            slave, vr = fmpy_slave(m, folder)
            print(f"FMPy setFloat64 + doStep(0.1): {time_fmpy(slave, vr, us, 0.0)[0] * 1e6:.3f} us per step ({steps} steps)")
        else:
            slave, vr = fmpy_slave(m, folder)
            best_step = best_fmpy = float("inf")
            t = 0.0
            for _ in range(5):
                best_step = min(best_step, time_step(m, us))
                dt, t = time_fmpy(slave, vr, us, t)
                best_fmpy = min(best_fmpy, dt)
            print(f"Simulator.step(0.1, torque=u), best of 5 x {steps}: {best_step * 1e6:.3f} us per step")
            print(f"FMPy setFloat64 + doStep(0.1), best of 5 x {steps}: {best_fmpy * 1e6:.3f} us per step")
            print(f"ratio FMPy doStep / Simulator.step: {best_fmpy / best_step:.3f}")
    finally:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
