"""Reliability, third round (issue 21): no silent wrong results.  Round trips keep the path
tree and the mesh; loads that would do nothing are refused; stiff modes get a bounded first
step and a warning when the error control only holds them by stability; vague messages
name the real fault."""

import os
import warnings

import numpy as np
import pytest

import sailcore
from sailcore import InputError, ModalBody, PointForce, Simulator, SolarPressure, examples, interop
from sailcore.cli import main


@pytest.fixture(scope="module")
def body():
    return examples.boom_cross(n_elements=3, n_modes=3)


# -- 7. round trips keep the path tree and the mesh -------------------------------------------------
def test_the_neutral_npz_keeps_parents_and_connectivity(tmp_path):
    sail = sailcore.default_sail(n_modes=3)
    assert sail.connectivity is not None
    path = interop.write_modes_npz(tmp_path / "m.npz", sail)
    imported = interop.read_modes_npz(path)
    assert np.array_equal(imported.parents, sail.parents)
    assert set(imported.connectivity) == set(sail.connectivity)
    for k, v in sail.connectivity.items():
        assert np.array_equal(imported.connectivity[k], v)
    back = imported.body(orthonormalize=False)
    assert np.array_equal(back.parents, sail.parents)
    # the foreshortening's stretching is the same as the original body's
    r0 = Simulator(sail, loads=[SolarPressure()]).run(20.0, t_eval=[20.0]).probe("tip1")
    r1 = Simulator(back, loads=[SolarPressure()]).run(20.0, t_eval=[20.0]).probe("tip1")
    np.testing.assert_allclose(r1, r0, rtol=1e-9, atol=1e-15)


def test_a_neutral_npz_with_bad_parents_is_refused(tmp_path, body):
    path = interop.write_modes_npz(tmp_path / "m.npz", body)
    f = dict(np.load(path))
    f["parents"] = f["parents"][:-1]
    np.savez(path, **f)
    with pytest.raises(InputError, match="array 'parents' has shape"):
        interop.read_modes_npz(path)


# -- 8. loads that would silently do nothing ------------------------------------------------------
def test_a_solar_pressure_on_a_body_without_area_is_refused(body):
    bare = ModalBody(body.nodes, body.mass, body.modes, body.omega, rotations=body.rotations, probes=body.probes,
                     parents=body.parents)
    with pytest.raises(InputError, match=r"invalid loads\[0\]: .*pressure areas.*area is 0 at all \d+ nodes"):
        Simulator(bare, loads=[SolarPressure()])
    Simulator(bare, loads=[SolarPressure(0.0)])  # a zero pressure does nothing by definition
    Simulator(bare, loads=[PointForce("tip1", (0, 0, 0.01))])


@pytest.mark.parametrize("loads", [
    [SolarPressure(varying=True)],
    [SolarPressure(varying=True), SolarPressure()],
    [PointForce("tip3", (0, 0, 0.01), solar=SolarPressure(varying=True))],
])
def test_a_varying_load_at_zero_distance_is_refused_naming_the_distance(body, loads):
    sim = Simulator(body, loads=loads)
    with pytest.raises(InputError, match=r"invalid position: .*away from the sun.*\|R_O\| = 0 m"):
        sim.run(1.0)
    with pytest.raises(InputError, match=r"invalid position: "):
        sim.step(0.1)
    sim.set_state(position=(0.0, 0.0, 1.5254e11))
    sim.run(1.0)
    assert np.linalg.norm(sim.position) > 0


def test_a_varying_load_at_zero_distance_is_refused_by_the_fe_transient_too():
    with pytest.raises(InputError, match="invalid position: .*away from the sun"):
        sailcore.SquareSail(film_divisions=2, boom_elements=2).transient(1.0, loads=[SolarPressure(varying=True)])


@pytest.mark.parametrize("c", [0.0, -3e8, float("inf"), float("nan")])
def test_a_speed_of_light_that_is_not_positive_and_finite_is_refused(c):
    with pytest.raises(InputError, match="invalid SolarPressure.speed_of_light"):
        SolarPressure(varying=True, speed_of_light=c)


# -- 9. stiff modes at the default tolerances ------------------------------------------------------
def _stiff(frequencies_hz):
    """The boom cross with its modes' frequencies replaced (the shapes kept)."""
    b = examples.boom_cross(n_elements=4, n_modes=len(frequencies_hz))
    return ModalBody(b.nodes, b.mass, b.modes, 2 * np.pi * np.asarray(frequencies_hz), rotations=b.rotations,
                     area=b.area, probes=b.probes, parents=b.parents)


@pytest.mark.parametrize("method", ["RK45", "DOP853"])
def test_stiff_modes_start_with_a_bounded_first_step(method):
    # 100 Hz - 10 kHz: the heuristic first step threw q far out (SingularMassError at t = 0).
    b = _stiff([100.0, 1000.0, 10000.0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        r = Simulator(b, loads=[PointForce("tip1", (0, 0, 0.01))]).run(0.05, method=method)
    assert r.t[-1] == 0.05 and np.all(np.isfinite(r.q))


def test_a_run_that_only_holds_a_stiff_mode_by_stability_warns_once():
    b = _stiff([1000.0, 1100.0, 1200.0])
    sim = Simulator(b, loads=[PointForce("tip1", (0, 0, 0.01))])
    with pytest.warns(RuntimeWarning, match=r"not resolved at rtol=1e-06, atol=1e-09: the modal amplitudes.*"
                                             r"highest mode 1200 Hz.*LAWSON45"):
        sim.run(0.2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim.run(0.4)  # once per simulator
        Simulator(b, loads=[PointForce("tip1", (0, 0, 0.01))]).run(0.2, method="LAWSON45")


def test_a_run_that_resolves_its_modes_does_not_warn(body):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Simulator(body, loads=[SolarPressure()]).run(50.0)


# -- 14. messages that name the fault ---------------------------------------------------------------
def test_a_wrong_length_omega_is_blamed_on_omega(body):
    with pytest.raises(InputError, match=r"invalid omega: expected 3 frequencies, one per mode \(modes has shape \(\d+, 3, 3\)\), got 2 values"):
        ModalBody(body.nodes, body.mass, body.modes, body.omega[:2])


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_cli_body_that_is_a_device_says_so(capsys, tmp_path):
    assert main(["run", "--body", "/dev/zero", "--out", str(tmp_path / "r.npz")]) == 2
    err = capsys.readouterr().err
    assert "--body" in err and "device" in err and "no such file" not in err


def test_cli_warnings_are_one_line_before_the_error(monkeypatch, capsys):
    import sailcore.cli as cli

    def command(args):
        warnings.warn("the probes moved far", RuntimeWarning)
        raise InputError("invalid t_end: expected a number")

    monkeypatch.setattr(cli, "_cmd_modes", command)
    assert main(["modes"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == ["sailcore: warning: the probes moved far (RuntimeWarning)", "sailcore: error: invalid t_end: expected a number"]


# -- 10. spin near the lowest modal frequency ---------------------------------------------------------
@pytest.mark.parametrize("formulation", ["foreshortening", "conventional"])
def test_a_spin_near_the_lowest_mode_warns_for_every_formulation(body, formulation):
    w1 = float(np.min(body.omega))
    sim = Simulator(body, formulation=formulation)
    sim.set_state(omega=(0.0, 0.0, 0.6 * w1))
    with pytest.warns(RuntimeWarning, match=rf"spins at up to .* 60 % of the lowest modal frequency.*{formulation}"):
        sim.run(1.0)
    slow = Simulator(body, formulation=formulation)
    slow.set_state(omega=(0.0, 0.0, 0.3 * w1))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        slow.run(1.0)


# -- 11. unchecked values ---------------------------------------------------------------------------
@pytest.mark.parametrize("kw, field", [(dict(rtol=1e292), "rtol"), (dict(atol=1e308), "atol"), (dict(atol=1.0), "atol")])
def test_tolerances_that_accept_any_error_are_refused(body, kw, field):
    with pytest.raises(InputError, match=f"invalid {field}: "):
        Simulator(body).run(1.0, **kw)


def test_a_scenario_with_absurd_tolerances_is_refused_before_the_run():
    from sailcore.scenario import ScenarioError, parse_scenario

    sc = parse_scenario({"body": {"kind": "boom_cross", "n_modes": 2, "parameters": {"n_elements": 2}},
                         "integrator": {"t_end": 1.0, "rtol": 1e292}})
    with pytest.raises((InputError, ScenarioError), match="rtol"):
        sc.run()


def test_vtk_export_refuses_the_run_of_another_body(body, tmp_path):
    pytest.importorskip("meshio")
    other = examples.boom_cross(n_elements=3, n_modes=3, boom_length=50.0)
    run = Simulator(other, loads=[SolarPressure()]).run(20.0, t_eval=[0.0, 10.0, 20.0])
    with pytest.raises(ValueError, match="the run of another body"):
        sailcore.io.write_vtk(tmp_path / "vtk", body, run)
    assert not (tmp_path / "vtk").exists()
    own = Simulator(body, loads=[SolarPressure()]).run(20.0, t_eval=[0.0, 10.0, 20.0])
    assert sailcore.io.write_vtk(tmp_path / "vtk", body, own)


def test_a_step_beyond_the_stability_limit_is_blamed_on_the_step():
    b = _stiff([10.0, 50.0, 100.0])
    sim = Simulator(b, loads=[PointForce("tip1", (0, 0, 10.0))])
    before = sim.state
    with pytest.raises(sailcore.IntegrationError, match=r"fixed substep dt/substeps = 100 s is beyond the stability "
                                                        r"limit of the highest mode.*use substeps >= \d+"):
        for _ in range(5):
            sim.step(100.0)
    sim2 = Simulator(b, loads=[PointForce("tip1", (0, 0, 10.0))])
    sim2.step(0.001)  # within the limit: fine
    assert sim2.t == 0.001 and before["t"] == 0.0


def test_frequency_shift_survives_pickle_and_npz(body, tmp_path):
    import pickle

    modes = np.array(body.modes)
    modes[:, :, 0] += 0.01 * modes[:, :, 1]  # not orthonormal: re-solved as a Ritz problem
    ritz = ModalBody(body.nodes, body.mass, modes, body.omega, rotations=body.rotations, area=body.area,
                     probes=body.probes, orthonormalize=True)
    assert ritz.frequency_shift is not None and np.any(ritz.frequency_shift != 0)
    back = pickle.loads(pickle.dumps(ritz))
    assert np.array_equal(back.frequency_shift, ritz.frequency_shift)
    assert np.array_equal(back.given_omega, ritz.given_omega)
    ritz.save(tmp_path / "b.npz")
    loaded = ModalBody.load(tmp_path / "b.npz")
    assert np.array_equal(loaded.frequency_shift, ritz.frequency_shift)
    assert pickle.loads(pickle.dumps(body)).frequency_shift is None
    with pytest.raises(InputError, match="invalid given_omega"):
        body._with_given_omega(-np.asarray(body.omega))


def test_a_body_without_parents_builds_its_tree_along_the_mesh():
    sail = sailcore.default_sail(n_modes=3)
    c = sail.connectivity
    edges = set()
    for tri in c.get("film", ()):
        for a, b in ((0, 1), (1, 2), (2, 0)):
            edges.add(frozenset((int(tri[a]), int(tri[b]))))
    for k in ("beams", "cables"):
        for e in c.get(k, ()):
            edges.add(frozenset((int(e[0]), int(e[1]))))
    rebuilt = ModalBody(sail.nodes, sail.mass, sail.modes, sail.omega, rotations=sail.rotations, area=sail.area,
                        normals=sail.normals, probes=sail.probes, connectivity=c)
    parents = np.asarray(rebuilt.parents)
    hub = sail.probes["hub"]
    for i, p in enumerate(parents):
        if i != hub and p >= 0:
            assert frozenset((i, int(p))) in edges, (i, p)
    # shortest paths along the mesh are the FE's own tree here (the nearest-node guess gave a
    # tip-1 stretching of -8.7e-4 m at 100 s against -1.6e-4 m)
    assert np.array_equal(parents, np.asarray(sail.parents))


def _rebuilt(body, **kw):
    """``body``'s arrays in a new ModalBody, without its parents (and connectivity unless given)."""
    return ModalBody(body.nodes, body.mass, body.modes, body.omega, rotations=body.rotations, area=body.area,
                     normals=body.normals, probes=body.probes, **kw)


def test_a_foreshortening_simulator_on_a_guessed_tree_warns_once_naming_how():
    sail = sailcore.default_sail(n_modes=3)
    assert sail.parents_guessed is None  # the FE gives its tree
    by_mesh, by_geometry = _rebuilt(sail, connectivity=sail.connectivity), _rebuilt(sail)
    assert by_mesh.parents_guessed == "mesh" and by_geometry.parents_guessed == "geometry"
    for guessed, how in ((by_mesh, "along the mesh's edges"), (by_geometry, "by geometry alone")):
        with pytest.warns(sailcore.GuessedPathTreeWarning) as record:
            sim = Simulator(guessed, loads=[SolarPressure()])
            sim.run(2.0)
            sim.step(0.5)
        mine = [w for w in record if w.category is sailcore.GuessedPathTreeWarning]
        assert len(mine) == 1, [str(w.message) for w in mine]
        msg = str(mine[0].message)
        assert how in msg and repr(guessed) in msg and "parents=" in msg, msg
        assert issubclass(sailcore.GuessedPathTreeWarning, UserWarning)
    with warnings.catch_warnings():
        warnings.simplefilter("error", sailcore.GuessedPathTreeWarning)
        Simulator(sail)  # given parents
        Simulator(by_geometry, formulation="conventional")  # no tree used
        Simulator(_rebuilt(sail, parents=sail.parents))
        Simulator(sailcore.Model(by_geometry, formulation="conventional"))


def test_the_guess_mark_survives_pickle_npz_and_the_neutral_format(tmp_path):
    import pickle

    body = examples.boom_cross(n_elements=3, n_modes=3)
    guessed = _rebuilt(body)  # boom_cross has connectivity; without it: by geometry
    assert guessed.parents_guessed == "geometry"
    back = pickle.loads(pickle.dumps(guessed))
    assert back.parents_guessed == "geometry" and np.array_equal(back.parents, guessed.parents)
    guessed.save(tmp_path / "g.npz")
    assert ModalBody.load(tmp_path / "g.npz").parents_guessed == "geometry"
    imported = interop.read_modes_npz(interop.write_modes_npz(tmp_path / "n.npz", guessed))
    assert imported.parents_guessed == "geometry"
    again = imported.body(orthonormalize=False)
    assert again.parents_guessed == "geometry" and np.array_equal(again.parents, guessed.parents)
    with pytest.warns(sailcore.GuessedPathTreeWarning):
        Simulator(again)
    # a given tree stays given through the same round trips
    assert pickle.loads(pickle.dumps(body)).parents_guessed is None
    body.save(tmp_path / "b.npz")
    assert ModalBody.load(tmp_path / "b.npz").parents_guessed is None
    assert interop.read_modes_npz(interop.write_modes_npz(tmp_path / "m.npz", body)).parents_guessed is None
    # a damaged mark is refused naming the file
    f = dict(np.load(tmp_path / "g.npz"))
    f["parents_guessed"] = np.array("nearest")
    np.savez(tmp_path / "bad.npz", **f)
    with pytest.raises(InputError, match="bad.npz.*parents_guessed"):
        ModalBody.load(tmp_path / "bad.npz")
    f = dict(np.load(tmp_path / "n.npz"))
    f["parents_guessed"] = np.array([1.0])
    np.savez(tmp_path / "bad2.npz", **f)
    with pytest.raises(InputError, match="bad2.npz.*parents_guessed"):
        interop.read_modes_npz(tmp_path / "bad2.npz")


def test_held_probe_forces_are_point_forces_and_a_checkpoint_keeps_them():
    body = examples.skewed_cross(n_modes=3, per_boom=6, length=20.0)
    vane = np.array([1e-3, 0.0, 0.02])
    a, b = Simulator(body), Simulator(body, loads=[PointForce("tip2", vane)])
    a.set_probe_forces({"tip2": vane})
    assert set(a.probe_forces) == set(body.probes) and np.array_equal(a.probe_forces["tip2"], vane)
    for _ in range(10):
        a.step(0.5)
        b.step(0.5)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-13 * np.abs(b.q).max())
    c = Simulator.restore(pickle_round(a.checkpoint()))
    assert np.array_equal(c.probe_forces["tip2"], vane)
    for sim in (a, c):
        sim.step(0.5)
    assert np.array_equal(a.q, c.q)
    with pytest.raises(InputError, match="probe_forces.*'tip9'"):
        a.set_probe_forces({"tip9": vane})
    with pytest.raises(InputError, match=r"probe_forces\['tip1'\]"):
        a.set_probe_forces({"tip1": (1.0, 2.0)})
    with pytest.raises(InputError, match="probe_forces"):
        a.set_probe_forces({"tip1": (1.0, float("nan"), 0.0)})
    assert np.array_equal(a.probe_forces["tip2"], vane)  # refused: unchanged
    a.set_probe_forces(None)
    assert a.probe_forces == {}


def pickle_round(x):
    import pickle

    return pickle.loads(pickle.dumps(x))
