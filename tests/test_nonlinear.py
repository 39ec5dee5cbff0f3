"""The nonlinear reduced model (``formulation="nonlinear"``, docs/formulation.md §14) against
the FE's own statics, an independent NumPy evaluation of its polynomial, its conservation
laws, the linear model at small amplitude and the full FE model in time (a coarse mesh)."""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest
import scipy.optimize

import sailcore
from sailcore.comparison import errors

P = sailcore.PAPER_PRESSURE
MESH = dict(film_divisions=2, boom_elements=6)  # the coarse mesh CI can afford in time


@pytest.fixture(scope="module")
def sail():
    return sailcore.SquareSail(**MESH)


@pytest.fixture(scope="module")
def loads():
    return [sailcore.SolarPressure(P), sailcore.PointForce("tip3", [0.0, 0.0, 0.01], follower=True)]


@pytest.fixture(scope="module")
def body(sail, loads):
    return sail.nonlinear_body(3, loads)


#: the tip-3 rotational-inertia, tip-3 and inertia-z corrections of ``body`` (its coordinates:
#: mode 1, mode 2, pressure, inertia rotation (tip3), tip3, inertia z)
QUASI_STATIC = [3, 4, 5]


def restoring_force(body, q):
    """g(q) = Ω² q + B qq + A qqq from the body's arrays (the NumPy oracle of the Rust path)."""
    B, A = body.restoring_quadratic, body.restoring_cubic
    return body.omega**2 * q + np.einsum("ijk,j,k->i", B, q, q) + np.einsum("ijkl,j,k,l->i", A, q, q, q)


def displacement(body, node, q):
    return body.modes[node] @ q + 0.5 * np.einsum("akl,k,l->a", body.expansion[node], q, q)


def rom_static(body, pressure):
    """The reduced model's hub-fixed equilibrium under a uniform pressure: g(q) = Ψ(q)ᵀ F."""
    F = pressure * body.area[:, None] * body.normals

    def residual(q):
        psi = body.modes + np.einsum("iakl,l->iak", body.expansion, q)
        return restoring_force(body, q) - np.einsum("iak,ia->k", psi, F)

    q0 = np.einsum("iak,ia->k", body.modes, F) / body.omega**2
    q, info, ok, msg = scipy.optimize.fsolve(residual, q0, xtol=1e-13, full_output=True)
    assert ok == 1, msg
    return q


def test_n_modes_2_completes_the_tilting_pair_and_gives_the_same_body(sail, loads, body):
    # the two lowest modes cut the degenerate tilting pair: it is completed and turned to the
    # tips before the excited modes are chosen, so the body is the one of n_modes=3
    two = sail.nonlinear_body(2, loads)
    np.testing.assert_array_equal(two.modes, body.modes)
    np.testing.assert_array_equal(two.restoring_cubic, body.restoring_cubic)
    lowest = sail.nonlinear_body(3, loads, modes="lowest", combined=False)
    assert lowest.n_modes == 7  # the tilt about x kept
    with pytest.raises(ValueError, match="modes"):
        sail.nonlinear_body(3, loads, modes="all")


def test_the_body_has_the_modes_and_the_load_corrections_as_coordinates(body):
    # the two of the 3 lowest modes these loads excite (mode 1, the tilt about y) + pressure,
    # tip3, inertia z, the rotational inertia of the tip-3 force's torque
    assert body.is_nonlinear and body.n_modes == 6
    f = body.frequencies_hz
    assert np.all(np.diff(f[:2]) >= -1e-12) and np.all(f > 0)
    tip2, tip3 = body.probes["tip2"], body.probes["tip3"]
    assert abs(body.modes[tip2, 2, 1]) < 1e-9 * abs(body.modes[tip3, 2, 1])  # the tilt about y
    # one K- and M-orthonormal basis: the modal mass is the identity
    np.testing.assert_allclose(body.modal_mass, np.eye(6), atol=1e-8)
    # the expansion adds nothing along the basis (Φᵀ M E = 0): q stays the modal projection
    proj = np.einsum("i,iak,iabc->kbc", body.mass, body.modes, body.expansion)
    assert np.max(np.abs(proj)) < 1e-9 * np.max(np.abs(body.expansion))
    # fully symmetric polynomial tensors (a potential)
    B, A = body.restoring_quadratic, body.restoring_cubic
    np.testing.assert_allclose(B, B.transpose(1, 0, 2))
    np.testing.assert_allclose(B, B.transpose(2, 1, 0))
    np.testing.assert_allclose(A, A.transpose(1, 0, 2, 3))
    np.testing.assert_allclose(A, A.transpose(3, 1, 2, 0))
    assert np.all(body.fitted_range > 0)


@pytest.mark.parametrize("level", [0.2, 0.5, 1.0, 1.5, 2.0])
def test_the_static_path_is_the_fe_one_within_one_percent(sail, body, level):
    """Hub fixed, uniform pressure at five levels: tip-1 deflection of the reduced model's
    equilibrium against the FE's own nonlinear statics (``analyze``, a separate solve)."""
    tip = body.probes["tip1"]
    flat = sail.analyze(0.0, 1).body.nodes[tip]
    fe = sail.analyze(level * P, 1, reference="loaded").body.nodes[tip] - flat
    u = displacement(body, tip, rom_static(body, level * P))
    assert abs(u[2] - fe[2]) < 0.01 * abs(fe[2]), (u, fe)
    # and the stretching (in-plane shortening along the boom) from the expansion
    assert np.sign(u[0]) == np.sign(fe[0]) and abs(u[0] - fe[0]) < 0.1 * abs(fe[0]), (u, fe)


def test_a_linear_model_misses_the_static_path(sail, body):
    """The same basis without the nonlinear terms (what a linear model of the flat state
    gives): the check above is not passed by any model."""
    tip = body.probes["tip1"]
    flat = sail.analyze(0.0, 1).body.nodes[tip]
    fe = sail.analyze(2.0 * P, 1, reference="loaded").body.nodes[tip] - flat
    F = 2.0 * P * body.area[:, None] * body.normals
    q_lin = np.einsum("iak,ia->k", body.modes, F) / body.omega**2
    assert abs(body.modes[tip, 2] @ q_lin - fe[2]) > 0.04 * abs(fe[2])


def test_the_restoring_force_agrees_with_the_condensed_fe_statics(sail, body):
    """Two routes to the restoring force: the condensation fit (from the FE's equilibria under
    the load cases) against STEP with the in-plane motion condensed: the FE's statics with
    the modal amplitudes prescribed (Φᵀ M u = q, the Lagrange multipliers being the modal
    force), at points the fit did not sample: on the static pressure path and off it in the
    tilting coordinates, where the dynamics goes (docs/validation.md: far from the load path
    the two part, and the fitted range is per coordinate, not a box)."""
    r = body.fitted_range
    path = [rom_static(body, lam * P) for lam in (0.5, 1.0, 2.0)]
    # (off the path in the tip-3 correction coordinate the routes part by 15 %: validation.md)
    e = np.eye(body.n_modes)
    off = [path[1] + 0.3 * r[1] * e[1], path[2] - 0.3 * r[1] * e[1]]  # the tilt about y, both ways
    points = path + off
    g_fe = sail.condensed_restoring_force(body, np.array(points))
    for q, g in zip(points, g_fe):
        err = np.max(np.abs(restoring_force(body, q) - g)) / np.max(np.abs(g))
        lin = np.max(np.abs(body.omega**2 * q - g)) / np.max(np.abs(g))
        assert err < 0.08, (q, err)  # measured 0.1-5.7 % on this mesh
        assert lin > 3 * err and lin > 0.15, (q, err, lin)  # the nonlinear part is there and right


def test_the_rust_right_hand_side_is_the_numpy_polynomial(body):
    """With the frame held (prescribed zero rotation) and nothing else acting, q̈ = −g(q)
    minus the rigid coupling, which is zero here: compare one step's start with the oracle."""
    sim = sailcore.Simulator(body, formulation="nonlinear", prescribed_omega=lambda t: np.zeros(3))
    q0 = 0.3 * body.fitted_range * np.array([1, -1, 0.5, 1, -0.5, 0.8, 0.6])[:body.n_modes]
    sim.set_state(q=q0)
    dt = 1e-4
    sim.step(dt, substeps=1)
    qdd = 2 * (sim.q - q0) / dt**2
    np.testing.assert_allclose(qdd, -restoring_force(body, q0), rtol=2e-3, atol=1e-3 * np.max(np.abs(restoring_force(body, q0))))


def test_free_motion_conserves_energy_and_momenta(body):
    sim = sailcore.Simulator(body, formulation="nonlinear")
    sim.set_state(q=0.2 * body.fitted_range * np.array([1, 0.5, -0.5, 1, 0.3, 1, -0.4])[:body.n_modes], omega=[0.001, -0.002, 0.003])
    res = sim.run(300.0, rtol=1e-10, atol=1e-12, t_eval=np.linspace(0, 300, 61))
    e = res.energy
    assert np.max(np.abs(e - e[0])) < 1e-7 * abs(e[0])
    h = res.angular_momentum
    assert np.max(np.linalg.norm(h - h[0], axis=1)) < 1e-7 * np.linalg.norm(h[0])


def test_at_small_amplitude_it_is_the_linear_model_of_its_basis(body, loads):
    linear = sailcore.ModalBody(body.nodes, body.mass, body.modes, body.omega, rotations=body.rotations, area=body.area,
                                normals=body.normals, probes=body.probes, parents=body.parents)
    small = [sailcore.SolarPressure(1e-4 * P), sailcore.PointForce("tip3", [0.0, 0.0, 1e-6], follower=True)]
    t = np.linspace(0, 200, 201)
    a = sailcore.Simulator(body, formulation="nonlinear", loads=small).run(200.0, rtol=1e-10, atol=1e-14, t_eval=t)
    b = sailcore.Simulator(linear, formulation="conventional", loads=small).run(200.0, rtol=1e-10, atol=1e-14, t_eval=t)
    wa, wb = a.probe("tip1")[:, 2], b.probe("tip1")[:, 2]
    assert np.max(np.abs(wa - wb)) < 2e-3 * np.max(np.abs(wb))
    # at the real loads they differ by far more: the nonlinearity matters there
    a = sailcore.Simulator(body, formulation="nonlinear", loads=loads).run(200.0, t_eval=t)
    b = sailcore.Simulator(linear, formulation="conventional", loads=loads).run(200.0, t_eval=t)
    wa, wb = a.probe("tip1")[:, 2], b.probe("tip1")[:, 2]
    assert np.max(np.abs(wa - wb)) > 3e-2 * np.max(np.abs(wb))


def test_against_the_full_fe_model_over_400_s(sail, body, loads):
    """Maneuver 2 on the coarse mesh: the full nonlinear FE transient and the nonlinear
    reduced model (docs/validation.md has the default mesh and the other cases)."""
    t = np.arange(0.0, 400.25, 0.5)
    full = sail.transient(400.0, loads=loads, t_eval=t)
    red = sailcore.Simulator(body, formulation="nonlinear", loads=loads).run(400.0, rtol=1e-8, atol=1e-10, t_eval=t)
    e = errors(full, red, kind="rotational", frequency_hz=float(body.frequencies_hz[0]))
    wf, wr = full.probe("tip1")[:, 2], red.probe("tip1")[:, 2]
    assert abs(np.max(wr) - np.max(wf)) < 0.05 * np.max(wf)
    assert e["deflection_rms"] < 0.05 * e["deflection_full_peak"]
    assert abs(e["phase_deg"]) < 5.0
    assert e["stretching_rel"] < 0.25
    # the tip force's and inertia corrections quasi-static (docs/formulation.md §14): closer
    # to the full model in RMS and stretching (measured 2.0 against 2.5 %, 7 against 10 %)
    qs = sailcore.Simulator(body, formulation="nonlinear", loads=loads, quasi_static=QUASI_STATIC).run(
        400.0, rtol=1e-8, atol=1e-10, t_eval=t)
    eq = errors(full, qs, kind="rotational", frequency_hz=float(body.frequencies_hz[0]))
    assert eq["deflection_rms"] < 0.9 * e["deflection_rms"]
    assert eq["stretching_rel"] < 0.85 * e["stretching_rel"]
    assert abs(eq["phase_deg"]) < 5.0


def test_a_run_beyond_the_fitted_range_warns(body):
    sim = sailcore.Simulator(body, formulation="nonlinear", loads=[sailcore.SolarPressure(4 * P)])
    with pytest.warns(sailcore.FittedRangeWarning, match="fitted range"):
        sim.run(60.0)
    sim = sailcore.Simulator(body, formulation="nonlinear", loads=[sailcore.SolarPressure(P)])
    with warnings.catch_warnings():
        warnings.simplefilter("error", sailcore.FittedRangeWarning)
        sim.run(60.0)


def test_it_saves_loads_pickles_steps_linearises_and_checkpoints(body, loads, tmp_path):
    path = tmp_path / "nl.npz"
    body.save(path)
    back = sailcore.ModalBody.load(path)
    again = pickle.loads(pickle.dumps(body))
    for b in (back, again):
        assert b.is_nonlinear
        for name in ("expansion", "restoring_quadratic", "restoring_cubic", "fitted_range", "modes", "omega"):
            np.testing.assert_array_equal(getattr(b, name), getattr(body, name))
    sim = sailcore.Simulator(back, formulation="nonlinear", loads=loads)
    ref = sailcore.Simulator(body, formulation="nonlinear", loads=loads)
    for s in (sim, ref):
        for _ in range(5):
            s.step(2.0, torque=[0.0, 1e-3, 0.0])
    np.testing.assert_array_equal(sim.q, ref.q)
    c = sim.checkpoint()
    sim.step(2.0)
    other = sailcore.Simulator.restore(pickle.loads(pickle.dumps(c)))
    other.step(2.0)
    np.testing.assert_array_equal(sim.q, other.q)
    lin = ref.linearize(inputs=("torque",), outputs=("attitude", "q"))
    assert lin.A.shape[0] == lin.A.shape[1] and np.all(np.isfinite(lin.A))
    fresh = sailcore.Simulator(body, formulation="nonlinear", loads=loads)
    batch = sailcore.run_batch(fresh, [{"q": 0.1 * body.fitted_range}, {}], [10.0, 20.0])
    assert len(batch) == 2 and batch[1].t[-1] == 20.0
    fresh.set_state(q=0.1 * body.fitted_range)
    np.testing.assert_allclose(batch[0].q[-1], fresh.run(10.0).q[-1], rtol=1e-9, atol=1e-12)


def test_linearize_at_a_deformed_state_is_the_difference_of_the_right_hand_side(body, loads):
    """A, the dual-number derivative of the right-hand side with the polynomial g(q) and the
    quadratic expansion in it, against central differences of that right-hand side's values
    (the nominal accelerations ``residual`` at states moved by ±h), about a deformed,
    spinning, moving state under the paper's loads: the rows of the accelerations, the
    columns of q, ω and q̇ (where the nonlinear terms enter)."""
    n = body.n_modes
    rng = np.random.default_rng(7)
    state = dict(q=0.4 * body.fitted_range * rng.uniform(-1, 1, n), qdot=1e-3 * body.fitted_range * rng.uniform(-1, 1, n),
                 omega=np.array([2e-3, -1e-3, 3e-3]))
    sim = sailcore.Simulator(body, formulation="nonlinear", loads=loads)
    sim.set_state(**state)
    lin = sim.linearize(inputs=(), outputs=())
    acc = slice(6 + n, 12 + 2 * n)  # rows of [v̇, ω̇, q̈]
    columns = [("q", k, 6 + k, 1e-4 * body.fitted_range[k]) for k in range(n)]
    columns += [("omega", k, 9 + n + k, 1e-6) for k in range(3)]
    columns += [("qdot", k, 12 + n + k, 1e-4 * body.fitted_range[k]) for k in range(n)]
    scale = np.abs(lin.A[acc]).max(axis=1)
    nonlinear_part = 0.0
    for name, k, col, h in columns:
        moved = []
        for sign in (1.0, -1.0):
            s = {key: np.array(v, dtype=float) for key, v in state.items()}
            s[name][k] += sign * h
            moved.append(np.asarray(sim.linearize(inputs=(), outputs=(), state=s).residual))
        fd = (moved[0] - moved[1]) / (2 * h)
        np.testing.assert_array_less(np.abs(fd - lin.A[acc, col]), 1e-5 * scale + 1e-14, err_msg=f"column {name}[{k}]")
        if name == "q":
            # how far the stiffness column is from the linear −Ω² e_k: the polynomial's share
            lin_col = np.zeros(len(scale))
            lin_col[6 + k] = -body.omega[k] ** 2
            nonlinear_part = max(nonlinear_part, np.max(np.abs(lin.A[acc, col] - lin_col)) / body.omega[k] ** 2)
    assert nonlinear_part > 0.05  # the deformed state's tangent is not the linear one


def test_a_nonlinear_body_under_a_linear_formulation_says_its_fit_is_unused(body):
    with pytest.warns(UserWarning, match="formulation='nonlinear'"):
        sailcore.Simulator(body, formulation="foreshortening")
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        sailcore.Simulator(body, formulation="nonlinear")


def test_bad_nonlinear_input_is_refused_by_name(body, sail):
    with pytest.raises(ValueError, match="formulation"):
        sailcore.Simulator(sail.analyze(P, 3).body, formulation="nonlinear")
    with pytest.raises(ValueError, match="stiffness_table"):
        sailcore.Simulator(body, formulation="nonlinear", stiffness_table=([0, 1], [[1e-3], [1.1e-3]]))
    args = (body.nodes, body.mass, body.modes, body.omega)
    with pytest.raises(ValueError, match="restoring_cubic"):
        sailcore.ModalBody(*args, expansion=body.expansion, restoring_quadratic=body.restoring_quadratic)
    b = np.array(body.restoring_quadratic)
    b[0, 1, 2] += 1.0
    with pytest.raises(ValueError, match="restoring_quadratic.*symmetric"):
        sailcore.ModalBody(*args, expansion=body.expansion, restoring_quadratic=b, restoring_cubic=body.restoring_cubic)
    with pytest.raises(ValueError, match="normalize"):
        sailcore.ModalBody(*args, normalize=True, expansion=body.expansion, restoring_quadratic=body.restoring_quadratic,
                           restoring_cubic=body.restoring_cubic)
    with pytest.raises(ValueError, match="amplitude"):
        sail.nonlinear_body(3, amplitude=-1.0)


def test_static_corrections_in_analyze(sail):
    plain = sail.analyze(P, 3)
    res = sail.analyze(P, 3, static_correction=("pressure", "tip3", "inertia"))
    b = res.body
    assert b.n_modes > 3 and b.n_modes <= 3 + 2 + 6
    np.testing.assert_allclose(b.frequencies_hz[:3], plain.frequencies_hz, rtol=1e-8)
    np.testing.assert_allclose(b.modal_mass, np.eye(b.n_modes), atol=1e-8)
    # the static response to a tip-3 force is in the span: the basis' compliance there is the
    # FE's K⁻¹, which three modes alone fall far short of (a point load needs many modes)
    tip = b.probes["tip3"]
    compliance = lambda phi, w: np.sum(phi[tip, 2] ** 2 / w**2)  # noqa: E731
    with_corr, modes_only = compliance(b.modes, b.omega), compliance(b.modes[:, :, :3], b.omega[:3])
    assert with_corr > 1.5 * modes_only, (with_corr, modes_only)
    with pytest.raises(ValueError, match=r"static_correction\[0\]"):
        sail.analyze(P, 3, static_correction=("nowhere",))


def test_scenarios_run_the_nonlinear_formulation(sail):
    """The TOML scenario's "nonlinear" variant is the fit of its own sail over its own loads,
    run as Simulator runs it: the same body through Simulator directly gives the same run, and
    the deflection has the size of the FE's static solution (a free undamped sail released
    under a step of pressure swings between about zero and a little over twice it)."""
    from sailcore.scenario import parse_scenario

    sc = parse_scenario({"body": {"kind": "square_sail", "n_modes": 3, "parameters": MESH},
                         "model": {"formulations": ["nonlinear", "foreshortening"]},
                         "loads": [{"type": "solar_pressure", "pressure": P}],
                         "integrator": {"t_end": 120.0}, "output": {"dt": 2.0}})
    runs = sc.run()
    res = runs.results["nonlinear"]
    body = sail.nonlinear_body(3, [sailcore.SolarPressure(P)])
    assert res.q.shape[1] == body.n_modes
    direct = sailcore.Simulator(body, formulation="nonlinear", loads=[sailcore.SolarPressure(P)])
    ref = direct.run(120.0, rtol=1e-6, atol=1e-9, t_eval=sc.sample_times())
    np.testing.assert_allclose(res.probe("tip1"), ref.probe("tip1"), rtol=0, atol=1e-9 * np.max(np.abs(ref.probe("tip1"))))
    w = res.probe("tip1")[:, 2]
    tip = body.probes["tip1"]
    # the FE's own static deflection of the free sail (inertia relief), a separate solve
    static = (sail.analyze(P, 1, reference="loaded", inertia_relief=True).body.nodes[tip] - sail.analyze(0.0, 1).body.nodes[tip])[2]
    # measured on this mesh: peak / static 2.03 (the full model's: 2.03), back to -0.006 m at 98 s
    assert 1.95 < np.max(w) / static < 2.2, (np.max(w), static)
    later = res.t > 0.5 / body.frequencies_hz[0]
    assert np.min(w[later]) < 0.05 * static, (np.min(w[later]), static)
    # and the foreshortening variant ran the linear body of the loaded state beside it
    assert runs.results["foreshortening"].q.shape[1] == 3


def test_inertia_correction_without_a_pressure_warns_that_it_adds_nothing(sail):
    tip = [sailcore.PointForce("tip3", [0.0, 0.0, 0.01], follower=True)]
    with pytest.warns(UserWarning, match="inertia_correction=True adds nothing"):
        a = sail.nonlinear_body(1, tip, inertia_correction=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        b = sail.nonlinear_body(1, tip)  # the default: only where there is a pressure
        sail.nonlinear_body(1, inertia_correction=True)  # the default loads: the pressure
    assert a.n_modes == b.n_modes


def test_quasi_static_coordinates_are_the_prototype_s_and_sit_at_their_root(body, loads):
    """The Rust quasi-static coordinates (``Simulator(..., quasi_static=...)``) against the
    NumPy/SciPy prototype of benches/nonlinear_quasi_static.py (Newton on the dynamic
    model's q̈_c through ``linearize``, DOP853 on the rest), and q̈_c = 0 at every sample."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).parent.parent / "benches"))
    import nonlinear_quasi_static as prototype

    t = np.arange(0.0, 60.25, 0.5)
    red = sailcore.Simulator(body, formulation="nonlinear", loads=loads, quasi_static=QUASI_STATIC).run(
        60.0, rtol=1e-10, atol=1e-12, t_eval=t)
    ref, q_ref, _ = prototype.quasi_static_run(body, loads, {}, t, QUASI_STATIC, rtol=1e-10, atol=1e-12)
    peak = np.max(np.abs(ref.probe("tip1")[:, 2]))
    assert np.max(np.abs(red.probe("tip1") - ref.probe("tip1"))) < 1e-6 * peak
    np.testing.assert_allclose(red.q, q_ref, rtol=0, atol=1e-6 * np.max(np.abs(q_ref)))
    assert np.all(red.qdot[:, QUASI_STATIC] == 0.0)
    assert np.max(np.abs(red.q[:, QUASI_STATIC])) > 0.01 * np.max(np.abs(red.q))  # measured 0.023
    dynamic = sailcore.Simulator(body, formulation="nonlinear", loads=loads)
    for i in (10, 60, 120):
        state = {"position": red.position[i], "quaternion": red.quaternion[i], "q": red.q[i],
                 "velocity": red.velocity[i], "omega": red.omega[i], "qdot": red.qdot[i]}
        acc = np.asarray(dynamic.linearize(inputs=(), outputs=(), state=state).residual)[6:]
        assert np.max(np.abs(acc[QUASI_STATIC])) < 1e-9 * np.max(np.abs(acc))
    # without quasi-static coordinates the run is the shipped model's, bit for bit
    a = sailcore.Simulator(body, formulation="nonlinear", loads=loads).run(20.0, t_eval=t[:41])
    b = sailcore.Simulator(body, formulation="nonlinear", loads=loads, quasi_static=[]).run(20.0, t_eval=t[:41])
    assert np.array_equal(a.q, b.q)


def test_quasi_static_coordinates_are_refused_where_they_have_no_meaning(body, loads):
    with pytest.raises(sailcore.InputError, match="quasi_static"):
        sailcore.Simulator(body, formulation="conventional", quasi_static=[3])
    for bad in ([6], [3, 3], list(range(6)), [-1], "3", [1.5]):
        with pytest.raises(sailcore.InputError, match="quasi_static"):
            sailcore.Simulator(body, formulation="nonlinear", loads=loads, quasi_static=bad)
    sim = sailcore.Simulator(body, formulation="nonlinear", loads=loads, quasi_static=QUASI_STATIC)
    assert sim.model.quasi_static == QUASI_STATIC
    with pytest.raises(sailcore.InputError, match="quasi_static"):
        sim.linearize()
    with pytest.raises(sailcore.InputError, match="LAWSON45"):
        sim.run(1.0, method="LAWSON45")
    again = pickle.loads(pickle.dumps(sim.model))
    assert again.quasi_static == QUASI_STATIC
    sim.step(1.0)
    assert sim.state["qdot"][3] == 0.0 and sim.state["q"][4] != 0.0
