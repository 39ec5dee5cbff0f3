"""Scenario files: parsing, field-by-field validation, variants, loads as sailcore objects."""

import math

import numpy as np
import pytest

import sailcore
from sailcore import examples
from sailcore.cli import DEFAULT_SCENARIO
from sailcore.scenario import EXAMPLES_DIR, ScenarioError, Variant, load_scenario, parse_scenario

SHIPPED = sorted(EXAMPLES_DIR.glob("*.toml"))


@pytest.fixture(scope="module")
def body():
    return examples.boom_cross(n_elements=4, n_modes=3)


def minimal(**tables):
    data = {"integrator": {"t_end": 10.0}}
    data.update(tables)
    return data


def test_the_three_maneuvers_and_the_example_body_are_shipped():
    names = {p.stem for p in SHIPPED}
    assert {"translational", "rotational", "long_term", "boom_cross"} <= names


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_scenarios_parse(path):
    sc = load_scenario(path)
    assert sc.integrator["t_end"] > 0 and sc.variants and sc.output["probes"][0] == "tip1"


def test_default_scenario_is_the_shipped_translational_one():
    a = parse_scenario(DEFAULT_SCENARIO)
    b = load_scenario(EXAMPLES_DIR / "translational.toml")
    for key in ("body", "variants", "loads", "initial", "integrator", "output"):
        assert repr(getattr(a, key)) == repr(getattr(b, key)), key


def test_maneuver_definitions_follow_the_paper():
    rot = load_scenario(EXAMPLES_DIR / "rotational.toml")
    force = [l for l in rot.loads if l["type"] == "point_force"][0]
    assert force["probe"] == "tip3" and force["follower"] and np.allclose(force["force"], [0, 0, 0.01])
    lt = load_scenario(EXAMPLES_DIR / "long_term.toml")
    assert [v.stiffness for v in lt.variants] == ["original", "revised"]
    assert lt.loads[0]["varying"] and np.allclose(lt.initial["position"], [0, 0, 1.5254e11])
    # Eqs. 54-55 at the start (the core's law): the sail faces the sun at 9.12e-6 Pa.
    p0 = sailcore.SolarPressure(varying=True).pressure_at(lt.initial["position"], lt.initial.get("quaternion"))
    assert math.isclose(p0, 9.12e-6, rel_tol=1e-3)


def test_variants_are_the_product_of_formulations_and_stiffness():
    sc = parse_scenario(minimal(model={"formulations": ["foreshortening", "conventional"],
                                       "stiffness": ["original", "revised"]}))
    assert sc.variants == [Variant("foreshortening", "original"), Variant("foreshortening", "revised"),
                           Variant("conventional", "original"), Variant("conventional", "revised")]
    assert parse_scenario(minimal(model={"formulations": "conventional"})).variants == [Variant("conventional", "original")]


@pytest.mark.parametrize("data, field", [
    ({}, "integrator.t_end: missing"),
    ({"integrator": {"t_end": -5.0}}, "integrator.t_end: expected a number > 0"),
    ({"integrator": {"t_end": 0}}, "integrator.t_end: expected a number > 0"),
    ({"integrator": {"t_end": "10"}}, "integrator.t_end: expected a finite number"),
    ({"integrator": {"t_end": 1.0, "rtol": -1e-6}}, "integrator.rtol"),
    ({"integrator": {"t_end": 1.0, "max_steps": 1.5}}, "integrator.max_steps"),
    ({"integrator": {"t_end": 1.0, "tend": 3}}, "integrator.tend: unknown key"),
    (minimal(bodyy={}), "bodyy: unknown key"),
    (minimal(body={"kind": "sail"}), "body.kind"),
    (minimal(body={"kind": "npz"}), "body.path: missing"),
    (minimal(body={"kind": "default_sail", "n_modes": 0}), "body.n_modes"),
    (minimal(body={"kind": "boom_cross", "parameters": {"boom_lenght": 10}}), "body.parameters.boom_lenght: unknown key"),
    (minimal(body={"kind": "boom_cross", "parameters": {"tip_mass": "heavy"}}), "body.parameters.tip_mass"),
    (minimal(model={"formulations": ["linear"]}), "model.formulations[0]"),
    (minimal(model={"stiffness": []}), "model.stiffness"),
    (minimal(model={"stiffness_table": "table_9"}), "model.stiffness_table"),
    (minimal(model={"stiffness_table": {"loads": [0, 1], "frequencies_hz": [[0.01]]}}), "model.stiffness_table.frequencies_hz"),
    (minimal(model={"stiffness_table": {"loads": [1, 0], "frequencies_hz": [[0.01], [0.02]]}}), "model.stiffness_table.loads"),
    (minimal(loads={"type": "solar_pressure"}), "loads: expected an array"),
    (minimal(loads=[{"type": "wind"}]), "loads[0].type"),
    (minimal(loads=[{"type": "solar_pressure", "pressure": -1.0}]), "loads[0].pressure"),
    (minimal(loads=[{"type": "solar_pressure", "varying": "yes"}]), "loads[0].varying"),
    (minimal(loads=[{"type": "point_force", "probe": "tip3"}]), "loads[0].force: missing"),
    (minimal(loads=[{"type": "point_force", "probe": "tip3", "force": [0, 0]}]), "loads[0].force"),
    (minimal(loads=[{"type": "point_force", "probe": "tip3", "force": [0, 0, 1], "followr": True}]), "loads[0].followr"),
    (minimal(initial={"position": [0, 0]}), "initial.position"),
    (minimal(initial={"quaternion": [0, 0, 0, 0]}), "initial.quaternion"),
    (minimal(initial={"spin": [0, 0, 1]}), "initial.spin: unknown key"),
    (minimal(output={"probes": "tip1"}), "output.probes"),
    (minimal(output={"dt": -1}), "output.dt"),
    (minimal(output={"kind": "spiral"}), "output.kind"),
])
def test_bad_fields_are_named(data, field):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data)
    assert str(info.value).startswith(field), str(info.value)
    assert "\n" not in str(info.value)


def test_bad_names_found_against_the_body(body):
    sc = parse_scenario(minimal(output={"probes": ["tip9"]}))
    with pytest.raises(ScenarioError, match=r"^output.probes\[0\]"):
        sc.run(body)
    sc = parse_scenario(minimal(loads=[{"type": "point_force", "probe": "mast", "force": [0, 0, 1]}]))
    with pytest.raises(ScenarioError, match=r"^loads\[0\].probe"):
        sc.run(body)
    sc = parse_scenario(minimal(initial={"q": [0.1]}))
    with pytest.raises(ScenarioError, match=r"^initial.q"):
        sc.run(body)


def test_toml_errors_and_missing_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[integrator\nt_end = 1\n")
    with pytest.raises(ScenarioError, match="invalid TOML"):
        load_scenario(bad)
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(tmp_path / "missing.toml")


def test_npz_body_path_is_relative_to_the_scenario(tmp_path, body):
    body.save(tmp_path / "b.npz")
    (tmp_path / "s.toml").write_text('[body]\nkind = "npz"\npath = "b.npz"\n[integrator]\nt_end = 1.0\n')
    sc = load_scenario(tmp_path / "s.toml")
    assert sc.build_body().n_nodes == body.n_nodes


def test_relative_table_keeps_the_body_frequencies_at_full_load(body):
    sc = parse_scenario(minimal())
    table = sc._stiffness_table(body)
    f = np.asarray(table.frequencies_hz)
    assert np.allclose(f[-1], body.frequencies_hz)
    paper = np.asarray(sailcore.StiffnessTable.paper_table_3().frequencies_hz)
    assert np.allclose(f[0] / f[-1], paper[0] / paper[-1])


def test_varying_point_force_starts_at_its_given_value(body):
    """A varying point force is the force given at the start (its reference level is the
    initial Eq. 54 pressure): a short run agrees with a constant point force."""
    loads = [{"type": "solar_pressure", "varying": True},
             {"type": "point_force", "probe": "tip3", "force": [0, 0, 0.01], "varying": True, "follower": True}]
    sc = parse_scenario(minimal(loads=loads, initial={"position": [0, 0, 1.5254e11]}, integrator={"t_end": 5.0}))
    resolved = sc.resolve_loads(body)
    p0 = 2 * 4e26 / (4 * math.pi * 3e8 * 1.5254e11**2)
    assert resolved[1].solar.varying and np.isclose(resolved[1].solar.pressure, p0)
    fixed = sailcore.Simulator(body, loads=[sailcore.SolarPressure(p0), sailcore.PointForce("tip3", (0, 0, 0.01), follower=True)])
    a = sc.run(body).results["foreshortening"]
    b = fixed.run(5.0, t_eval=a.t, rtol=1e-10, atol=1e-12)
    assert np.allclose(a.omega, b.omega, rtol=1e-4, atol=1e-12)
    assert np.allclose(a.probe("tip1"), b.probe("tip1"), rtol=1e-4, atol=1e-9)


def test_varying_point_force_needs_the_sun(body):
    loads = [{"type": "point_force", "probe": "tip3", "force": [0, 0, 0.01], "varying": True}]
    with pytest.raises(ScenarioError, match=r"^loads\[0\].varying: needs initial.position"):
        parse_scenario(minimal(loads=loads)).run(body)
    with pytest.raises(ScenarioError, match=r"^loads\[0\].varying: needs the sail facing the sun"):
        parse_scenario(minimal(loads=loads, initial={"position": [0, 0, -1e11]})).run(body)


def test_progress_reports_and_keeps_the_samples(body):
    sc = parse_scenario(minimal(loads=[{"type": "solar_pressure"}], output={"dt": 0.5}))
    seen = []
    a = sc.run(body, progress=seen.append).results["foreshortening"]
    b = sc.run(body).results["foreshortening"]
    assert seen[-1] == 1.0 and all(x <= y for x, y in zip(seen, seen[1:]))
    assert np.array_equal(a.t, b.t) and np.allclose(a.probe("tip1"), b.probe("tip1"), atol=1e-9)


def test_square_sail_parameters_are_checked_by_name():
    with pytest.raises(ScenarioError, match=r"^body.parameters.boom_lenght: unknown key"):
        parse_scenario(minimal(body={"kind": "square_sail", "parameters": {"boom_lenght": 50.0}}))
    sc = parse_scenario(minimal(body={"kind": "square_sail", "n_modes": 2, "pressure": 9.12e-6}))
    body = sc.build_body()
    assert body.n_modes == 2 and {"tip1", "tip3"} <= set(body.probes)
