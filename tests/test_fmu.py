"""The FMI 3.0 FMU (sailcore.fmu.build, `sailcore export --format fmu`) in FMPy: its model
description validation, co-simulation of maneuver 2 and model exchange with FMPy's CVode
against Simulator.run, and its directional derivatives against Simulator.linearize."""

from __future__ import annotations

import json
import shutil
import zipfile

import numpy as np
import pytest

import sailcore
import sailcore.fmu
from sailcore import PointForce, Simulator, SolarPressure, examples

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi3 import FMU3Model, FMU3Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

OUTPUTS = ("position", "quaternion", "q", "velocity", "omega", "qdot")


@pytest.fixture(scope="module")
def maneuver2():
    """Maneuver 2 (Sec. IV.B) on the default sail with 3 modes: 9.12 µPa and a 0.01 N
    follower force at tip 3, as examples/rotational.toml."""
    body = sailcore.default_sail(3)
    return sailcore.Model(body, loads=[SolarPressure(9.12e-6), PointForce("tip3", (0.0, 0.0, 0.01), follower=True)])


@pytest.fixture(scope="module")
def fmu(tmp_path_factory, maneuver2):
    return str(sailcore.fmu.build(maneuver2, tmp_path_factory.mktemp("fmu") / "sail.fmu"))


def range_error(got, want):
    """max |got − want| over the largest range of any component of ``want``."""
    want = np.asarray(want).reshape(len(want), -1)
    got = np.asarray(got).reshape(len(got), -1)
    scale = max(np.ptp(want, axis=0).max(), 1e-300)
    return np.abs(got - want).max() / scale


def test_the_model_description_validates_and_names_the_simulators_reads(fmu, maneuver2):
    assert validate_fmu(fmu) == []
    md = read_model_description(fmu, validate=True)
    assert md.fmiVersion == "3.0"
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == "sail"
    with zipfile.ZipFile(fmu) as z:  # FMPy does not read this FMI 3.0 attribute (its schema checks it)
        assert z.read("modelDescription.xml").decode().count('providesDirectionalDerivatives="true"') == 2
    v = {x.name: x for x in md.modelVariables}
    n = maneuver2.n_modes
    for name, size in [("position", 3), ("quaternion", 4), ("q", n), ("velocity", 3), ("omega", 3), ("qdot", n)]:
        assert v[name].causality == "output" and v[name].shape == (size,), name
        assert v[f"der({name})"].derivative is v[name]
    for probe in maneuver2.probe_names:
        assert v[f"probe_{probe}"].causality == "output" and v[f"probe_{probe}"].shape == (3,)
    for name, size in [("torque", 3), ("force", 3), ("modal_force", n)] + [(f"force_{p}", 3) for p in maneuver2.probe_names]:
        assert v[name].causality == "input" and v[name].shape == (size,), name
    assert float(v["pressure"].start) == 9.12e-6
    assert v["formulation"].start == "foreshortening" and v["formulation"].type == "String"
    assert md.numberOfContinuousStates == 13 + 2 * n
    with zipfile.ZipFile(fmu) as z:
        names = z.namelist()
        resource = json.loads(z.read("resources/model.json"))
    assert "binaries/x86_64-linux/sail.so" in names or any(p.startswith("binaries/") for p in names)
    assert resource["format"] == "sailcore-fmu-model" and len(resource["body"]["omega"]) == n
    assert [l["kind"] for l in resource["loads"]] == ["solar_pressure", "point_force"]


def test_cosimulation_of_maneuver_2_is_simulator_step_and_simulator_run(fmu, maneuver2):
    h, t_end = 0.1, 100.0
    r = simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=t_end, output_interval=h, output=list(OUTPUTS) + ["probe_tip1"])
    t = r["time"]
    assert len(t) == round(t_end / h) + 1
    # The same fixed steps through Simulator.step: the same arithmetic on the same model (the
    # resource round-trips every number); FMPy's step sizes are differences of its own
    # communication points (0.1 to within an ulp of t), hence not bit for bit.
    sim = Simulator(maneuver2)
    sim.start_recording()
    for _ in range(len(t) - 1):
        sim.step(h)
    stepped = sim.stop_recording()
    for name in OUTPUTS:
        assert range_error(r[name], getattr(stepped, name)) <= 1e-12, name
    assert range_error(r["probe_tip1"], stepped.probe("tip1")) <= 1e-12
    # Simulator.run with tight tolerances: within 1e-9 of each output's range.
    run = Simulator(maneuver2).run(t_end, rtol=1e-12, atol=1e-14, t_eval=t)
    for name in OUTPUTS:
        assert range_error(r[name], getattr(run, name)) <= 1e-9, name
    assert range_error(r["probe_tip1"], run.probe("tip1")) <= 1e-9
    assert np.ptp(run.omega[:, 1]) > 1e-4  # it does turn


def test_a_tip_vane_input_in_cosimulation_is_simulator_run_with_the_point_force(tmp_path, maneuver2):
    """The FMU of maneuver 1 (pressure only) with its tip-vane input ``force_tip3`` held at the
    0.01 N of maneuver 2 (along body z, not following the nodal rotation) against
    Simulator.run of the model with ``PointForce("tip3", (0, 0, 0.01))``: 1e-9 of range."""
    h, t_end, vane = 0.1, 60.0, (0.0, 2e-3, 0.01)
    bare = sailcore.Model(maneuver2.body, loads=[SolarPressure(9.12e-6)])
    path = str(sailcore.fmu.build(bare, tmp_path / "vane.fmu"))
    r = simulate_fmu(path, fmi_type="CoSimulation", stop_time=t_end, output_interval=h, start_values={"force_tip3": list(vane)},
                     output=list(OUTPUTS) + ["probe_tip1"])
    run = Simulator(maneuver2.body, loads=[SolarPressure(9.12e-6), PointForce("tip3", vane)]).run(
        t_end, rtol=1e-12, atol=1e-14, t_eval=r["time"])
    for name in OUTPUTS:
        assert range_error(r[name], getattr(run, name)) <= 1e-9, name
    assert range_error(r["probe_tip1"], run.probe("tip1")) <= 1e-9
    assert np.ptp(run.omega[:, 1]) > 1e-4  # the vane turns the sail
    # Without the input the FMU is maneuver 1 (no rotation): the input did act.
    still = simulate_fmu(path, fmi_type="CoSimulation", stop_time=5.0, output_interval=h, output=["omega"])
    assert np.abs(np.asarray(still["omega"].tolist())).max() < 1e-12


def test_model_exchange_with_fmpys_cvode_matches_simulator_run(fmu, maneuver2):
    t_end = 100.0
    r = simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10, stop_time=t_end, output_interval=0.5,
                     output=list(OUTPUTS) + ["probe_tip3"])
    run = Simulator(maneuver2).run(t_end, rtol=1e-10, atol=1e-12, t_eval=r["time"])
    for name in OUTPUTS:
        assert range_error(r[name], getattr(run, name)) <= 1e-6, name
    assert range_error(r["probe_tip3"], run.probe("tip3")) <= 1e-6


def test_inputs_parameters_and_start_values_act_as_in_the_simulator(fmu, maneuver2):
    """Torque, force and modal force inputs held over steps; the formulation, damping,
    pressure and substeps parameters; a start attitude and rate."""
    torque, force, modal = np.array([0.0, 0.3, -0.1]), np.array([0.01, 0.0, 0.02]), np.array([1e-3, 0.0, -2e-3])
    omega0 = np.array([1e-3, 0.0, 2e-4])
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = fmpy.extract(fmu)
    try:
        slave = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="sail", instanceName="a")
        slave.instantiate()
        slave.setString([vr["formulation"]], ["conventional"])
        slave.setFloat64([vr["damping"]], [0.01, 0.02, 0.03])
        slave.setFloat64([vr["pressure"]], [5e-6])
        slave.setUInt32([vr["substeps"]], [3])
        slave.setFloat64([vr["omega"]], list(omega0))
        slave.enterInitializationMode(startTime=0.0)
        slave.exitInitializationMode()
        slave.setFloat64([vr["torque"], vr["force"], vr["modal_force"]], list(torque) + list(force) + list(modal))
        t = 0.0
        for _ in range(20):
            slave.doStep(t, 0.5)
            t += 0.5
        sizes = {v.name: int(np.prod(v.shape)) for v in md.modelVariables}
        got = {name: np.array(slave.getFloat64([vr[name]], nValues=sizes[name])) for name in OUTPUTS}
        assert slave.getString([vr["formulation"]]) == ["conventional"]
        slave.terminate()
        slave.freeInstance()
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)
    body = maneuver2.body
    sim = Simulator(body, formulation="conventional", damping=[0.01, 0.02, 0.03],
                    loads=[SolarPressure(5e-6), PointForce("tip3", (0.0, 0.0, 0.01), follower=True)])
    sim.set_state(omega=omega0)
    for _ in range(20):
        sim.step(0.5, torque=torque, force=force, modal_force=modal, substeps=3)
    for name in OUTPUTS:
        want = np.asarray(getattr(sim, name))
        np.testing.assert_allclose(got[name], want, rtol=0, atol=1e-13 * max(1.0, np.abs(want).max()), err_msg=name)


def quat_left(p):
    """Matrix L(p) with p ⊗ r = L(p) r (scalar first)."""
    w, x, y, z = p
    return np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])


def quat_right(r):
    """Matrix R(r) with p ⊗ r = R(r) p."""
    w, x, y, z = r
    return np.array([[w, -x, -y, -z], [x, w, z, -y], [y, -z, w, x], [z, y, -x, w]])


def test_directional_derivatives_are_linearizes_a_and_b(tmp_path):
    """At a generic state (spinning, deformed, moving, 1.5e11 m from the sun), the FMU's
    Jacobian of the state derivatives, mapped to the minimal coordinates of linearize
    (δθ of the attitude), is A; against the inputs, B; the probe outputs' rows are C."""
    n = 3
    body = examples.skewed_cross(n_modes=n, per_boom=6, length=20.0)
    model = sailcore.Model(body, loads=[SolarPressure(varying=True), PointForce("tip2", (0.0, 1e-3, 2e-3), follower=True)], damping=0.02)
    lam = np.array([0.9, 0.2, -0.3, 0.1])
    lam /= np.linalg.norm(lam)
    state = dict(position=np.array([1.2e10, -3.0e9, 1.45e11]), quaternion=lam, q=np.array([0.3, -0.4, 0.5]),
                 velocity=np.array([0.01, 0.02, -0.015]), omega=np.array([0.02, -0.01, 0.03]), qdot=np.array([0.04, 0.045, -0.01]))
    lin = Simulator(model).linearize(inputs=("torque", "force", "modal_force", "force:tip1", "force:tip4"), outputs=("probe:tip1",), state=state)

    path = sailcore.fmu.build(model, tmp_path / "generic.fmu")
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = fmpy.extract(str(path))
    try:
        me = FMU3Model(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="generic", instanceName="j")
        me.instantiate()
        for name, value in state.items():
            me.setFloat64([vr[name]], list(value))
        me.enterInitializationMode()
        me.exitInitializationMode()
        states = [vr[b] for b in OUTPUTS]
        ders = [vr[f"der({b})"] for b in OUTPUTS]
        inputs = [vr["torque"], vr["force"], vr["modal_force"], vr["force_tip1"], vr["force_tip4"]]  # tip vanes: force:PROBE
        dim, nu = 13 + 2 * n, 12 + n
        J = np.column_stack([me.getDirectionalDerivative(ders, states, np.eye(dim)[j], nSensitivity=dim) for j in range(dim)])
        Ju = np.column_stack([me.getDirectionalDerivative(ders, inputs, np.eye(nu)[j], nSensitivity=dim) for j in range(nu)])
        Jp = np.column_stack([me.getDirectionalDerivative([vr["probe_tip1"]], states, np.eye(dim)[j], nSensitivity=3) for j in range(dim)])
        # A seed over several knowns at once is the sum of the columns (one dual evaluation).
        mixed = me.getDirectionalDerivative(ders, states + inputs, np.ones(dim + nu), nSensitivity=dim)
        np.testing.assert_allclose(mixed, J.sum(axis=1) + Ju.sum(axis=1), rtol=1e-12, atol=1e-12 * np.abs(J).max())
        me.terminate()
        me.freeInstance()
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)

    # Minimal δx = [δR, δθ, q, δv, δω, q̇] -> full δy (Λ = Λ0 ⊗ (1, δθ/2)) ...
    m = 12 + 2 * n
    full_of = np.zeros((dim, m))
    rows = [i for i in range(dim) if not 3 <= i < 7]
    cols = [j for j in range(m) if not 3 <= j < 6]
    full_of[rows, cols] = 1.0
    dlam = 0.5 * quat_left(lam)[:, 1:]  # dΛ / dδθ
    full_of[3:7, 3:6] = dlam
    # ... and full δẏ -> minimal δẋ: δθ̇ = 2 vec(Λ0* ⊗ dΛ̇) − vec((0, ω0) ⊗ Λ0* ⊗ dΛ).
    conj = lam * np.array([1, -1, -1, -1])
    minimal_of = np.zeros((m, dim))
    minimal_of[cols, rows] = 1.0
    minimal_of[3:6] = 0.0
    minimal_of[3:6, 3:7] = 2 * quat_left(conj)[1:]
    w0 = np.concatenate([[0.0], state["omega"]])
    correction = (quat_left(w0) @ quat_left(conj) @ dlam)[1:]
    A = minimal_of @ J @ full_of
    A[3:6, 3:6] -= correction
    B = minimal_of @ Ju
    np.testing.assert_allclose(A, lin.A, rtol=1e-9, atol=1e-9 * np.abs(lin.A).max())
    np.testing.assert_allclose(B, lin.B, rtol=1e-9, atol=1e-9 * np.abs(lin.B).max())
    np.testing.assert_allclose(Jp @ full_of, lin.C, rtol=1e-9, atol=1e-9 * np.abs(lin.C).max())
    assert np.abs(lin.A).max() > 0 and np.abs(lin.B).max() > 0


def test_bad_arguments_and_bad_values_are_refused(tmp_path, maneuver2):
    with pytest.raises(ValueError, match="fmu"):
        sailcore.fmu.build(maneuver2, tmp_path / "sail.zip")
    with pytest.raises(TypeError, match="model"):
        sailcore.fmu.build(42, tmp_path / "x.fmu")
    with pytest.raises(ValueError, match="prescribed"):
        sailcore.fmu.build(Simulator(maneuver2.body, prescribed_omega=lambda t: (0.0, 0.0, 0.0)), tmp_path / "x.fmu")
    path = str(sailcore.fmu.build(maneuver2.body, tmp_path / "1 plain-body.fmu"))
    md = read_model_description(path)
    assert md.coSimulation.modelIdentifier == "sail_1_plain_body"
    assert "pressure" in {v.name for v in md.modelVariables}  # no pressure load: offered at 0
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = fmpy.extract(path)
    messages = []
    try:
        slave = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="b")
        slave.instantiate(logMessage=lambda env, status, category, message: messages.append(message.decode()))
        with pytest.raises(Exception):
            slave.setString([vr["formulation"]], ["rigid"])
        assert "formulation" in messages[-1] and "rigid" in messages[-1]
        with pytest.raises(Exception):
            slave.setFloat64([vr["torque"]], [0.0, float("nan"), 0.0])
        assert "torque" in messages[-1]
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        with pytest.raises(Exception):
            slave.setFloat64([vr["damping"]], [0.1, 0.1, 0.1])  # fixed after initialization
        assert "damping" in messages[-1]
        slave.terminate()
        slave.freeInstance()
        # A description whose token is not the resource's is refused at instantiation.
        bad = FMU3Slave(guid="{not-this-model}", unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="c")
        with pytest.raises(Exception):
            bad.instantiate(logMessage=lambda env, status, category, message: messages.append(message.decode()))
        assert "instantiationToken" in messages[-1]
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)


def test_the_cli_writes_an_fmu_of_a_scenario_and_of_a_body(tmp_path):
    from sailcore.cli import main

    out = tmp_path / "rotational.fmu"
    assert main(["export", "--format", "fmu", "--out", str(out), "--scenario", "examples/rotational.toml", "-q"]) == 0
    md = read_model_description(str(out), validate=True)
    starts = {v.name: v.start for v in md.modelVariables}
    assert float(starts["pressure"]) == 9.12e-6
    resource = json.loads(zipfile.ZipFile(out).read("resources/model.json"))
    assert resource["loads"][1] == {"kind": "point_force", "node": {"probe": "tip3"}, "force": [0.0, 0.0, 0.01], "follower": True, "scale": None}
    out2 = tmp_path / "sail2.fmu"
    assert main(["export", "--format", "fmu", "--out", str(out2), "--n-modes", "2", "--pressure", "4e-6", "-q"]) == 0
    starts = {v.name: v.start for v in read_model_description(str(out2)).modelVariables}
    assert float(starts["pressure"]) == 4e-6 and starts["q"] == "0.0 0.0"
