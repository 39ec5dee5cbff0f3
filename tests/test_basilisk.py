"""sailcore in Basilisk (sailcore.basilisk.SailcoreDynamics, examples/basilisk_slew.py):
Basilisk's inertial3D -> attTrackingError -> mrpFeedback slews the default sail 10° about y
through it, with the 1 s step and 2 N m limit of examples/closed_loop_slew.py.  Skipped when
Basilisk is not installed (pip install 'sailcore[basilisk]')."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

pytest.importorskip("Basilisk.architecture.messaging", reason="Basilisk is not installed (pip install 'sailcore[basilisk]')")

import sailcore  # noqa: E402
from sailcore import examples  # noqa: E402
from sailcore.basilisk import SailcoreDynamics, mrp  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "basilisk_slew.py"


@pytest.fixture(scope="module")
def example():
    spec = importlib.util.spec_from_file_location("basilisk_slew", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def run(example):
    return example.slew(n_modes=3, t_end=1200.0, dt=1.0, torque_limit=2.0)


def test_basilisks_flight_software_settles_the_slew(example, run):
    result, target = run["result"], run["target"]
    assert np.array_equal(run["t"], result.t)  # one record per task step, t = 0, 1, ..., 1200 s
    settle = example.settling_time(result, target, 0.1)
    assert settle < 900.0, settle
    assert np.degrees(sailcore.attitude.angle(result.quaternion[-1], target)) < 0.02
    # The 2 N m limit was active: mrpFeedback asked for more at the start.
    assert np.abs(run["commanded"]).max() > 2.0
    # The sail flexes and the modes ring down under the slow loop.
    tip = result.probe("tip1")[:, 2]
    assert np.abs(tip).max() > 1e-4 and np.abs(tip[result.t > 1000]).max() < 0.2 * np.abs(tip).max()


def test_basilisks_attitude_error_is_sailcores_recorded_attitude(run):
    result, target = run["result"], run["target"]
    error = (Rotation.from_quat(target, scalar_first=True).inv() * Rotation.from_quat(result.quaternion, scalar_first=True)).as_mrp()
    assert np.abs(run["sigma_BR"] - error).max() <= 1e-12
    assert np.abs(run["sigma_BR"]).max() > 0.04  # 10° ≈ 4 σ of 0.0437
    assert np.abs(run["omega_BR_B"] - result.omega).max() <= 1e-15  # an inertial target: ω_BR = ω_BN


def test_the_messages_are_the_simulators_state(run):
    from Basilisk.utilities import RigidBodyKinematics as rbk

    dynamics = run["_keep"][1]
    sim = dynamics.simulator
    nav = dynamics.attNavOutMsg.read()
    np.testing.assert_allclose(nav.sigma_BN, mrp(sim.quaternion), rtol=0, atol=1e-15)
    # Basilisk's [BN] of sigma_BN is the transpose of sailcore's body -> inertial matrix.
    a = Rotation.from_quat(sim.quaternion, scalar_first=True).as_matrix()
    np.testing.assert_allclose(np.array(rbk.MRP2C(nav.sigma_BN)), a.T, atol=1e-14)
    np.testing.assert_allclose(nav.omega_BN_B, sim.omega, rtol=0, atol=0)
    st = dynamics.scStateOutMsg.read()
    np.testing.assert_allclose(st.r_BN_N, sim.position, rtol=0, atol=0)
    np.testing.assert_allclose(st.v_BN_N, sim.velocity, rtol=0, atol=0)
    np.testing.assert_allclose(st.r_CN_N, sim.position + a @ sim.body.center_of_mass, atol=1e-15)
    lin = sim.linearize(outputs=tuple(f"probe:{p}" for p in dynamics.probeOutMsgs))
    n = sim.n_modes
    cq = lin.C[:, 6:6 + n]
    for i, (name, msg) in enumerate(dynamics.probeOutMsgs.items()):
        p = msg.read()
        np.testing.assert_allclose(p.r_PM_M, sim.probe(name), rtol=0, atol=0)
        rate = cq[3 * i:3 * i + 3] @ sim.qdot
        np.testing.assert_allclose(p.rPrime_PM_M, rate, rtol=1e-9, atol=1e-12 * max(1e-9, np.abs(rate).max()))
    assert np.abs(dynamics.applied_torque).max() <= 2.0


def test_bad_arguments_are_refused():
    body = examples.skewed_cross(n_modes=2, per_boom=4, length=10.0)
    with pytest.raises(TypeError, match="simulator"):
        SailcoreDynamics(body)
    with pytest.raises(ValueError, match="torque_limit"):
        SailcoreDynamics(sailcore.Simulator(body), torque_limit=-1.0)
    with pytest.raises(ValueError, match="substeps"):
        SailcoreDynamics(sailcore.Simulator(body), substeps=0)


def test_a_vane_force_message_is_a_point_force_at_its_probe():
    """A ``CmdForceBodyMsg`` linked to ``vaneForceInMsgs["tip1"]`` (a tip vane's force, body
    frame) steps the sail as ``PointForce("tip1", F)`` in the model does, task step for task
    step; a probe whose message is not linked gets no force."""
    from Basilisk.architecture import messaging
    from Basilisk.utilities import SimulationBaseClass, macros

    body = examples.skewed_cross(n_modes=3, per_boom=6, length=20.0)
    force = np.array([1e-3, -2e-3, 0.01])
    dt, steps = 0.5, 40
    scenario = SimulationBaseClass.SimBaseClass()
    process = scenario.CreateNewProcess("sail")
    process.addTask(scenario.CreateNewTask("dynamics", macros.sec2nano(dt)))
    dynamics = SailcoreDynamics(sailcore.Simulator(body))
    assert set(dynamics.vaneForceInMsgs) == set(body.probes)
    vane = messaging.CmdForceBodyMsg().write(messaging.CmdForceBodyMsgPayload(forceRequestBody=force.tolist()))
    dynamics.vaneForceInMsgs["tip1"].subscribeTo(vane)
    scenario.AddModelToTask("dynamics", dynamics)
    scenario.InitializeSimulation()
    scenario.ConfigureStopTime(macros.sec2nano(dt * steps))
    scenario.ExecuteSimulation()
    sim = dynamics.simulator
    assert set(sim.probe_forces) == set(body.probes) and np.array_equal(sim.probe_forces["tip1"], force)
    assert not np.any(sim.probe_forces["tip2"])

    reference = sailcore.Simulator(body, loads=[sailcore.PointForce("tip1", force)])
    for _ in range(steps):
        reference.step(dt)
    assert sim.t == reference.t
    for name in ("quaternion", "omega", "q", "qdot", "velocity"):
        want = np.asarray(getattr(reference, name))
        np.testing.assert_allclose(getattr(sim, name), want, rtol=0, atol=1e-13 * np.abs(want).max(), err_msg=name)
    assert np.abs(reference.q).max() > 1e-4 and np.abs(reference.omega).max() > 1e-6  # it does act
