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
