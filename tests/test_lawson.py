"""Simulator.run(method="LAWSON45") against a tight RK45 reference (issue 13, item 2)."""

import numpy as np
import pytest

import sailcore
from sailcore import examples


def _final(sim, method, rtol, t_end):
    sim.set_state(t=0.0, position=np.zeros(3), velocity=np.zeros(3), quaternion=[1.0, 0.0, 0.0, 0.0],
                  omega=np.zeros(3), q=np.zeros(sim.n_modes), qdot=np.zeros(sim.n_modes))
    r = sim.run(t_end, rtol=rtol, atol=rtol * 1e-2, t_eval=np.linspace(0.0, t_end, 5), method=method)
    return r


@pytest.mark.parametrize("tip_force", [False, True])
def test_lawson45_agrees_with_rk45_at_rtol_1e_12_in_fewer_evaluations(tip_force):
    body = examples.boom_cross(n_modes=6, in_plane=True)
    loads = [sailcore.SolarPressure()]
    if tip_force:  # maneuver 2: a follower force at a tip turns the sail
        loads.append(sailcore.PointForce("tip3", [0.0, 0.0, 0.01], follower=True))
    sim = sailcore.Simulator(body, loads=loads)
    t_end = 300.0
    ref = _final(sim, "RK45", 1e-12, t_end)
    rk = _final(sim, "RK45", 1e-8, t_end)
    law = _final(sim, "LAWSON45", 1e-8, t_end)
    err_q = np.max(np.abs(law.q - ref.q)) / np.max(np.abs(ref.q))
    err_att = np.max(np.abs(law.quaternion - ref.quaternion))
    assert err_q <= 1e-6 and err_att <= 1e-6, (err_q, err_att)
    assert law.nfev < rk.nfev
    if tip_force:
        assert np.max(np.abs(ref.omega)) > 1e-5  # the run does rotate


def test_an_unknown_method_names_the_choices():
    sim = sailcore.Simulator(examples.boom_cross(n_modes=3), loads=[sailcore.SolarPressure()])
    with pytest.raises(sailcore.InputError, match="LAWSON45"):
        sim.run(1.0, method="LAWSON")


def test_lawson45_steps_of_a_control_loop_follow_a_tight_run_where_rk45_steps_drift():
    """step(dt, method="LAWSON45"): the loop's fixed steps at n = 20 (modes to 1 Hz) agree with a
    tight adaptive run (the held torque in both) where RK45 steps of 0.1 s are 1e-4 off; the method
    is held like the inputs, kept by a checkpoint, and a bad name is refused naming the field."""
    body = examples.boom_cross(n_modes=20, in_plane=True)
    sim = sailcore.Simulator(body, loads=[sailcore.SolarPressure()])
    sim.set_state(omega=[1e-3, -2e-3, 5e-3], q=np.r_[0.05, np.zeros(19)])
    sim.set_controls(torque=[0.0, 2e-5, 0.0])
    start = sim.checkpoint()
    ref = sailcore.Simulator.restore(start).run(200.0, rtol=1e-12, atol=1e-14, method="LAWSON45", t_eval=[200.0])
    errors = {}
    for method in ("LAWSON45", "RK45"):
        s = sailcore.Simulator.restore(start)
        s.step(0.1, method=method)
        assert s.step_method == method
        for _ in range(1999):
            s.step(0.1)  # the method is held
        scale = np.max(np.abs(ref.q[-1]))
        errors[method] = np.max(np.abs(s.state["q"] - ref.q[-1])) / scale
    assert errors["LAWSON45"] < 1e-9 < 1e-6 < errors["RK45"], errors
    # Simulator(method=...), and a checkpoint keeps the method
    s = sailcore.Simulator(body, loads=[sailcore.SolarPressure()], method="LAWSON45")
    assert s.step_method == "LAWSON45"
    assert sailcore.Simulator.restore(s.checkpoint()).step_method == "LAWSON45"
    with pytest.raises(sailcore.InputError, match="method.*LAWSON45"):
        s.step(0.1, method="lawson")
    assert s.step_method == "LAWSON45" and s.state["t"] == 0.0
    with pytest.raises(sailcore.InputError, match="method"):
        sailcore.Simulator(body, method="RK4")
