"""The full nonlinear FE sail in time (SquareSail.transient) on a coarse mesh: the Result it
returns, conservation without loads, F/m under pressure, agreement with the reduced model,
the hub held and damped to the static equilibrium, node-set output."""

import numpy as np
import pytest

import sailcore

COARSE = dict(film_divisions=2, boom_elements=6)


@pytest.fixture(scope="module")
def sail():
    return sailcore.SquareSail(**COARSE)


def test_result_has_the_reduced_models_fields(sail):
    r = sail.transient(10.0, t_eval=np.linspace(0, 10, 11))
    assert isinstance(r, sailcore.Result)
    assert r.formulation == "full"
    assert r.position.shape == (11, 3) and r.quaternion.shape == (11, 4) and r.q.shape == (11, 0)
    assert set(r.probe_names) >= {"hub", "tip1", "tip2", "tip3", "tip4"}
    # at rest without loads: the pretensioned equilibrium stays (residual < 1e-9 N)
    assert np.abs(r.probe("tip1")).max() < 1e-9
    assert np.abs(r.velocity).max() < 1e-10  # the residual, ~1e-9 N, rings at 1e-12 m/s
    assert r.report["equilibrium_residual"] < 1e-8
    assert r.nsteps == r.report["steps"] > 0


def test_spinning_free_sail_keeps_energy_and_momenta(sail):
    r = sail.transient(30.0, omega=[0.0, 0.02, 0.03], t_eval=np.linspace(0, 30, 61))
    e0 = r.energy[0]
    assert np.ptp(r.energy) < 1e-7 * e0
    l0 = r.angular_momentum[0]
    assert np.abs(r.angular_momentum - l0).max() < 1e-9 * np.linalg.norm(l0)
    # the hub frame turned: about 1.1 rad
    angle = 2 * np.arccos(min(1.0, abs(r.quaternion[-1, 0])))
    assert angle > 0.9


def test_pressure_accelerates_the_centre_of_mass_as_f_over_m(sail):
    p = sailcore.PAPER_PRESSURE
    r = sail.transient(20.0, loads=[sailcore.SolarPressure(p)], t_eval=[0.0, 20.0])
    area = sail.analyze(p, 3).body.area.sum()
    mass = r.report["total_mass"]
    np.testing.assert_allclose(r.linear_momentum, r.report["impulse"], rtol=1e-12, atol=1e-15)
    a_cm = r.linear_momentum[-1, 2] / mass / 20.0
    assert a_cm == pytest.approx(p * area / mass, rel=1e-4)
    # energy balance: kinetic + strain = work of the pressure
    assert r.energy[-1] == pytest.approx(r.report["work"][-1], rel=1e-3)


def test_small_loads_agree_with_the_reduced_model(sail):
    # the linear limit (maneuver 1's pressure x 0.01, ~8 mm at tip 1) about the flat
    # pretensioned state: the reduced model with that state's modes converges to the full
    # model as modes are added (measured 5.4 % with 3 modes, 1.3 % with 40)
    scale = 0.01
    loads = [sailcore.SolarPressure(scale * sailcore.PAPER_PRESSURE)]
    t = np.linspace(0, 200, 201)
    full = sail.transient(200.0, loads=loads, t_eval=t)
    w_full = full.probe("tip1")[:, 2]
    err = {}
    for n in (3, 40):
        body = sail.analyze(0.0, n).body
        reduced = sailcore.Simulator(body, loads=loads).run(200.0, rtol=1e-10, atol=1e-14, t_eval=t)
        err[n] = np.abs(w_full - reduced.probe("tip1")[:, 2]).max() / np.abs(w_full).max()
        np.testing.assert_allclose(full.position[-1], reduced.position[-1], rtol=1e-3, atol=1e-6)
    assert err[40] < 0.02 and err[40] < 0.5 * err[3], err


def test_hub_fixed_damped_transient_settles_to_the_statics(sail):
    # dynamic relaxation: the reference pressure stepped on, the hub held, mass-proportional
    # damping critical for the first mode; it settles to the FE's own nonlinear static
    # deflection (the follower statics: the transient's pressure follows the film's normals)
    # to 1.4e-4 (the corotational against the moderate-rotation beams); 0.87152 against
    # 0.87140 m on this mesh
    p = sailcore.PAPER_PRESSURE
    statics = sail.analyze(p, 1, follower=True)
    damping = 4 * np.pi * statics.frequencies_hz[0]
    r = sail.transient(500.0, loads=[sailcore.SolarPressure(p)], hub_fixed=True, damping=damping, nodes="film",
                       t_eval=[0.0, 250.0, 480.0, 500.0])
    w = r.max_film_deflection
    assert w.shape == (4,) and abs(w[-1] - w[-2]) < 1e-6 * w[-1]
    assert w[-1] == pytest.approx(statics.max_deflection, rel=3e-4)
    # the hub held: the body frame is the inertial one
    assert not r.position.any() and not r.velocity.any() and not r.omega.any()
    assert (r.quaternion == [1.0, 0.0, 0.0, 0.0]).all()
    # the film set's largest |u_z| is the series
    u = r.nodal_displacements
    assert u.shape == (4, len(r.node_indices), 3)
    k = np.abs(u[:, :, 2]).argmax(axis=1)
    np.testing.assert_array_equal(u[np.arange(4), k, 2], w)
    # the support carries the pressure; the damping closes the energy balance
    area = sail.analyze(p, 1).body.area.sum()
    assert r.report["hub_reaction_force"][-1] == pytest.approx([0.0, 0.0, -p * area], rel=2e-4, abs=1e-7)
    assert r.energy[-1] + r.report["dissipated"][-1] == pytest.approx(r.report["work"][-1], rel=1e-6)


def test_hub_fixed_without_damping_keeps_energy_and_records_node_sets(sail):
    p = sailcore.PAPER_PRESSURE
    r = sail.transient(20.0, loads=[sailcore.SolarPressure(p)], hub_fixed=True, nodes=["tip1", 0, "tip3"],
                       t_eval=np.linspace(0, 20, 5))
    # the support does no work: kinetic + strain = work of the pressure; nothing dissipated
    np.testing.assert_allclose(r.energy, r.report["work"], rtol=1e-6)
    assert not r.report["dissipated"].any()
    assert not r.position.any()
    assert r.node_indices.shape == (3,) and r.node_indices[1] == 0
    np.testing.assert_array_equal(r.nodal_displacements[:, 0], r.probe("tip1"))
    np.testing.assert_array_equal(r.nodal_displacements[:, 2], r.probe("tip3"))
    assert not r.nodal_displacements[:, 1].any()
    # without nodes: every node and the mesh (what write_vtk draws); with
    # nodal_displacements=False none, the film's largest deflection all the same
    free = sail.transient(20.0, loads=[sailcore.SolarPressure(p)], t_eval=[0.0, 20.0])
    n_nodes = free.mesh["nodes"].shape[0]
    assert free.nodal_displacements.shape == (2, n_nodes, 3) and free.node_indices.shape == (n_nodes,)
    np.testing.assert_array_equal(free.nodal_displacements[:, sail.analyze(p, 1).body.probes["tip1"]], free.probe("tip1"))
    bare = sail.transient(20.0, loads=[sailcore.SolarPressure(p)], t_eval=[0.0, 20.0], nodal_displacements=False)
    assert bare.nodal_displacements is None and bare.mesh is None and bare.node_indices.shape == (0,)
    assert 0.1 < free.max_film_deflection[-1] < 1.0
    assert not free.report["hub_reaction_force"].any()


def test_bad_input_names_the_field(sail):
    with pytest.raises(sailcore.InputError, match="t_end"):
        sail.transient(0.0)
    with pytest.raises(sailcore.InputError, match="dt"):
        sail.transient(1.0, dt=-1.0)
    with pytest.raises(sailcore.InputError, match=r"loads\[0\].probe"):
        sail.transient(1.0, loads=[sailcore.PointForce("nowhere", [0, 0, 1.0])])
    with pytest.raises(sailcore.InputError, match="t_eval"):
        sail.transient(1.0, t_eval=[0.0, 2.0])
    with pytest.raises(sailcore.InputError, match="damping"):
        sail.transient(1.0, damping=-0.1)
    with pytest.raises(sailcore.InputError, match="omega"):
        sail.transient(1.0, hub_fixed=True, omega=[0, 0, 0.01])
    with pytest.raises(sailcore.InputError, match="nodes"):
        sail.transient(1.0, nodes="films")
    with pytest.raises(sailcore.InputError, match=r"nodes\[1\]"):
        sail.transient(1.0, nodes=[0, True])
    with pytest.raises(sailcore.InputError, match=r"nodes\[0\]"):
        sail.transient(1.0, nodes=[10**9])
    with pytest.raises(sailcore.InputError, match="nodes"):
        sail.transient(1.0, nodes=3)


def _scenario(**model):
    from sailcore.scenario import parse_scenario

    return parse_scenario({
        "body": {"kind": "square_sail", "n_modes": 3, "parameters": COARSE},
        "model": {"formulations": ["foreshortening", "full"], **model},
        "loads": [{"type": "solar_pressure"}, {"type": "point_force", "probe": "tip3", "force": [0, 0, 0.01], "follower": True}],
        "integrator": {"t_end": 20.0},
        "output": {"dt": 1.0},
    })


def test_scenario_runs_the_full_model_beside_the_reduced_one(tmp_path):
    from sailcore.comparison import errors

    runs = _scenario(full={"safety": 0.5}).run()
    assert list(runs.results) == ["foreshortening", "full"]
    full, red = runs.results["full"], runs.results["foreshortening"]
    assert full.formulation == "full" and full.q.shape == (21, 0)
    e = errors(full, red, frequency_hz=0.01)
    assert e["deflection_rel"] < 0.15 and abs(e["phase_deg"]) < 20
    assert errors(full, full, frequency_hz=0.01)["deflection_peak"] == 0.0
    runs.save(tmp_path / "runs.npz")
    runs.save(tmp_path / "runs.csv")


def test_scenario_full_options_are_checked():
    from sailcore.scenario import ScenarioError

    with pytest.raises(ScenarioError, match="model.full.dt"):
        _scenario(full={"dt": -1.0})
    with pytest.raises(ScenarioError, match="model.full"):
        _scenario(full={"steps": 3})
    with pytest.raises(ScenarioError, match="model.full.safety"):
        _scenario(full={"safety": 2.0})


def test_comparison_figure(tmp_path):
    pytest.importorskip("matplotlib")
    from sailcore.comparison import comparison_figure

    runs = _scenario().run(t_end=5.0)
    path = tmp_path / "cmp.png"
    comparison_figure(runs.results, path=path)
    assert path.stat().st_size > 0
    with pytest.raises(ValueError, match="full"):
        comparison_figure({"foreshortening": runs.results["foreshortening"]})


def test_cli_compare_draws_the_full_model_against_the_reduced(tmp_path):
    pytest.importorskip("matplotlib")
    from sailcore.cli import main

    scenario = tmp_path / "coarse.toml"
    scenario.write_text(
        '[body]\nkind = "square_sail"\n[body.parameters]\nfilm_divisions = 2\nboom_elements = 6\n'
        '[model]\nformulations = ["foreshortening", "full"]\n[[loads]]\ntype = "solar_pressure"\n'
        '[integrator]\nt_end = 5.0\n[output]\ndt = 1.0\n')
    fig = tmp_path / "cmp.png"
    assert main(["run", str(scenario), "--compare", str(fig), "-q"]) == 0
    assert fig.stat().st_size > 0
    scenario.write_text(scenario.read_text().replace(', "full"', ""))
    assert main(["run", str(scenario), "--compare", str(fig), "-q"]) == 2
