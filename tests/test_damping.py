"""Modal damping (a Simulator option, in scenarios, batch runs and pickles): the closed-form
decay of one damped mode, checked through the whole Python path."""

import pickle

import numpy as np
import pytest

import sailcore
from sailcore import examples
from sailcore.scenario import ScenarioError, parse_scenario


def test_one_damped_mode_decays_as_the_closed_form():
    body = examples.cantilever_beam(n_elements=10, n_modes=1)
    w, zeta, q0 = float(body.omega[0]), 0.05, 0.2
    still = dict(prescribed_omega=lambda t: (0.0, 0.0, 0.0), prescribed_omega_dot=lambda t: (0.0, 0.0, 0.0))
    sim = sailcore.Simulator(body, damping=zeta, **still)
    sim.set_state(q=[q0])
    t = np.linspace(0.0, 10.0, 21)
    r = sim.run(10.0, rtol=1e-11, atol=1e-13, t_eval=t)
    wd = w * np.sqrt(1 - zeta**2)
    exact = q0 * np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))
    np.testing.assert_allclose(r.q[:, 0], exact, atol=1e-9)
    assert np.array_equal(sim.model.damping, [zeta])


def test_damping_in_batch_runs_pickles_and_scenarios():
    body = examples.boom_cross(n_elements=4, n_modes=3)
    ratios = [0.01, 0.02, 0.03]
    sim = sailcore.Simulator(body, loads=[sailcore.SolarPressure()], damping=ratios)
    free = sailcore.Simulator(body, loads=[sailcore.SolarPressure()])
    r = sim.run(300.0, t_eval=[300.0])
    assert np.linalg.norm(r.qdot) < np.linalg.norm(free.run(300.0, t_eval=[300.0]).qdot)  # energy leaves the modes
    again = pickle.loads(pickle.dumps(sim.model))
    assert np.array_equal(again.damping, ratios)
    (b,) = sailcore.run_batch(sailcore.Simulator(again), [{}], 300.0, t_eval=[300.0])
    assert np.array_equal(b.q, r.q)  # the batch runs the damped model, bit for bit
    with pytest.raises(ValueError, match="damping"):
        sailcore.Simulator(body, damping=[0.1, 0.2])
    with pytest.raises(ValueError, match="damping"):
        sailcore.Simulator(body, damping=-0.1)
    base = {"name": "d", "body": {"kind": "boom_cross", "n_modes": 3, "parameters": {"n_elements": 4}},
            "loads": [{"type": "solar_pressure"}], "integrator": {"t_end": 300.0}, "output": {"dt": 300.0}}
    sc = parse_scenario(dict(base, model={"damping": ratios}))
    run = sc.run(body)
    assert np.allclose(next(iter(run.results.values())).q[-1], r.q[-1], rtol=1e-5, atol=1e-9)
    with pytest.raises(ScenarioError, match=r"^model.damping"):
        parse_scenario(dict(base, model={"damping": "yes"}))
    with pytest.raises(ScenarioError, match=r"^model.damping"):
        parse_scenario(dict(base, model={"damping": [0.1, 0.2]})).run(body)
