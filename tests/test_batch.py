"""sailcore.run_batch: many runs of one model in parallel in Rust."""

import numpy as np
import pytest

import sailcore
from sailcore import examples


@pytest.fixture(scope="module")
def body():
    return examples.boom_cross(n_elements=4, n_modes=3)


def _initial_states(sim, count):
    return [{"q": [0.02 * i, 0.0, -0.01 * i], "omega": [0.0, 0.0, 1e-3 * i]} for i in range(count)]


def test_batch_equals_serial_runs_in_order_whatever_the_thread_count(body):
    sim = sailcore.Simulator(body, loads=[sailcore.SolarPressure()])
    states = _initial_states(sim, 5)
    t_eval = np.linspace(0.0, 40.0, 9)
    serial = []
    for st in states:
        one = sailcore.Simulator(body, loads=[sailcore.SolarPressure()])
        one.set_state(**st)
        serial.append(one.run(40.0, rtol=1e-8, atol=1e-10, t_eval=t_eval))
    for n_threads in (1, 2, None):
        out = sailcore.run_batch(sim, states, 40.0, rtol=1e-8, atol=1e-10, t_eval=t_eval, n_threads=n_threads)
        assert len(out) == len(states)
        for a, b in zip(out, serial):
            assert np.array_equal(a.t, b.t) and np.array_equal(a.q, b.q) and np.array_equal(a.position, b.position)
            assert np.array_equal(a.probe("tip1"), b.probe("tip1")) and a.nfev == b.nfev
    assert sim.state["t"] == 0.0 and not np.any(sim.state["q"]), "the template simulator is untouched"


def test_state_vectors_per_run_end_times_and_controls(body):
    sim = sailcore.Simulator(body)
    dim = 13 + 2 * sim.n_modes
    y0 = np.zeros((3, dim))
    y0[:, 3] = 1.0
    torques = [[0.0, 0.0, 0.1 * i] for i in range(3)]
    out = sailcore.run_batch(sim, y0, [10.0, 20.0, 30.0], t_eval=None,
                             controls=[{"torque": tq} for tq in torques])
    assert [r.t[-1] for r in out] == [10.0, 20.0, 30.0]
    assert out[0].omega[-1, 2] == 0.0 and out[2].omega[-1, 2] > out[1].omega[-1, 2] > 0.0
    # Built from a body with simulator options.
    out = sailcore.run_batch(body, y0[:1], 5.0, formulation="conventional", loads=[sailcore.SolarPressure()])
    assert out[0].formulation == "conventional" and out[0].velocity[-1, 2] != 0.0


def test_bad_input_is_rejected_and_names_the_run(body):
    sim = sailcore.Simulator(body)
    with pytest.raises(ValueError, match="initial_states"):
        sailcore.run_batch(sim, np.zeros((2, 5)), 1.0)
    with pytest.raises(ValueError, match=r"initial_states\[1\]"):
        sailcore.run_batch(sim, [{"q": [0, 0, 0]}, {"q": [1.0]}], 1.0)
    with pytest.raises(ValueError, match="t_end") as info:
        sailcore.run_batch(sim, [{}, {"t": 2.0}], 1.0)
    assert info.value.index == 1
    with pytest.raises(ValueError, match="controls"):
        sailcore.run_batch(sim, [{}, {}], 1.0, controls=[{}])
    with pytest.raises(TypeError, match="simulator_or_body"):
        sailcore.run_batch("sail", [{}], 1.0)
    prescribed = sailcore.Simulator(body, prescribed_omega=lambda t: [0.0, 0.0, 0.01])
    with pytest.raises(ValueError, match="prescribed"):
        sailcore.run_batch(prescribed, [{}], 1.0)


def test_a_failing_run_raises_after_the_batch_with_every_result(body):
    sim = sailcore.Simulator(body)
    with pytest.raises(sailcore.IntegrationError) as info:
        sailcore.run_batch(sim, [{}, {"omega": [0.0, 0.0, 0.1]}], 100.0, max_steps=3)
    err = info.value
    assert err.index in (0, 1) and len(err.results) == 2 and err.result is err.results[err.index]


def test_method_dop853_gives_the_rk45_answer_in_fewer_evaluations(body):
    sim = sailcore.Simulator(body, loads=[sailcore.SolarPressure()])
    states = [{"q": [0.05, 0.0, 0.0]}]
    rk45, = sailcore.run_batch(sim, states, 100.0, rtol=1e-10, atol=1e-12, t_eval=[100.0])
    dop, = sailcore.run_batch(sim, states, 100.0, rtol=1e-10, atol=1e-12, t_eval=[100.0], method="DOP853")
    assert np.allclose(dop.q, rk45.q, rtol=1e-7, atol=1e-9) and dop.nfev < rk45.nfev
    with pytest.raises(ValueError, match="method"):
        sailcore.run_batch(sim, states, 1.0, method="LSODA")
    with pytest.raises(ValueError, match="method"):
        sim.run(1.0, method="rk45")
