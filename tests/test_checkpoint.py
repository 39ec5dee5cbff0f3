"""Checkpoints resume bit for bit (held inputs included); models, bodies and loads pickle;
one simulator used from two threads at once raises a clear error."""

import pickle
import threading
import time

import numpy as np
import pytest

import sailcore
from sailcore import examples


def _model():
    body = examples.boom_cross(n_elements=4, n_modes=3)
    f = body.frequencies_hz
    table = sailcore.StiffnessTable([0.0, 1.0], [f[:2], 1.05 * f[:2]])
    loads = [sailcore.SolarPressure(), sailcore.PointForce("tip3", (0.0, 0.0, 0.01), follower=True)]
    return sailcore.Model(body, loads=loads, stiffness_table=table)


def test_model_body_and_loads_pickle_to_equal_objects():
    model = _model()
    again = pickle.loads(pickle.dumps(model))
    assert again.formulation == model.formulation and again.loads == model.loads
    for key in ("nodes", "mass", "modes", "rotations", "omega", "area", "normals", "parents"):
        assert np.array_equal(getattr(again.body, key), getattr(model.body, key)), key
    assert again.body.probes == model.body.probes
    assert np.array_equal(again.stiffness_table.frequencies_hz, model.stiffness_table.frequencies_hz)
    a, b = sailcore.Simulator(model), sailcore.Simulator(again)
    assert np.array_equal(a.run(30.0, t_eval=[30.0]).q, b.run(30.0, t_eval=[30.0]).q)


def test_a_checkpoint_resumes_bit_for_bit_with_its_held_inputs():
    model = _model()
    sim = sailcore.Simulator(model)
    sim.set_state(q=[0.02, -0.01, 0.005], omega=[0.0, 1e-3, 0.0])
    sim.run(40.0, rtol=1e-9, atol=1e-12)
    sim.step(0.5, force=[0.1, 0.0, 0.0], torque=[0.0, 0.3, 0.0], modal_force=[0.0, 1e-3, 0.0])
    snap = pickle.loads(pickle.dumps(sim.checkpoint()))  # through a file, as a long job would
    # Go on: the original, a fresh simulator of the unpickled model, and a restored one.
    fresh = sailcore.Simulator.restore(snap)
    other = sailcore.Simulator(model)
    other.restore(snap)
    outs = []
    for s in (sim, fresh, other):
        for _ in range(20):
            s.step(0.25)
        r = s.run(s.state["t"] + 30.0, rtol=1e-9, atol=1e-12)
        outs.append((s.state, r))
    (st0, r0) = outs[0]
    for st, r in outs[1:]:
        for key in st0:
            assert np.array_equal(st[key], st0[key]), key
        assert np.array_equal(r.q, r0.q) and np.array_equal(r.t, r0.t)
    assert np.array_equal(fresh.controls["torque"], [0.0, 0.3, 0.0])  # the held inputs came along
    # A state rebuilt through set_state alone loses the held inputs: the checkpoint's reason.
    rebuilt = sailcore.Simulator(model)
    rebuilt.set_state(**{k: v for k, v in snap_state(snap, model).items()})
    assert not np.array_equal(rebuilt.controls["torque"], fresh.controls["torque"])


def snap_state(snap, model):
    y = np.asarray(snap.state)
    out = {k: y[a:b] for k, (a, b) in model.state_layout.items()}
    out["t"] = snap.t
    return out


def test_restore_refuses_another_kind_of_model():
    snap = sailcore.Simulator(_model()).checkpoint()
    other = sailcore.Simulator(examples.boom_cross(n_elements=4, n_modes=2))
    with pytest.raises(ValueError, match="checkpoint"):
        other.restore(snap)
    with pytest.raises(TypeError, match="Checkpoint"):
        other.restore({"t": 0.0})


def test_one_simulator_from_two_threads_raises_a_clear_error():
    sim = sailcore.Simulator(examples.boom_cross(n_elements=4, n_modes=3), loads=[sailcore.SolarPressure()])
    errors, worker_errors, done = [], [], threading.Event()

    def long_run():
        try:
            sim.run(5.0e4, rtol=1e-12, atol=1e-14, t_eval=[5.0e4])
        except Exception as e:  # noqa: BLE001 - reported below
            worker_errors.append(e)
        finally:
            done.set()

    worker = threading.Thread(target=long_run)
    worker.start()
    time.sleep(0.05)  # let the worker take the simulator first
    seen = False
    while not done.is_set():
        try:
            sim.state
        except sailcore.SailcoreError as e:
            errors.append(str(e))
            seen = True
            break
    worker.join()
    assert not worker_errors, worker_errors
    assert seen, "the second thread got in while the first ran"
    assert "another thread" in errors[0]
    sim.state  # free again afterwards
