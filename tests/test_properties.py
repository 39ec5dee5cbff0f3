"""Property-based tests of the Python API (hypothesis): random bodies classified by the
documented rules, valid ones built and the others refused with a ValueError/TypeError naming
a field they break, never another exception and never a crash; random bad
arguments raise ValueError/TypeError naming the argument; state round trips; step accepts
every array-like.  Bounded (max_examples, small bodies) to run in well under a minute."""

import math
import tempfile

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, assume, event, example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.extra import numpy as hnp  # noqa: E402

from hypothesis.configuration import set_hypothesis_home_dir  # noqa: E402

import sailcore  # noqa: E402
from sailcore import InputError, ModalBody, PointForce, Simulator, SolarPressure, examples, run_batch  # noqa: E402

ACCEPTED = (ValueError, TypeError)  # InputError is a ValueError
# Deterministic (derandomize) and without an example database: the same cases on every run;
# hypothesis's own cache goes to a temporary folder, not into the work tree.
set_hypothesis_home_dir(tempfile.mkdtemp(prefix="sailcore-hypothesis-"))
_COMMON = dict(deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow])
FAST = settings(max_examples=100, **_COMMON)
FEW = settings(max_examples=30, **_COMMON)

BODY = examples.boom_cross(n_elements=2, n_modes=2)
N = BODY.n_modes


def sim():
    return Simulator(BODY)


def raises_naming(names, fn, *args, **kwargs):
    """``fn(...)`` raises ValueError/TypeError whose message names one of ``names`` (a
    conversion TypeError of the binding names the argument in a note, "while processing
    't_end'", which the traceback shows)."""
    names = (names,) if isinstance(names, str) else names
    try:
        fn(*args, **kwargs)
    except ACCEPTED as exc:
        msg = " ".join([str(exc), *getattr(exc, "__notes__", ())])
        assert any(n in msg for n in names), f"{type(exc).__name__}: {msg!r} names none of {names}"
        return exc
    raise AssertionError(f"no error from {getattr(fn, '__name__', fn)}{args} {kwargs}")


# -- strategies ------------------------------------------------------------------------------
any_float = st.floats(allow_nan=True, allow_infinity=True)
finite = st.floats(-1e6, 1e6, allow_nan=False)
non_finite = st.sampled_from([math.nan, math.inf, -math.inf])
not_positive = st.one_of(st.floats(max_value=0.0, allow_nan=False), non_finite)
negative = st.one_of(st.floats(max_value=-1e-300, allow_nan=False), non_finite)
junk = st.one_of(st.text(max_size=5), st.just([]), st.just({}), st.just(object()), st.just("1.0"))
junk_or_none = st.one_of(junk, st.none())  # for arguments where None is not the default


def wrong_length(size):
    return st.lists(finite, max_size=8).filter(lambda v: len(v) != size)


def with_bad_entry(size):
    """A vector of ``size`` with one non-finite entry."""
    return st.tuples(st.lists(finite, min_size=size, max_size=size), st.integers(0, size - 1), non_finite).map(
        lambda t: [v if i != t[1] else t[2] for i, v in enumerate(t[0])])


def bad_vector(size):
    return st.one_of(wrong_length(size), with_bad_entry(size), st.text(min_size=1, max_size=3))


# -- bodies ----------------------------------------------------------------------------------
# Each draw is classified by the builders' documented rules, independently of the builders: a
# draw that breaks no rule must build, one that breaks a rule must be refused with a
# ValueError/TypeError naming one of the fields it breaks.  Draws the rules allow but that lie
# far outside any physical body (a boom of 1e300 m) may build or be refused, naming a field.

def boom_cross_violations(boom_length, n_elements, n_modes, tip_mass, hub_mass, in_plane, EI):
    """The fields a ``boom_cross`` call breaks (examples.rs ``boom_cross`` and
    ``cantilever_fe``): counts from 0, at least 1 element, length and EI finite and > 0,
    masses finite and >= 0, n_modes <= 4 n_elements (8 n_elements with in-plane bending)."""
    bad = set()
    if n_elements < 1:
        bad.add("n_elements")
    if n_modes < 0 or n_modes > (8 if in_plane else 4) * max(n_elements, 0):
        bad.add("n_modes")
    if not (math.isfinite(boom_length) and boom_length > 0):
        bad.add("boom_length")
    if EI is not None and not (math.isfinite(EI) and EI > 0):
        bad.add("ei")
    for name, m in (("tip_mass", tip_mass), ("hub_mass", hub_mass)):
        if not (math.isfinite(m) and m >= 0):
            bad.add(name)
    return bad


@FEW
@given(boom_length=st.one_of(st.floats(1.0, 200.0), any_float), n_elements=st.integers(-2, 12),
       n_modes=st.integers(-1, 8), tip_mass=st.one_of(st.floats(0.0, 5.0), any_float),
       hub_mass=st.floats(-1.0, 100.0), in_plane=st.booleans(),
       EI=st.one_of(st.none(), st.floats(-1.0, 1e6), non_finite))
@example(boom_length=106.0, n_elements=6, n_modes=8, tip_mass=0.58, hub_mass=54.84, in_plane=True, EI=None)
@example(boom_length=10.0, n_elements=1, n_modes=4, tip_mass=0.0, hub_mass=0.0, in_plane=False, EI=1.0)
def test_boom_cross_builds_or_refuses(boom_length, n_elements, n_modes, tip_mass, hub_mass, in_plane, EI):
    args = dict(boom_length=boom_length, n_elements=n_elements, n_modes=n_modes, tip_mass=tip_mass,
                hub_mass=hub_mass, in_plane=in_plane, EI=EI)
    bad = boom_cross_violations(**args)
    event("refused" if bad else "valid")
    if bad:
        raises_naming(tuple(bad), examples.boom_cross, **args)
        return
    physical = 1e-3 <= boom_length <= 1e4 and tip_mass <= 1e6 and (EI is None or EI >= 1e-3)
    try:
        body = examples.boom_cross(**args)
    except ACCEPTED:
        assert not physical, f"a valid boom cross was refused: {args}"
        return
    assert body.n_modes == n_modes and np.all(np.isfinite(body.modes)) and body.total_mass > 0
    assert body.n_nodes == 4 * n_elements + 2


@FEW
@given(n_modes=st.integers(-1, 8), per_boom=st.integers(-1, 12), length=st.one_of(st.floats(0.1, 100.0), any_float))
def test_skewed_cross_builds_or_refuses(n_modes, per_boom, length):
    # examples.rs try_skewed_cross: counts from 0, per_boom >= 1, length finite and > 0, and
    # n_modes up to about 4 per_boom + 4 (beyond, a refusal naming n_modes is allowed).
    bad = {name for name, broken in (("n_modes", n_modes < 0), ("per_boom", per_boom < 1),
                                      ("length", not (math.isfinite(length) and length > 0))) if broken}
    event("refused" if bad else "valid")
    if bad:
        raises_naming(tuple(bad), examples.skewed_cross, n_modes, per_boom, length)
        return
    if n_modes > 4 * per_boom:
        try:
            body = examples.skewed_cross(n_modes, per_boom, length)
        except ACCEPTED as exc:
            assert "n_modes" in str(exc)
            return
    elif 1e-3 <= length <= 1e4:
        body = examples.skewed_cross(n_modes, per_boom, length)  # a valid draw must build
    else:
        try:
            body = examples.skewed_cross(n_modes, per_boom, length)
        except ACCEPTED:
            return
    assert body.n_modes == n_modes and body.n_nodes == 4 * per_boom + 2
    assert np.allclose(np.einsum("i,iak,ial->kl", body.mass, body.modes, body.modes), np.eye(n_modes), atol=1e-9)


def _mass_orthonormal(raw, mass):
    """``raw`` (N, 3, n) made orthonormal on the lumped masses (Cholesky of the modal mass), or
    None where the shapes are too close to dependent for that to be clean."""
    n = raw.shape[2]
    if n == 0:
        return raw
    phi = raw.reshape(-1, n)
    m = np.repeat(mass, 3)
    g = phi.T @ (m[:, None] * phi)
    if not np.all(np.isfinite(g)) or np.linalg.cond(g) > 1e6:
        return None
    return (phi @ np.linalg.inv(np.linalg.cholesky(g)).T).reshape(raw.shape)


@st.composite
def body_arrays(draw):
    """ModalBody arrays: about half of them a valid body (positive masses, modes orthonormal on
    them, positive frequencies, a parent forest), the others with one or more values out of
    the rules (negative or non-finite entries, random modes, wrong probes or parents)."""
    n_nodes = draw(st.integers(1, 6))
    n = draw(st.integers(0, 3))
    valid = draw(st.booleans())
    elems = st.floats(-10.0, 10.0, allow_nan=False)
    nodes = draw(hnp.arrays(np.float64, (n_nodes, 3), elements=elems))
    mass = draw(hnp.arrays(np.float64, (n_nodes,), elements=st.floats(0.1, 10.0) if valid else st.floats(-1.0, 10.0)))
    modes = draw(hnp.arrays(np.float64, (n_nodes, 3, n), elements=st.floats(-1.0, 1.0)))
    omega = draw(hnp.arrays(np.float64, (n,), elements=st.floats(0.01, 10.0) if valid else st.floats(-1.0, 10.0)))
    if valid:
        ortho = _mass_orthonormal(modes, mass)
        if ortho is not None:
            modes = ortho * (draw(st.floats(0.5, 2.0)) if draw(st.booleans()) else 1.0)
    kw = {"normalize": draw(st.booleans())}
    if draw(st.booleans()):
        kw["area"] = draw(hnp.arrays(np.float64, (n_nodes,), elements=st.floats(0.0 if valid else -1.0, 10.0)))
    if draw(st.booleans()):
        kw["normals"] = draw(hnp.arrays(np.float64, (n_nodes, 3), elements=st.floats(-1.0, 1.0)))
    if draw(st.booleans()):
        if valid:  # a forest: each node's parent comes before it, or it is a root
            kw["parents"] = np.array([draw(st.integers(-1, i - 1)) for i in range(n_nodes)], dtype=np.int64)
        else:
            kw["parents"] = draw(hnp.arrays(np.int64, (n_nodes,), elements=st.integers(-2, n_nodes)))
    if draw(st.booleans()):
        index = st.integers(0, n_nodes - 1) if valid else st.integers(-1, n_nodes)
        kw["probes"] = draw(st.dictionaries(st.text(min_size=1, max_size=4), index, max_size=3))
    if draw(st.booleans()):
        kw["rotations"] = draw(hnp.arrays(np.float64, (n_nodes, 3, n), elements=st.floats(-1.0, 1.0)))
    return (nodes, mass, modes, omega), kw


def body_violations(args, kw):
    """The fields a ``ModalBody(*args, **kw)`` call breaks (body.rs ``ModalBody::new``):
    masses finite >= 0 with a positive total, frequencies finite > 0, modes with a positive
    modal mass and orthonormal on the lumped masses within 1e-6 (after scaling each to unit
    modal mass with ``normalize``), areas finite >= 0, normals non-zero, probes and parents
    naming nodes (-1 for a root), no parent cycles.  None when the modes are so near the
    tolerance that a verdict would test round-off."""
    nodes, mass, modes, omega = args
    n_nodes, n = len(nodes), len(omega)
    bad = set()
    if not (np.all(np.isfinite(mass)) and np.all(mass >= 0) and mass.sum() > 0):
        bad.add("mass")
    if not (np.all(np.isfinite(omega)) and np.all(omega > 0)):
        bad.add("omega")
    if n:
        phi = modes.reshape(-1, n)
        g = phi.T @ (np.repeat(np.where(np.isfinite(mass), mass, 0.0), 3)[:, None] * phi)
        if not np.all(np.diag(g) > 0):
            bad.add("modes")
        else:
            if kw["normalize"]:
                s = 1.0 / np.sqrt(np.diag(g))
                g = g * np.outer(s, s)
            dev = np.abs(g - np.eye(n)).max()
            if 1e-7 < dev < 1e-5 and not bad:
                return None
            if dev > 1e-6:
                bad.add("modes")
    if "area" in kw and not np.all(kw["area"] >= 0):
        bad.add("area")
    if "normals" in kw and not np.all(np.linalg.norm(kw["normals"], axis=1) > 0):
        bad.add("normals")
    if "probes" in kw and any(not 0 <= i < n_nodes for i in kw["probes"].values()):
        bad.add("probes")
    if "parents" in kw:
        p = kw["parents"]
        if any(v < -1 or v >= n_nodes or v == i for i, v in enumerate(p)):
            bad.add("parents")
        else:
            for start in range(n_nodes):  # a walk up longer than the nodes is a cycle
                i, steps = start, 0
                while p[i] != -1 and steps <= n_nodes:
                    i, steps = p[i], steps + 1
                if steps > n_nodes:
                    bad.add("parents")
                    break
    return bad


@FAST
@given(body_arrays())
def test_random_modal_body_arrays_build_or_refuse(arrays):
    args, kw = arrays
    bad = body_violations(args, kw)
    assume(bad is not None)
    event("refused" if bad else "valid")
    if bad:
        raises_naming(tuple(bad), ModalBody, *args, **kw)
        return
    body = ModalBody(*args, **kw)  # a valid draw must build
    n = len(args[3])
    assert body.n_nodes == len(args[0]) and body.n_modes == n
    assert np.array_equal(body.mass, args[1]) and body.total_mass > 0
    assert np.allclose(body.modal_mass, np.eye(n), atol=1e-6)


ARRAYS = {k: getattr(BODY, k) for k in ("nodes", "mass", "modes", "omega", "area", "normals", "parents")}


@st.composite
def bad_body_argument(draw):
    """A valid body's arrays with one argument spoilt: (its name, the arguments)."""
    name = draw(st.sampled_from(sorted(ARRAYS)))
    good = ARRAYS[name]
    how = draw(st.sampled_from(["shape", "nan", "negative", "junk"]))
    if how == "shape":
        shape = draw(st.lists(st.integers(0, 4), min_size=0, max_size=3).map(tuple).filter(lambda s: s != good.shape))
        bad = np.zeros(shape)
    elif how == "nan" and name != "parents":
        bad = np.array(good, dtype=float)
        bad.flat[draw(st.integers(0, max(bad.size - 1, 0)))] = draw(non_finite)
    elif how == "negative" and name in ("mass", "omega", "area"):
        bad = np.array(good, dtype=float)
        bad.flat[draw(st.integers(0, bad.size - 1))] = draw(st.floats(-1e3, -1e-3))
    elif how == "negative" and name == "parents":
        bad = np.array(good)
        bad[draw(st.integers(0, bad.size - 1))] = draw(st.sampled_from([-5, len(good), len(good) + 7]))
    else:
        bad = draw(st.sampled_from(["x", [["a"]], object()]))
    return name, bad


@FAST
@given(bad_body_argument())
def test_a_bad_modal_body_argument_is_named(case):
    name, bad = case
    kw = dict(ARRAYS, **{name: bad})
    # a shape that conflicts with another argument may be reported against either
    shape = isinstance(bad, np.ndarray) and np.shape(bad) != ARRAYS[name].shape
    raises_naming(tuple(ARRAYS) if shape else name, ModalBody, kw.pop("nodes"), kw.pop("mass"), kw.pop("modes"),
                  kw.pop("omega"), **kw)


@FAST
@given(probes=st.dictionaries(st.text(max_size=3), st.one_of(st.integers(-3, -1), st.integers(BODY.n_nodes, 10**6)),
                              min_size=1, max_size=3))
def test_probes_outside_the_body_are_named(probes):
    raises_naming("probe", ModalBody, *(ARRAYS[k] for k in ("nodes", "mass", "modes", "omega")), probes=probes)


# -- loads -----------------------------------------------------------------------------------
@FAST
@given(field=st.sampled_from(["pressure", "luminosity", "speed_of_light"]),
       value=st.one_of(negative, junk_or_none))
def test_bad_solar_pressure_is_named(field, value):
    if field == "pressure":
        raises_naming("pressure", SolarPressure, value)
    else:
        raises_naming(field, SolarPressure, **{field: value})


@FAST
@given(probe=st.one_of(st.floats(), st.none(), st.just([1]), st.booleans()))
def test_bad_point_force_probe_is_named(probe):
    raises_naming("probe", PointForce, probe, (0.0, 0.0, 1.0))


@FAST
@given(force=bad_vector(3))
def test_bad_point_force_vector_is_named(force):
    raises_naming("force", PointForce, "tip1", force)


# -- state -----------------------------------------------------------------------------------
SIZES = {"position": 3, "velocity": 3, "quaternion": 4, "omega": 3, "q": N, "qdot": N}


@st.composite
def valid_state(draw):
    out = {}
    for k, size in SIZES.items():
        if draw(st.booleans()):
            out[k] = draw(st.lists(st.floats(-1e3, 1e3), min_size=size, max_size=size))
    if "quaternion" in out and np.linalg.norm(out["quaternion"]) < 1e-3:
        out["quaternion"][0] = 1.0
    if draw(st.booleans()):
        out["t"] = draw(st.floats(-1e6, 1e6))
    return out


@FAST
@given(valid_state(), st.sampled_from([list, tuple, np.array, lambda v: np.array(v, dtype=np.float32)]))
def test_set_state_round_trips(values, kind):
    s = sim()
    before = s.state
    s.set_state(**{k: (kind(v) if k != "t" else v) for k, v in values.items()})
    after = s.state
    for k in SIZES:
        if k not in values:
            assert np.array_equal(after[k], before[k])
        elif k == "quaternion":
            given_q = np.asarray(kind(values[k]), dtype=float)
            np.testing.assert_allclose(after[k], given_q / np.linalg.norm(given_q), rtol=1e-12, atol=1e-15)
        else:
            assert np.array_equal(after[k], np.asarray(kind(values[k]), dtype=float))
    if "t" in values:
        assert after["t"] == values["t"]
    again = sim()
    again.set_state(**after)
    for k in after:  # normalising a unit quaternion again may move its last bit
        np.testing.assert_allclose(again.state[k], after[k], rtol=0, atol=1e-15 if k == "quaternion" else 0)


@FAST
@given(field=st.sampled_from(sorted(SIZES)), data=st.data())
def test_bad_set_state_is_named_and_loses_nothing(field, data):
    s = sim()
    before = s.state
    value = data.draw(bad_vector(SIZES[field]))
    raises_naming(field, s.set_state, **{field: value})
    assert all(np.array_equal(s.state[k], before[k]) for k in before)


@FAST
@given(t=st.one_of(non_finite, junk))  # None: keep the time
def test_bad_set_state_time_is_named(t):
    raises_naming("t", sim().set_state, t=t)


def test_a_zero_quaternion_is_named():
    raises_naming("quaternion", sim().set_state, quaternion=[0.0, 0.0, 0.0, 0.0])


@FAST
@given(scale=st.sampled_from([1e-300, 5e-324, 1e300, 1e308, 1.7e308]), signs=st.lists(st.sampled_from([-1.0, 0.0, 1.0]),
                                                                          min_size=4, max_size=4))
def test_extreme_quaternions_are_normalised_or_refused(scale, signs):
    assume(any(signs))
    s = sim()
    lam = np.array(signs) * scale
    try:
        s.set_state(quaternion=lam)
    except ValueError as exc:
        assert "quaternion" in str(exc)
        return
    q = s.state["quaternion"]
    np.testing.assert_allclose(np.linalg.norm(q), 1.0, rtol=1e-12)
    np.testing.assert_allclose(q, np.array(signs) / np.linalg.norm(signs), atol=1e-12)


# -- run -------------------------------------------------------------------------------------
@FAST
@given(t_end=st.one_of(negative, junk_or_none))  # t_end = t is a run of length zero
def test_bad_t_end_is_named(t_end):
    raises_naming("t_end", sim().run, t_end)


@FAST
@given(field=st.sampled_from(["rtol", "atol", "max_step", "first_step"]), data=st.data())
def test_bad_run_tolerances_are_named(field, data):
    bad = {"rtol": st.one_of(not_positive, junk_or_none), "atol": st.one_of(negative, junk_or_none),
           "max_step": st.one_of(st.floats(max_value=0.0, allow_nan=False), st.just(math.nan), junk),
           "first_step": st.one_of(not_positive, junk)}  # None: the default; max_step inf: no limit
    value = data.draw(bad[field])
    s = sim()
    raises_naming(field, s.run, 1.0, **{field: value})
    assert s.state["t"] == 0.0


@FAST
@given(t_eval=st.one_of(
    st.lists(st.floats(0.0, 1.0), min_size=2, max_size=6).filter(lambda v: any(b < a for a, b in zip(v, v[1:]))),
    st.lists(st.floats(1.0 + 1e-6, 1e3), min_size=1, max_size=3),
    st.lists(st.floats(-1e3, -1e-6), min_size=1, max_size=3),
    with_bad_entry(3).map(sorted),
    st.just([[0.0, 0.5]]), st.just("0.5"),
))
def test_bad_t_eval_is_named(t_eval):
    s = sim()
    raises_naming("t_eval", s.run, 1.0, t_eval=t_eval)
    assert s.state["t"] == 0.0


@FAST
@given(max_steps=st.one_of(st.integers(-10**6, 0), st.floats(0.5, 10.0), junk))  # huge: see below
def test_bad_max_steps_is_named(max_steps):
    raises_naming("max_steps", sim().run, 1.0, max_steps=max_steps)


@FAST
@given(method=st.one_of(st.text(max_size=6).filter(lambda m: m not in ("RK45", "DOP853")), st.none(), st.integers()))
def test_bad_method_is_named(method):
    raises_naming("method", sim().run, 1.0, method=method)


@FEW
@given(t_end=st.floats(1e-3, 5.0), n=st.integers(1, 6))
def test_run_lands_on_t_end_and_samples_t_eval(t_end, n):
    s = Simulator(BODY, loads=[SolarPressure()])
    t_eval = np.linspace(0.0, t_end, n)
    r = s.run(t_end, t_eval=t_eval)
    assert np.array_equal(r.t, t_eval) and s.state["t"] == t_end
    assert r.q.shape == (n, N) and np.all(np.isfinite(r.q))


# -- step ------------------------------------------------------------------------------------
@FAST
@given(dt=st.one_of(not_positive, junk_or_none))
def test_bad_step_dt_is_named(dt):
    s = sim()
    raises_naming("dt", s.step, dt)
    assert s.state["t"] == 0.0


@FAST
@given(substeps=st.one_of(st.integers(-10**6, 0), st.floats(0.5, 3.0), junk_or_none))
def test_bad_substeps_is_named(substeps):
    raises_naming("substeps", sim().step, 0.1, substeps=substeps)


@FAST
@given(field=st.sampled_from(["force", "torque", "modal_force"]), data=st.data())
def test_bad_step_inputs_are_named(field, data):
    s = sim()
    before = s.state
    strategy = bad_vector(3) if field != "modal_force" else st.one_of(wrong_length(N), st.text(min_size=1, max_size=3))
    value = data.draw(strategy)  # a non-finite modal_force: see below
    raises_naming(field, s.step, 0.1, **{field: value})
    assert s.state["t"] == before["t"] and np.array_equal(s.state["q"], before["q"])


@FEW
@given(force=st.lists(st.floats(-10.0, 10.0, width=32), min_size=3, max_size=3),
       torque=st.lists(st.floats(-1.0, 1.0, width=32), min_size=3, max_size=3),
       modal=st.lists(st.integers(-1000, 1000).map(lambda i: i / 2**20), min_size=N, max_size=N))
def test_step_takes_every_array_like(force, torque, modal):
    kinds = [list, tuple, lambda v: np.array(v, dtype=np.float64), lambda v: np.array(v, dtype=np.float32)]
    states = []
    for kind in kinds:
        s = sim()
        s.step(0.5, force=kind(force), torque=kind(torque), modal_force=kind(modal), substeps=2)
        states.append(s.state)
        assert np.array_equal(s.controls["force"], np.array(force, dtype=float))
    for other in states[1:]:  # the floats are float32-exact: every kind gives the same state
        assert all(np.array_equal(other[k], states[0][k]) for k in states[0])


# -- run_batch -------------------------------------------------------------------------------
@FEW
@given(states=st.one_of(
    hnp.arrays(np.float64, st.tuples(st.integers(1, 3), st.integers(0, 30)).filter(lambda s: s[1] != 13 + 2 * N)),
    hnp.arrays(np.float64, st.integers(1, 30).filter(lambda n: n != 13 + 2 * N)),
    st.just("states"), st.just([3.0]),
))  # a bare float: see below
def test_bad_batch_states_are_named(states):
    raises_naming("initial_states", run_batch, sim(), states, 1.0)


@FEW
@given(t_end=st.one_of(negative, st.lists(st.floats(0.1, 1.0), min_size=3, max_size=4), junk))
def test_bad_batch_t_end_is_named(t_end):
    raises_naming("t_end", run_batch, sim(), [{}, {}], t_end)


@FEW
@given(field=st.sampled_from(["rtol", "atol", "max_step"]), value=negative)
def test_bad_batch_options_are_named(field, value):
    assume(not (field == "max_step" and value == math.inf))  # no limit
    raises_naming(field, run_batch, sim(), [{}], 1.0, **{field: value})


@FEW
@given(n_threads=st.one_of(st.integers(-5, 0), st.floats(), st.booleans(), st.text(max_size=2)))
def test_bad_batch_threads_are_named(n_threads):
    raises_naming("n_threads", run_batch, sim(), [{}], 1.0, n_threads=n_threads)


@FEW
@given(valid_state())
def test_batch_is_the_serial_run(values):
    values.pop("t", None)
    values["position"] = np.clip(values.get("position", [0.0, 0.0, 0.0]), -1.0, 1.0)
    for k in ("q", "qdot", "omega", "velocity"):
        values[k] = 1e-3 * np.clip(values.get(k, np.zeros(SIZES[k])), -1.0, 1.0)
    s = sim()
    (b,) = run_batch(s, [values], 0.5, t_eval=[0.5])
    s.set_state(**values)
    r = s.run(0.5, t_eval=[0.5])
    assert np.array_equal(b.q, r.q) and np.array_equal(b.quaternion, r.quaternion)


def test_input_error_is_a_value_error():
    assert issubclass(InputError, ValueError) and issubclass(InputError, sailcore.SailcoreError)


# -- found by this suite (bugs of the binding or the core, fixed): the minimal inputs ----------


def test_a_huge_max_steps_means_no_limit():
    """max_steps beyond the machine's integers was an OverflowError; it is no limit."""
    r = sim().run(1.0, max_steps=2**70)
    assert r.t[-1] == 1.0
    raises_naming("max_steps", sim().run, 1.0, max_steps=-2**70)


def test_zero_tolerances_are_refused():
    """atol = 0 failed at t = 0 on a state of zeros (a zero error scale); tolerances must be > 0."""
    for kw in ({"atol": 0.0}, {"rtol": 0.0}, {"atol": -1e-9}):
        raises_naming(next(iter(kw)), sim().run, 1.0, **kw)


def test_a_non_finite_modal_force_is_named():
    raises_naming("modal_force", sim().step, 0.1, modal_force=[math.nan] + [0.0] * (N - 1))


def test_a_scalar_batch_state_is_named():
    raises_naming("initial_states", run_batch, sim(), 3.0, 1.0)
