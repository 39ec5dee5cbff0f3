"""Sweeps (sailcore.sweep) and the per-run models and loads of run_batch they stand on."""

import pickle
import warnings

import numpy as np
import pytest

import sailcore
from sailcore import InputError, PointForce, Simulator, SolarPressure, examples
from sailcore.scenario import EXAMPLES_DIR, load_scenario
from sailcore.sweeps import Case, FixedModesWarning, SailStructure, from_scenario, grid, monte_carlo, sweep

P = sailcore.PAPER_PRESSURE
OPTS = dict(rtol=1e-8, atol=1e-10)
T_EVAL = np.linspace(0.0, 30.0, 7)
#: A structure coarse enough to analyse in 0.1 s.
COARSE = {"film_divisions": 4, "boom_elements": 6}


@pytest.fixture(scope="module")
def body():
    return examples.boom_cross()


def arrays_equal(a, b) -> bool:
    ka, kb = a.arrays(), b.arrays()
    return ka.keys() == kb.keys() and all(np.array_equal(ka[k], kb[k]) for k in ka)


def alone(body_or_model, state=None, controls=None, t_end=30.0, **sim):
    s = Simulator(body_or_model, **sim)
    s.set_state(**(state or {}))
    if controls:
        s.set_controls(**controls)
    return s.run(t_end, t_eval=T_EVAL, **OPTS)


# -- run_batch: per-run loads and models -----------------------------------------------------
def test_run_batch_loads_per_run_equal_runs_with_those_loads(body):
    sim = Simulator(body, loads=[SolarPressure(P)], damping=0.01)
    tip = PointForce("tip3", (0.0, 0.0, 0.01), follower=True)
    per_run = [None, [SolarPressure(2 * P)], [SolarPressure(P), tip], []]
    states = [{"omega": [0.0, 1e-4 * i, 0.0]} for i in range(4)]
    out = sailcore.run_batch(sim, states, 30.0, t_eval=T_EVAL, loads_per_run=per_run, n_threads=2, **OPTS)
    assert out.n_threads == 2 and out.errors == [None] * 4
    for i, loads in enumerate(per_run):
        ref = alone(body, states[i], loads=[SolarPressure(P)] if loads is None else loads, damping=0.01)
        assert arrays_equal(out[i], ref), i  # the damping of the simulator's model is kept
    assert not np.array_equal(out[0].q, out[1].q)
    # One run: one thread; None: all cores, never more than the runs.
    assert sailcore.run_batch(sim, [{}], 1.0).n_threads == 1
    assert sailcore._core.batch_thread_count(5, 0) == min(5, __import__("os").cpu_count())


def test_run_batch_models_of_their_own_start_at_rest(body):
    sim = Simulator(body, loads=[SolarPressure(P)])
    sim.set_state(omega=[0.0, 1e-3, 0.0])  # the runs with a model of their own do not see this
    other = sailcore.Model(examples.skewed_cross(2, 4, 10.0), formulation="conventional", loads=(SolarPressure(3 * P),))
    damped = sailcore.Model(body, loads=(SolarPressure(P),), damping=[0.0, 0.05, 0.1])
    models = [None, other, damped]
    states = [{}, {"q": [0.01, 0.0]}, {"qdot": [0.0, 0.001, 0.0]}]
    controls = [{}, {"torque": [0.0, 0.0, 1e-3]}, {"force": [0.1, 0.0, 0.0]}]
    out = sailcore.run_batch(sim, states, 30.0, t_eval=T_EVAL, models=models, controls=controls, **OPTS)
    assert arrays_equal(out[0], alone(body, {"omega": [0.0, 1e-3, 0.0]}, loads=[SolarPressure(P)]))
    assert arrays_equal(out[1], alone(other, states[1], controls[1]))
    assert arrays_equal(out[2], alone(damped, states[2], controls[2]))
    assert out[1].formulation == "conventional" and out[1].q.shape[1] == 2
    # Per-run loads go on top of per-run models.
    both = sailcore.run_batch(sim, [{}], 30.0, t_eval=T_EVAL, models=[other], loads_per_run=[[SolarPressure(P)]], **OPTS)
    assert arrays_equal(both[0], alone(examples.skewed_cross(2, 4, 10.0), formulation="conventional", loads=[SolarPressure(P)]))


def test_run_batch_per_run_inputs_are_checked_by_name(body):
    sim = Simulator(body, loads=[SolarPressure(P)])
    with pytest.raises(InputError, match=r"loads\[1\]\[0\]\.probe") as e:
        sailcore.run_batch(sim, [{}, {}], 1.0, loads_per_run=[None, [PointForce("tip9", (0, 0, 1.0))]])
    assert e.value.index == 1
    with pytest.raises(InputError, match="models"):
        sailcore.run_batch(sim, [{}, {}], 1.0, models=[None])
    with pytest.raises(InputError, match=r"models\[0\]"):
        sailcore.run_batch(sim, [{}], 1.0, models=["model"])
    with pytest.raises(TypeError, match=r"loads\[0\]"):
        sailcore.run_batch(sim, [{}], 1.0, loads_per_run=[[3.0]])
    other = sailcore.Model(examples.skewed_cross(2, 4, 10.0))
    with pytest.raises(InputError, match=r"initial_states\[0\]\.q"):  # checked against the run's own model
        sailcore.run_batch(sim, [{"q": [0.0, 0.0, 0.0]}], 1.0, models=[other])


# -- making cases ----------------------------------------------------------------------------------
def test_grid_is_the_product_of_its_axes_and_records_the_values(body):
    base = Case(body, t_end=10.0, loads=(SolarPressure(P), PointForce("tip3", (0, 0, 0.01))))
    cases = grid(base, {"initial.omega": [[0, 0, 0], [0, 1e-4, 0]]}, pressure=[P, 2 * P], damping=[None, 0.02, 0.05])
    assert len(cases) == 12
    assert [dict(c.values)["damping"] for c in cases[:3]] == [None, 0.02, 0.05]  # the last axis fastest
    c = cases[5]
    assert dict(c.values) == {"initial.omega": [0, 0, 0], "pressure": 2 * P, "damping": 0.05}
    assert c.pressures() == [2 * P] and isinstance(c.loads[1], PointForce)
    assert dict(c.initial)["omega"] == (0, 0, 0)
    # Cases of one pressure share their loads (and so one model in the batch).
    assert cases[3].loads is cases[4].loads and cases[0].loads is not cases[3].loads
    # A loads axis before the pressure: each pressure on its own loads.
    tip = PointForce("tip1", (0, 0, 0.02))
    mixed = grid(base, loads=[(SolarPressure(P),), (SolarPressure(P), tip)], pressure=[2 * P])
    assert [len(c.loads) for c in mixed] == [1, 2] and all(c.pressures() == [2 * P] for c in mixed)
    with pytest.raises(InputError, match="invalid axis 'presure'"):
        grid(base, presure=[P])
    with pytest.raises(InputError, match="SailStructure"):
        grid(base, {"body.tip_cable_stress": [1e8]})
    with pytest.raises(InputError, match="varying"):
        grid(Case(body, loads=(SolarPressure(P, varying=True),)), pressure=[P])


def test_monte_carlo_draws_reproducibly_from_its_seed(body):
    base = Case(body, t_end=5.0)
    q = {"initial.q": lambda r: r.normal(0, 0.01, 3)}
    a = monte_carlo(base, 5, q, seed=3, pressure=lambda r: r.normal(P, 0.1 * P))
    b = monte_carlo(base, 5, q, seed=3, pressure=lambda r: r.normal(P, 0.1 * P))
    assert [c.pressures() for c in a] == [c.pressures() for c in b]
    assert len({c.pressures()[0] for c in a}) == 5
    rng = np.random.default_rng(3)  # drawn in axis order, case after case
    first_q, first_p = rng.normal(0, 0.01, 3), rng.normal(P, 0.1 * P)
    assert np.array_equal(dict(a[0].initial)["q"], first_q) and a[0].pressures() == [first_p]
    with pytest.raises(InputError, match="invalid n"):
        monte_carlo(base, 0, pressure=lambda r: P)


# -- running ------------------------------------------------------------------------------------------
def test_sweep_runs_each_case_as_its_own_simulator_would(body):
    base = Case(body, t_end=30.0, loads=(SolarPressure(P),), modes_pressure=P)
    cases = grid(base, {"initial.omega": [[0, 0, 0], [0, 2e-4, 0]]}, damping=[None, 0.03]) + grid(base, {"controls.torque": [[0, 0, 1e-3]]}, formulation=["conventional"])
    res = sweep(cases, t_eval=T_EVAL, metrics={"q0_end": lambda r: r.q[-1, 0]}, probes=("tip1", "tip3"), n_threads=2, **OPTS)
    assert res.n_threads == 2 and len(res) == 5
    for c, r in zip(cases, res.results):
        ref = alone(body, dict(c.initial), dict(c.controls), loads=list(c.loads), formulation=c.formulation, damping=c.damping)
        assert arrays_equal(r, ref)
    t = res.table
    assert list(t.index) == [0, 1, 2, 3, 4] and t.ok.all()
    assert t["initial.omega"].shape == (5, 3) and np.isnan(t["initial.omega"][4]).all()  # not an axis of the last case
    assert np.array_equal(t["damping"][:4], [np.nan, 0.03, np.nan, 0.03], equal_nan=True)
    assert np.array_equal(t.q0_end, [r.q[-1, 0] for r in res.results])
    assert np.array_equal(t.max_deflection_tip3, [np.max(np.abs(r.probe("tip3")[:, 2])) for r in res.results])
    # The spinning runs turn: rotation angle ~ ω t (the flexible modes add a little).
    assert t.rotation_angle[2] == pytest.approx(2e-4 * 30.0, rel=0.05) and t.rotation_angle[0] < 1e-9
    assert t.nfev.dtype.kind == "i" and np.all(t.nfev > 0)


def test_a_failing_case_is_a_row_with_ok_false_not_an_exception(body):
    cases = [Case(body, t_end=30.0, loads=(SolarPressure(P),)), Case(body, t_end=1e6, loads=(SolarPressure(P),))]
    res = sweep(cases, max_steps=50, t_eval=None)
    assert list(res.table.ok) == [True, False]
    assert isinstance(res.errors[1], sailcore.IntegrationError) and res.results[1].t[-1] < 1e6
    assert res.errors[1].index == 1 and res.errors[1].result is res.results[1]
    # The same through an executor of other processes: the failure pickles, named in the sweep.
    import concurrent.futures
    import multiprocessing

    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        remote = sweep(cases, executor=pool, chunk_size=1, max_steps=50, t_eval=None)
    e = remote.errors[1]
    assert list(remote.table.ok) == [True, False] and remote.errors[0] is None
    assert isinstance(e, sailcore.IntegrationError) and (e.index, e.t, str(e)) == (1, res.errors[1].t, str(res.errors[1]))
    assert arrays_equal(remote.results[1], res.results[1])


def test_fixed_modes_warn_at_another_pressure_and_the_fe_table_answers(body):
    base = Case(SailStructure(COARSE), t_end=200.0, formulation="conventional", loads=(SolarPressure(P),))
    cases = grid(base, pressure=[P, 2 * P])
    with pytest.warns(FixedModesWarning, match=r"1 of 2 cases .*frequency_table"):
        fixed = sweep(cases, t_eval=np.linspace(0, 200, 21), **OPTS)
    # Fixed modes: twice the pressure, exactly twice the deflection (conventional formulation).
    d = fixed.table.max_deflection_tip1
    assert d[1] / d[0] == pytest.approx(2.0, rel=1e-6)
    # The load-dependent stiffness: the film stiffens, the deflection grows less than the load.
    with warnings.catch_warnings():
        warnings.simplefilter("error", FixedModesWarning)
        revised = sweep(grid(dataclass_replace(base, stiffness_table="fe"), pressure=[P, 2 * P]),
                        t_eval=np.linspace(0, 200, 21), **OPTS)
        sweep([base], t_eval=[0.0, 10.0])  # at the modes' own pressure: no warning
        sweep(grid(Case(body, loads=(SolarPressure(P),)), pressure=[2 * P]), t_eval=[0.0, 1.0])  # unknown: no warning
    table = revised.cases[0].stiffness_table
    assert np.allclose(table.loads, np.linspace(0.0, 2.0, 6)) and table.reference_pressure == P
    r = revised.table.max_deflection_tip1
    assert r[1] / r[0] != pytest.approx(2.0, rel=1e-3)
    # At the modes' own pressure the table gives back (nearly) the same run.
    assert r[0] == pytest.approx(d[0], rel=0.05)


def dataclass_replace(case, **kw):
    import dataclasses

    return dataclasses.replace(case, **kw)


def test_prestress_axis_builds_each_structure_once(body):
    base = Case(SailStructure(COARSE), t_end=20.0, loads=(SolarPressure(P),))
    cases = grid(base, {"body.tip_cable_stress": [1.2e8, 2.4e8]})
    res = sweep(cases, t_eval=[0.0, 20.0])
    b0, b1 = (c.body.body() for c in cases)
    assert b0 is cases[0].body.body()  # cached
    assert b1.frequencies_hz[1] > b0.frequencies_hz[1]  # tighter cables, stiffer sail
    assert list(res.table["body.tip_cable_stress"]) == [1.2e8, 2.4e8]
    assert res.table.max_deflection_tip1[1] < res.table.max_deflection_tip1[0]
    assert pickle.loads(pickle.dumps(cases[1])).body == cases[1].body
    with pytest.raises(InputError, match="tip_cable_stres"):
        SailStructure({"tip_cable_stres": 1.0})


def test_a_scenario_becomes_base_cases_and_the_sweep_repeats_its_run():
    scenario = load_scenario(EXAMPLES_DIR / "boom_cross.toml")
    cases, options = from_scenario(scenario)
    assert [c.label for c in cases] == [v.label for v in scenario.variants]
    runs = scenario.run(t_end=40.0)
    options["t_eval"] = scenario.sample_times(40.0)
    res = sweep(grid(cases, t_end=[40.0]), **options)
    for c, r in zip(cases, res.results):
        assert arrays_equal(r, runs.results[c.label])
    assert list(res.table.label) == list(runs.results)


def test_the_table_converts_to_pandas(body):
    pd = pytest.importorskip("pandas")
    res = sweep(grid(Case(body, t_end=5.0), {"initial.omega": [[0, 0, 1e-4]]}), t_eval=[0.0, 5.0])
    df = res.to_pandas()
    assert isinstance(df, pd.DataFrame) and "initial.omega_2" in df.columns and df["initial.omega_2"][0] == 1e-4


# -- on a cluster ---------------------------------------------------------------------------------------
def test_a_local_dask_cluster_gives_the_serial_results_bit_for_bit(body):
    distributed = pytest.importorskip("distributed")
    cases = grid(Case(body, t_end=30.0, loads=(SolarPressure(P), PointForce("tip3", (0, 0, 0.01), follower=True))),
                 {"initial.q": [[0.0, 0.0, 0.0], [0.01, 0.0, -0.01]]}, pressure=[0.5 * P, P, 2 * P], damping=[None, 0.02])
    cases += [Case(SailStructure(COARSE), t_end=30.0, loads=(SolarPressure(P),), stiffness_table="fe")]
    serial = sweep(cases, t_eval=T_EVAL, n_threads=1, **OPTS)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, worker_dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = sweep(cases, executor=client.get_executor(), t_eval=T_EVAL, chunk_size=3, **OPTS)
        workers = {w for w in client.run(lambda: __import__("os").getpid()).values()}
    assert remote.n_tasks == 5 and len(workers) == 2
    for a, b in zip(serial.results, remote.results):
        assert arrays_equal(a, b)
    for name in serial.table.dtype.names:
        col = serial.table[name]
        assert np.array_equal(col, remote.table[name], equal_nan=col.dtype.kind == "f"), name
