"""Ctrl-C stops long work within a fraction of a second and keeps what was done; a failed
step keeps neither its state nor its new inputs; large deformations warn."""

import os
import subprocess
import time
import warnings

import numpy as np
import pytest

import sailcore
from sailcore import examples


def _ctrl_c_after(seconds):
    """SIGINT from outside the interpreter, as a terminal's Ctrl-C comes (a Python thread
    could not run while a long step holds the GIL)."""
    return subprocess.Popen(["sh", "-c", f"sleep {seconds}; kill -INT {os.getpid()}"])


@pytest.fixture(autouse=True)
def python_handles_ctrl_c():
    """Python's own SIGINT handler (KeyboardInterrupt), whatever the process inherited: a
    shell's background job (CI started with `&`, nohup) hands its children SIGINT ignored,
    and Python then leaves it ignored, so no Ctrl-C would ever arrive."""
    import signal

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.fixture(scope="module")
def model():
    body = examples.boom_cross(n_elements=4, n_modes=3)
    return sailcore.Model(body, loads=[sailcore.SolarPressure()])


def test_ctrl_c_stops_a_run_and_keeps_its_samples(model):
    sim = sailcore.Simulator(model)
    timer = _ctrl_c_after(0.3)
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt) as info:
        sim.run(1e9, rtol=1e-12, atol=1e-14)  # hours of work
    elapsed = time.perf_counter() - t0
    timer.wait()
    assert elapsed < 0.3 + 1.0, elapsed
    err = info.value
    assert 0.0 < err.t == sim.state["t"] < 1e9
    assert err.result.t[-1] == err.t and len(err.result) > 10
    sim.run(err.t + 1.0)  # the simulator goes on from there


def test_ctrl_c_stops_a_long_step_and_leaves_the_state(model):
    sim = sailcore.Simulator(model)
    before = sim.state
    timer = _ctrl_c_after(0.3)
    with pytest.raises(KeyboardInterrupt):
        sim.step(0.1, substeps=10**7)
    timer.wait()
    after = sim.state
    assert all(np.array_equal(before[k], after[k]) for k in before)


def test_ctrl_c_stops_a_batch(model):
    sim = sailcore.Simulator(model)
    timer = _ctrl_c_after(0.3)
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt) as info:
        sailcore.run_batch(sim, [{"q": [0.01 * i, 0, 0]} for i in range(4)], 1e9, rtol=1e-12, atol=1e-14, n_threads=2)
    timer.wait()
    assert time.perf_counter() - t0 < 0.3 + 1.0
    results = info.value.results
    assert len(results) == 4 and sum(len(r) for r in results) > 0  # the samples made so far
    assert all(r.t[-1] < 1e9 for r in results if len(r))


def test_ctrl_c_stops_the_structural_analysis():
    timer = _ctrl_c_after(0.2)
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        sailcore.SquareSail(film_divisions=24).analyze(n_modes=20)  # several seconds of work
    timer.wait()
    assert time.perf_counter() - t0 < 0.2 + 1.5


def test_a_failed_step_keeps_neither_its_state_nor_its_new_inputs(model):
    sim = sailcore.Simulator(model)
    sim.set_controls(torque=[0.0, 0.1, 0.0])
    before = sim.state
    with pytest.raises(ValueError, match="substeps"):
        sim.step(0.1, substeps=0, torque=[0.0, 5.0, 0.0])
    with pytest.raises(ValueError, match="dt"):
        sim.step(-0.1, torque=[0.0, 5.0, 0.0])
    assert np.array_equal(sim.controls["torque"], [0.0, 0.1, 0.0])
    assert all(np.array_equal(before[k], sim.state[k]) for k in before)
    sim.step(0.1, torque=[0.0, 0.2, 0.0])  # a good step holds its input
    assert np.array_equal(sim.controls["torque"], [0.0, 0.2, 0.0])


def test_large_deformation_warns_once_naming_the_formulation():
    """A cantilever spun above its first frequency: the conventional model diverges (no
    geometric stiffening) and warns; the foreshortening model stays small and does not."""
    body = examples.cantilever_beam(n_elements=10, n_modes=1, bending="y")  # Ω ≈ 3.5 rad/s
    spin = dict(prescribed_omega=lambda t: (0.0, 0.0, 5.0), prescribed_omega_dot=lambda t: (0.0, 0.0, 0.0))
    sim = sailcore.Simulator(body, formulation="conventional", **spin)
    sim.set_state(q=[1e-3])
    with pytest.warns(RuntimeWarning, match="conventional"):
        r = sim.run(3.0)
    assert np.max(np.abs(r.probe("tip"))) > 0.5  # 5 % of the 10 m beam
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim.run(3.1)  # once per simulator
    stiff = sailcore.Simulator(body, formulation="foreshortening", **spin)
    stiff.set_state(q=[1e-3])
    # issue 21: the foreshortening run stays small, but a spin above the first frequency is
    # outside the modes' range for it too: it warns about the spin, not a large deformation.
    with pytest.warns(RuntimeWarning) as caught:
        r = stiff.run(3.0)
    assert [str(w.message)[:26] for w in caught] == ["the body spins at up to 5 "]
    assert np.max(np.abs(r.probe("tip"))) < 0.05
