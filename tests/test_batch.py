"""sailcore.run_batch: many runs of one model in parallel in Rust."""

import pickle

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


def test_run_options_are_checked_once_naming_the_keyword_and_pickle():
    from sailcore import _core

    opts = _core.RunOptions(rtol=1e-8, atol=1e-11, t_eval=[0.0, 1.0, 2.5], max_step=0.5, first_step=1e-3, max_steps=77,
                            method="DOP853")
    fields = ("rtol", "atol", "max_step", "first_step", "max_steps", "method")
    assert [getattr(opts, k) for k in fields] == [1e-8, 1e-11, 0.5, 1e-3, 77, "DOP853"]
    assert opts.t_eval.tolist() == [0.0, 1.0, 2.5]
    default = _core.RunOptions()
    assert [getattr(default, k) for k in fields] == [1e-6, 1e-9, None, None, None, "RK45"] and default.t_eval is None
    back = pickle.loads(pickle.dumps(opts))
    assert [getattr(back, k) for k in fields] == [getattr(opts, k) for k in fields]
    assert back.t_eval.tolist() == opts.t_eval.tolist()
    with pytest.raises(AttributeError):
        opts.rtol = 1.0  # frozen
    for kw, name in (({"rtol": 0.0}, "rtol"), ({"atol": float("nan")}, "atol"), ({"max_steps": 0}, "max_steps"),
                     ({"method": "rk4"}, "method"), ({"t_eval": [[0.0, 1.0]]}, "t_eval")):
        with pytest.raises(sailcore.InputError, match=f"^invalid {name}: "):
            _core.RunOptions(**kw)
    # The same keywords through Simulator.run, run_batch and sweep are read by this one object.
    with pytest.raises(sailcore.InputError, match="^invalid atol: "):
        sailcore.sweep([sailcore.sweeps.Case(examples.skewed_cross(), t_end=1.0)], atol=-1.0)
    with pytest.raises(TypeError, match="^invalid max_steps: "):
        sailcore.run_batch(examples.skewed_cross(), [{}], 1.0, max_steps=2.0)


def test_a_batch_without_a_simulator_runs_each_run_on_its_model(body):
    from sailcore import _core

    a = sailcore.Model(body, loads=(sailcore.SolarPressure(),))
    b = sailcore.Model(examples.skewed_cross(2, 4, 10.0), formulation="conventional")
    opts = _core.RunOptions(rtol=1e-8, atol=1e-10, t_eval=[0.0, 5.0, 10.0])
    out = _core.run_batch(None, [{"q": [0.01, 0.0, 0.0]}, {"omega": [0.0, 1e-3, 0.0]}], 10.0, opts, models=[a, b])
    for tr, model, state in zip(out, (a, b), ({"q": [0.01, 0.0, 0.0]}, {"omega": [0.0, 1e-3, 0.0]})):
        alone = sailcore.Simulator(model)
        alone.set_state(**state)
        ref = alone.run(10.0, rtol=1e-8, atol=1e-10, t_eval=[0.0, 5.0, 10.0])
        for k in ("t", "position", "velocity", "quaternion", "omega", "q", "qdot", "energy", "angular_momentum"):
            assert np.array_equal(getattr(tr, k), getattr(ref, k)), k
    with pytest.raises(sailcore.InputError, match=r"models\[1\]: expected a sailcore.Model \(no simulator given\)") as e:
        _core.run_batch(None, [{}, {}], 1.0, models=[a, None])
    assert e.value.index == 1
    with pytest.raises(sailcore.InputError, match="invalid models: "):
        _core.run_batch(None, [{}], 1.0)
    with pytest.raises(sailcore.InputError, match="invalid models: expected 2 entries"):
        _core.run_batch(None, [{}, {}], 1.0, models=[a])
    assert _core.run_batch(None, [], 1.0, models=[]) == []
