"""The binding's typed handles: one ModalBody crossing once, loads holding the core's
description, a frozen Model shared by simulators, the state layout from the core, the
error tree, and the physics that lives only in Rust."""

import pickle

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import sailcore
from sailcore import _core, examples


@pytest.fixture(scope="module")
def body():
    return examples.boom_cross(n_elements=4, n_modes=3)


def test_the_structural_result_hands_out_its_one_body():
    res = sailcore.SquareSail(boom_elements=4, film_divisions=2, mast_elements=1).analyze(n_modes=2)
    body = res.body
    assert isinstance(body, sailcore.ModalBody) and res.body is body  # the same handle, not a copy
    assert sailcore.Model(body).body is body
    # Mass properties have one definition: the body's.
    mp, bp = res.mass_properties, body.mass_properties
    assert mp.total_mass == bp.total_mass == body.total_mass
    assert np.array_equal(mp.inertia, body.inertia) and np.array_equal(mp.center_of_mass, body.center_of_mass)
    np.testing.assert_allclose(body.mass @ body.nodes / body.total_mass, body.center_of_mass, atol=1e-12)
    assert np.array_equal(res.frequencies_hz, body.frequencies_hz)
    with pytest.raises(ValueError):  # read-only arrays: the body is immutable
        body.nodes[0, 0] = 1.0


def test_one_model_serves_many_simulators(body):
    loads = [sailcore.SolarPressure(), sailcore.PointForce("tip3", (0.0, 0.0, 0.01), follower=True)]
    model = sailcore.Model(body, formulation="foreshortening", loads=loads)
    assert model.loads == tuple(loads) and model.n_modes == 3 and model.formulation == "foreshortening"
    a, b = sailcore.Simulator(model), sailcore.Simulator(model)
    assert a.model is b.model is model
    b.set_state(q=[0.01, 0.0, 0.0])
    ra, rb = a.run(50.0, t_eval=[50.0]), b.run(50.0, t_eval=[50.0])
    assert not np.array_equal(ra.q, rb.q)  # separate states ...
    own = sailcore.Simulator(body, loads=loads).run(50.0, t_eval=[50.0])
    assert np.array_equal(ra.q, own.q) and np.array_equal(ra.quaternion, own.quaternion)  # ... one model
    with pytest.raises(TypeError, match="Model fixes"):
        sailcore.Simulator(model, formulation="conventional")


def test_state_layout_comes_from_the_core(body):
    model = sailcore.Model(body)
    layout = model.state_layout
    n = body.n_modes
    assert list(layout) == ["position", "quaternion", "q", "velocity", "omega", "qdot"]
    spans = sorted(layout.values())
    assert spans[0][0] == 0 and all(a[1] == b[0] for a, b in zip(spans, spans[1:])) and spans[-1][1] == 13 + 2 * n
    sim = sailcore.Simulator(model)
    sim.set_state(q=[0.1, 0.2, 0.3], omega=[0.0, 0.01, 0.0])
    st = sim.state
    assert set(st) == {"t", *layout} and all(len(st[k]) == b - a for k, (a, b) in layout.items())
    # A state vector laid out by Model.state_layout is what run_batch reads.
    y = np.zeros(13 + 2 * n)
    for k, (a, b) in layout.items():
        y[a:b] = st[k]
    (r,) = sailcore.run_batch(sim, y[None, :], 10.0, t_eval=[10.0])
    again = sailcore.Simulator(model)
    again.set_state(**{k: v for k, v in st.items() if k != "t"})
    assert np.array_equal(r.q, again.run(10.0, t_eval=[10.0]).q)


def test_loads_are_values_holding_the_core_description(body):
    p = sailcore.SolarPressure(2e-6, varying=True)
    f = sailcore.PointForce("tip1", [0.0, 0.0, 1.0], follower=True, solar=p)
    for load in (p, f):
        again = pickle.loads(pickle.dumps(load))
        assert again == load and repr(again) == repr(load)
    assert sailcore.SolarPressure() != sailcore.SolarPressure(1e-6)
    assert sailcore.SolarPressure().pressure == sailcore.PAPER_PRESSURE == 9.12e-6
    assert f.force == (0.0, 0.0, 1.0) and f.probe == "tip1" and f.solar == p
    # Probe names are resolved against the body when the model is built, and named if wrong.
    with pytest.raises(ValueError, match=r"loads\[1\]\.probe.*tip1"):
        sailcore.Model(body, loads=[p, sailcore.PointForce("tip9", (0, 0, 1))])
    with pytest.raises(TypeError, match=r"loads\[0\]"):
        sailcore.Model(body, loads=[("pressure", 9.12e-6)])
    with pytest.raises(ValueError, match="PointForce.probe"):
        sailcore.PointForce(True, (0, 0, 1))


def test_the_pressure_law_is_the_cores(body):
    """Eqs. 54-55 at a state, evaluated by the core: 1/r² and cos α."""
    law = sailcore.SolarPressure(varying=True)
    r = 1.5254e11
    p1 = law.pressure_at([0.0, 0.0, r])
    assert p1 == pytest.approx(2 * 4e26 / (4 * np.pi * 3e8 * r**2), rel=1e-14)
    tilt = Rotation.from_rotvec([np.pi / 3, 0.0, 0.0]).as_quat()  # scalar last
    assert law.pressure_at([0.0, 0.0, r], np.roll(tilt, 1)) == pytest.approx(0.5 * p1, rel=1e-12)
    assert law.pressure_at([0.0, 0.0, 2 * r]) == pytest.approx(0.25 * p1, rel=1e-14)
    assert sailcore.SolarPressure(3e-6).pressure_at([1.0, 2.0, 3.0]) == 3e-6  # constant


def test_the_stiffness_reference_pressure_is_chosen_by_the_core(body):
    f = body.frequencies_hz
    table = sailcore.StiffnessTable([0.0, 1.0], [f[:1], 1.1 * f[:1]])
    assert table.reference_pressure is None
    model = sailcore.Model(body, loads=[sailcore.SolarPressure(4e-6)], stiffness_table=table)
    assert model.stiffness_reference_pressure == 4e-6
    own = sailcore.StiffnessTable([0.0, 1.0], [f[:1], 1.1 * f[:1]], 2e-6)
    assert sailcore.Model(body, loads=[sailcore.SolarPressure(4e-6)], stiffness_table=own).stiffness_reference_pressure == 2e-6
    with pytest.raises(ValueError, match="stiffness_table"):
        sailcore.Model(body, stiffness_table=table)  # no pressure to drive it
    for bad in ([-0.5, 1.0], [0.0], []):  # negative, single or no load levels
        with pytest.raises(ValueError, match="stiffness_table.loads"):
            sailcore.StiffnessTable(bad, [f[:1]] * len(bad))
    paper = sailcore.StiffnessTable.paper_table_3()
    assert paper.frequencies_hz.shape == (6, 3) and paper.reference_pressure == 9.12e-6


def test_the_prescribed_derivative_is_taken_by_the_core():
    """Without prescribed_omega_dot the core differentiates ω(t): the same answer as with
    the exact derivative, to the difference formula's error."""
    body = examples.cantilever_beam(n_elements=10, n_modes=2)  # a bare beam: fine when prescribed
    w, a = 0.2, 0.3

    def omega(t):
        return (0.0, w * np.tanh(a * t), 0.0)  # about y: the z-bending beam responds

    def omega_dot(t):
        return (0.0, w * a / np.cosh(a * t) ** 2, 0.0)

    runs = []
    for extra in ({}, {"prescribed_omega_dot": omega_dot}):
        sim = sailcore.Simulator(body, prescribed_omega=omega, **extra)
        runs.append(sim.run(20.0, rtol=1e-11, atol=1e-13, t_eval=[20.0]))
    scale = np.max(np.abs(runs[1].q))
    assert scale > 1e-4
    assert np.max(np.abs(runs[0].q - runs[1].q)) < 1e-8 * scale


def test_the_error_tree():
    assert issubclass(sailcore.InputError, sailcore.SailcoreError) and issubclass(sailcore.InputError, ValueError)
    assert issubclass(sailcore.SingularMassError, sailcore.IntegrationError)
    assert issubclass(sailcore.IntegrationError, sailcore.SailcoreError)
    assert issubclass(sailcore.StructuralError, sailcore.SailcoreError)
    assert not issubclass(sailcore.StructuralError, ValueError)
    with pytest.raises(sailcore.InputError, match="formulation"):
        sailcore.Model(examples.boom_cross(n_elements=2), formulation="linear")
    with pytest.raises(sailcore.InputError, match="boom_elements"):
        sailcore.SquareSail(boom_elements=0).analyze()
    with pytest.raises(TypeError, match="unknown"):
        sailcore.SquareSail(boom_lenght=10.0)


def test_attitude_matrices_against_scipy():
    rng = np.random.default_rng(3)
    quats = rng.normal(size=(50, 4))
    ours = _core.attitude_matrices(quats)
    theirs = Rotation.from_quat(np.roll(quats, -1, axis=1)).as_matrix()  # scipy: scalar last, normalises
    np.testing.assert_allclose(ours, theirs, atol=1e-14)


def test_type_errors_name_the_argument(body):
    sim = sailcore.Simulator(body)
    for call, name in ((lambda: sim.run("10"), "t_end"), (lambda: sim.step(0.1, substeps=1.5), "substeps"),
                       (lambda: sim.run(1.0, rtol="a"), "rtol"), (lambda: sim.set_state(t="x"), "t")):
        with pytest.raises(TypeError, match=f"^invalid {name}: "):
            call()


def test_dependent_synthetic_shapes_are_an_input_error_not_a_panic():
    # This used to reach the panic guard ("internal error"); the builder now validates first.
    with pytest.raises(sailcore.InputError, match="invalid n_modes: expected at most 12 modes for per_boom = 2"):
        examples.skewed_cross(n_modes=40, per_boom=2)  # dependent synthetic shapes
