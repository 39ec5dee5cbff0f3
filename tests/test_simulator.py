"""The Python Simulator API: state, controls, errors, results, files."""

import numpy as np
import pytest

import sailcore
from sailcore import examples

from bodies import arrays


@pytest.fixture(scope="module")
def body():
    return examples.boom_cross(n_elements=4, n_modes=3)


def test_state_round_trip_and_partial_updates(body):
    sim = sailcore.Simulator(body)
    st = sim.state
    assert st["t"] == 0.0 and np.allclose(st["quaternion"], [1, 0, 0, 0]) and not np.any(st["q"])
    sim.set_state(omega=[0.0, 0.0, 0.01], q=[0.1, 0.0, 0.0], quaternion=[2.0, 0.0, 0.0, 0.0])
    st = sim.state
    assert np.allclose(st["omega"], [0, 0, 0.01]) and st["q"][0] == 0.1
    assert np.allclose(st["quaternion"], [1, 0, 0, 0]), "quaternion normalised"
    assert np.allclose(st["position"], 0.0), "untouched fields keep their values"


def test_bad_input_names_the_field(body):
    sim = sailcore.Simulator(body)
    with pytest.raises(ValueError, match="q"):
        sim.set_state(q=[1.0])
    with pytest.raises(TypeError, match="spin"):
        sim.set_state(spin=1.0)
    with pytest.raises(ValueError, match="rtol"):
        sim.run(1.0, rtol=-1.0)
    with pytest.raises(ValueError, match="formulation"):
        sailcore.Simulator(body, formulation="linear")
    with pytest.raises(ValueError, match="probe"):
        sailcore.Simulator(body, loads=[sailcore.PointForce("tip9", (0, 0, 1))])
    with pytest.raises(ValueError, match="t_eval"):
        sim.run(1.0, t_eval=[0.5, 2.0])
    assert sim.state["t"] == 0.0, "a rejected call loses nothing"


def test_run_lands_on_t_end_and_continues_from_the_final_state(body):
    sim = sailcore.Simulator(body, loads=[sailcore.SolarPressure()])
    a = sim.run(50.0, t_eval=[0.0, 25.0, 50.0])
    assert a.t.tolist() == [0.0, 25.0, 50.0] and sim.state["t"] == 50.0
    b = sim.run(100.0)
    assert b.t[0] == 50.0 and b.t[-1] == 100.0
    one = sailcore.Simulator(body, loads=[sailcore.SolarPressure()]).run(100.0, t_eval=[100.0])
    assert np.allclose(b.position[-1], one.position[-1], rtol=1e-5, atol=1e-9)
    assert b.nfev > 0 and b.nsteps > 0 and len(b) == len(b.t)


def test_modal_body_validation_and_file_round_trip(body, tmp_path):
    d = arrays(examples.boom_cross(n_elements=4, n_modes=2))
    with pytest.raises(ValueError, match="mass"):
        sailcore.ModalBody(d["nodes"], d["mass"][:-1], d["modes"], d["omega"])
    with pytest.raises(ValueError, match="modes"):
        sailcore.ModalBody(d["nodes"], d["mass"], 2.0 * d["modes"], d["omega"])
    scaled = sailcore.ModalBody(d["nodes"], d["mass"], 2.0 * d["modes"], d["omega"], normalize=True)
    assert np.allclose(scaled.modal_mass, np.eye(2), atol=1e-12)
    line = np.column_stack([np.arange(5.0), np.zeros(5), np.zeros(5)])
    beam = sailcore.ModalBody(line, np.ones(5), np.zeros((5, 3, 0)), np.zeros(0), parents=np.arange(-1, 4))  # valid: a prescribed spin-up needs no rigid inertia
    with pytest.raises(ValueError, match="one line"):
        sailcore.Simulator(beam)  # free rigid motion does
    sailcore.Simulator(beam, prescribed_omega=lambda t: (0.0, 0.0, 0.1))
    path = tmp_path / "body.npz"
    body.save(path)
    again = sailcore.ModalBody.load(path)
    assert again.probes == body.probes
    assert np.array_equal(again.modes, body.modes) and np.array_equal(again.parents, body.parents)
    assert np.isclose(again.total_mass, body.total_mass)


def test_result_files(body, tmp_path):
    r = sailcore.Simulator(body, loads=[sailcore.SolarPressure()]).run(10.0, t_eval=np.linspace(0, 10, 11))
    r.save(tmp_path / "r.npz")
    back = sailcore.Result.load(tmp_path / "r.npz")
    assert isinstance(back, sailcore.Result) and back.probe_names == r.probe_names
    assert np.array_equal(back.probe("tip1"), r.probe("tip1"))
    assert (back.nfev, back.nsteps, back.formulation) == (r.nfev, r.nsteps, r.formulation)
    r.save(tmp_path / "r.csv")
    with pytest.raises(ValueError, match="only .npz"):
        sailcore.Result.load(tmp_path / "r.csv")
    table = np.loadtxt(tmp_path / "r.csv", delimiter=",", skiprows=1)
    assert table.shape[0] == 11 and np.allclose(table[:, 0], r.t)
    with pytest.raises(ValueError, match="probe"):
        r.probe("nope")


def test_mass_properties(body):
    m = body.mass[:, None]
    assert np.isclose(body.total_mass, body.mass.sum())
    assert np.allclose(body.center_of_mass, (m * body.nodes).sum(0) / body.mass.sum())
    r = body.nodes
    j = sum(mi * (ri @ ri * np.eye(3) - np.outer(ri, ri)) for mi, ri in zip(body.mass, r))
    assert np.allclose(body.inertia, j)


def test_integration_failure_keeps_the_partial_result(body):
    sim = sailcore.Simulator(body, loads=[sailcore.SolarPressure()])
    with pytest.raises(sailcore.IntegrationError) as info:
        sim.run(1000.0, max_steps=3)
    err = info.value
    assert 0.0 < err.t < 1000.0 and sim.state["t"] == err.t
    assert err.result.t[-1] == err.t and len(err.result) >= 2


def test_prescribed_omega_drives_only_q(body):
    # Spin about x excites the out-of-plane modes through the Coriolis/centrifugal terms.
    sim = sailcore.Simulator(body, prescribed_omega=lambda t: (0.01 * min(t, 10.0) / 10.0, 0.0, 0.0))
    r = sim.run(40.0, t_eval=np.linspace(0, 40, 41))
    assert np.allclose(r.position, 0.0) and np.allclose(r.velocity, 0.0)
    assert np.allclose(r.omega[-1], [0.01, 0, 0])
    assert np.max(np.abs(r.q)) > 0.0

    def broken(t):
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        sailcore.Simulator(body, prescribed_omega=broken)


def test_step_is_fixed_and_holds_controls(body):
    sim = sailcore.Simulator(body)
    for _ in range(10):
        sim.step(0.5, force=(0.0, 0.0, 1.0))
    st = sim.state
    assert np.isclose(st["t"], 5.0)
    # A force at O along z: the centre of mass moves rigidly, p = F t.
    inv = sim.invariants()
    assert np.allclose(inv["linear_momentum"], [0, 0, 5.0], rtol=1e-9, atol=1e-9)


def test_prescribed_translation_moves_o_and_loads_the_modes(body):
    acc = (0.0, 0.0, 1e-3)
    sim = sailcore.Simulator(body, prescribed_omega=lambda t: (0.0, 0.0, 0.0), prescribed_acceleration=lambda t: acc)
    r = sim.run(100.0, t_eval=[0.0, 50.0, 100.0], rtol=1e-10, atol=1e-12)
    assert np.allclose(r.position[:, 2], 0.5e-3 * r.t**2, rtol=1e-9, atol=1e-12)
    # The inertial load −m a on the hub-fixed modes deflects the tips (against +z).
    assert r.probe("tip1")[-1, 2] < 0.0
    with pytest.raises(ValueError, match="prescribed_omega"):
        sailcore.Simulator(body, prescribed_acceleration=lambda t: acc)


def test_solar_point_force_scales_with_the_pressure_law(body):
    # At 1.5254e11 m, facing the sun, Eq. 55 gives 9.12e-6 Pa: scale 1.  At twice the
    # distance the force is a quarter.  Compare momentum gained over a short run.
    law = sailcore.SolarPressure(9.12e-6, varying=True)
    gains = []
    for z in (1.5254e11, 2 * 1.5254e11):
        sim = sailcore.Simulator(body, loads=[sailcore.PointForce("hub", (0.0, 0.0, 0.01), solar=law)])
        sim.set_state(position=[0.0, 0.0, z])
        sim.run(10.0, rtol=1e-10, atol=1e-12)
        gains.append(sim.invariants()["linear_momentum"][2])
    p1 = 2 * 4e26 / (4 * np.pi * 3e8 * 1.5254e11**2)
    assert np.isclose(gains[0], 0.1 * p1 / 9.12e-6, rtol=1e-8)
    assert np.isclose(gains[1] / gains[0], 0.25, rtol=1e-9)
    with pytest.raises(TypeError, match="solar"):
        sailcore.PointForce("hub", (0, 0, 1), solar=1.0)


def test_step_controls_arrays_modal_force_and_errors(body):
    sim = sailcore.Simulator(body)
    sim.step(1.0, force=np.array([0.0, 0.0, 2.0]), torque=[0.0, 0.0, 0.0])
    assert np.allclose(sim.invariants()["linear_momentum"], [0, 0, 2.0], rtol=1e-9, atol=1e-12)
    sim.step(1.0)  # the force is held
    assert np.allclose(sim.invariants()["linear_momentum"], [0, 0, 4.0], rtol=1e-9, atol=1e-12)
    # A modal force (an internal actuator: no net force) excites q and moves the hub, but
    # adds no linear momentum; compare the fixed-step path with the adaptive one.
    quiet = sailcore.Simulator(body)
    quiet.step(2.0, modal_force=1e-3 * np.ones(body.n_modes), substeps=20)
    ref = sailcore.Simulator(body)
    ref.set_controls(modal_force=1e-3 * np.ones(body.n_modes))
    ref.run(2.0, rtol=1e-12, atol=1e-14)
    assert np.max(np.abs(quiet.state["q"])) > 1e-3
    assert np.allclose(quiet.state["q"], ref.state["q"], rtol=1e-8)
    assert np.max(np.abs(quiet.invariants()["linear_momentum"])) < 1e-10
    before = quiet.state
    with pytest.raises(ValueError, match="force"):
        quiet.step(1.0, force=[1.0, 2.0])
    with pytest.raises(ValueError, match="modal_force"):
        quiet.step(1.0, modal_force=np.ones(body.n_modes + 1))
    with pytest.raises(ValueError, match="dt"):
        quiet.step(-1.0)
    after = quiet.state
    assert after["t"] == before["t"] and np.array_equal(after["q"], before["q"]), "a rejected step loses nothing"
