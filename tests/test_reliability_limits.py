"""Reliability, third round (issue 21): allocations that scale with the input are estimated
and refused (or fail as MemoryError) instead of aborting the interpreter; builders validate
before they can panic; nothing blocks on a FIFO or spins on an absurd substep count; Ctrl-C
inside a callback or a sweep's worker threads is never swallowed; coercions are refused."""

import os
import subprocess
import sys
import textwrap
import threading
import time
import zipfile

import numpy as np
import pytest

import sailcore
from sailcore import InputError, IntegrationError, ModalBody, Result, Simulator, examples, interop, io
from sailcore.scenario import ScenarioError, parse_scenario


@pytest.fixture(scope="module")
def body():
    return examples.boom_cross(n_elements=2, n_modes=2)


# -- 1. no abort on a failed allocation: estimates refused, naming the argument ------------------
@pytest.mark.parametrize("build, field", [
    (lambda: examples.boom_cross(n_elements=30000), "n_elements"),
    (lambda: examples.boom_cross(n_elements=100000, in_plane=True), "n_elements"),
    (lambda: examples.cantilever_beam(n_elements=10**6), "n_elements"),
    (lambda: examples.skewed_cross(per_boom=10**6), "per_boom"),
    (lambda: examples.skewed_cross(n_modes=10**6), "n_modes"),
])
def test_example_builders_refuse_sizes_they_cannot_allocate(build, field):
    with pytest.raises(InputError, match=rf"invalid {field}: .*too large.*would need about [\d.]+ GB"):
        build()


def test_a_scenario_boom_cross_too_large_is_an_error_not_an_abort():
    sc = parse_scenario({"body": {"kind": "boom_cross", "parameters": {"n_elements": 100000}},
                         "integrator": {"t_end": 1.0}})
    with pytest.raises((InputError, ScenarioError), match="n_elements.*too large"):
        sc.build_body()


def test_run_refuses_a_t_eval_whose_samples_would_not_fit(body):
    sim = Simulator(body)
    t_eval = np.broadcast_to(np.float64(0.0), (200_000_000,))  # 2e8 samples, no 1.6 GB copy here
    with pytest.raises(InputError, match=r"invalid t_eval: .*too large.*2e8 samples.*GB"):
        sim.run(5.0, t_eval=t_eval)
    assert sim.state["t"] == 0.0


def test_nodal_displacements_refuses_a_field_that_would_not_fit(body):
    q = np.broadcast_to(np.float64(0.0), (10**8, body.n_modes))
    with pytest.raises(InputError, match=r"invalid q: .*too large.*1e8 states"):
        Simulator(body).model.nodal_displacements(q)


def test_transient_refuses_a_t_eval_that_would_not_fit():
    t_eval = np.linspace(0.0, 2.0, 50_000_000)
    with pytest.raises(InputError, match=r"invalid t_eval: .*too large.*5e7 samples"):
        sailcore.SquareSail(film_divisions=2, boom_elements=2).transient(2.0, t_eval=t_eval)


def test_skewed_cross_validates_n_modes_before_it_can_panic():
    with pytest.raises(InputError, match=r"invalid n_modes: expected at most \d+ modes for per_boom = 8.*got 1000"):
        examples.skewed_cross(n_modes=1000)
    assert examples.skewed_cross(n_modes=12).n_modes == 12


# -- 3., 4. no hangs --------------------------------------------------------------------------------
def _returns_within(f, seconds=10.0):
    """Run ``f`` on a daemon thread; its exception (or None), failing if it is still blocked."""
    out = {}

    def target():
        try:
            f()
            out["e"] = None
        except BaseException as e:  # noqa: BLE001 - the test inspects it
            out["e"] = e

    th = threading.Thread(target=target, daemon=True)
    th.start()
    th.join(seconds)
    assert not th.is_alive(), "blocked (a FIFO opened for reading waits for a writer forever)"
    return out["e"]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs")
@pytest.mark.parametrize("reader", [ModalBody.load, Result.load, interop.read_inp])
def test_a_fifo_is_refused_not_read(tmp_path, reader):
    fifo = tmp_path / "pipe.npz"
    os.mkfifo(fifo)
    e = _returns_within(lambda: reader(fifo))
    assert isinstance(e, InputError) and "FIFO" in str(e) and "not a regular file" in str(e), e


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs")
def test_a_scenario_body_path_that_is_a_fifo_is_refused(tmp_path):
    fifo = tmp_path / "pipe.npz"
    os.mkfifo(fifo)
    sc = parse_scenario({"body": {"kind": "npz", "path": str(fifo)}, "integrator": {"t_end": 1.0}})
    e = _returns_within(sc.build_body)
    assert isinstance(e, ScenarioError) and "body.path" in str(e) and "FIFO" in str(e), e


def test_absurd_substep_counts_are_refused_at_once(body):
    sim = Simulator(body)
    t0 = time.perf_counter()
    for n in (2**63, 2**64 - 1, 10**7 + 1):
        with pytest.raises(InputError, match="invalid substeps: expected at most 10000000"):
            sim.step(0.1, substeps=n)
    assert time.perf_counter() - t0 < 1.0
    assert sim.state["t"] == 0.0


# -- 5., 6. Ctrl-C never swallowed ----------------------------------------------------------------
@pytest.mark.parametrize("raised", [KeyboardInterrupt, SystemExit])
def test_a_base_exception_from_a_callback_is_re_raised_unchanged(body, raised):
    def omega(t):
        if t > 0.5:
            raise raised("stop")
        return (0.0, 0.0, 0.01)

    sim = Simulator(body, prescribed_omega=omega)
    with pytest.raises(raised) as info:
        try:
            sim.run(2.0)
        except IntegrationError:  # must not catch a Ctrl-C
            pytest.fail("the callback's KeyboardInterrupt became an IntegrationError")
    assert 0.0 <= info.value.t <= 2.0
    if raised is KeyboardInterrupt:
        assert len(info.value.result.t) >= 1
    sim2 = Simulator(body, prescribed_omega=omega)
    sim2.step(0.25)
    with pytest.raises(raised):
        sim2.step(0.5)


def test_an_exception_from_a_callback_is_still_an_integration_error(body):
    def omega(t):
        if t > 0.5:
            raise RuntimeError("sensor lost")
        return (0.0, 0.0, 0.01)

    with pytest.raises(IntegrationError, match="sensor lost"):
        Simulator(body, prescribed_omega=omega).run(2.0)


_SWEEP_SCRIPT = textwrap.dedent("""
    import os, signal, threading, time, sys
    from concurrent.futures import ThreadPoolExecutor
    import sailcore
    from sailcore import examples
    from sailcore.sweeps import Case, sweep
    # Ctrl-C raises KeyboardInterrupt even when started from a shell's background job,
    # which hands its children SIGINT ignored (and Python then leaves it so)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    body = examples.boom_cross(n_elements=4, n_modes=3)
    cases = [Case(body, t_end=1e9, loads=(sailcore.SolarPressure(),)) for _ in range(8)]
    threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
    t0 = time.perf_counter()
    try:
        sweep(cases, executor=ThreadPoolExecutor(2), chunk_size=1, rtol=1e-12, atol=1e-14)
    except KeyboardInterrupt:
        print("interrupted", time.perf_counter() - t0, flush=True)
""")


def test_ctrl_c_in_a_sweep_on_a_thread_executor_stops_the_workers_too():
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", _SWEEP_SCRIPT], capture_output=True, text=True, timeout=120)
    elapsed = time.perf_counter() - t0
    assert "interrupted" in out.stdout, out.stderr
    # The process exits once its pool threads end: at once, not when the chunks would end.
    assert elapsed < 15.0, (elapsed, out.stdout)
    raised_after = float(out.stdout.split()[1])
    assert raised_after < 3.0


def test_a_cancel_token_stops_a_batch_from_another_thread(body):
    sim = Simulator(body, loads=[sailcore.SolarPressure()])
    token = sailcore._core.CancelToken()
    threading.Timer(0.3, token.cancel).start()
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt, match="cancelled"):
        sailcore._core.run_batch(sim._core, [{}, {}], 1e9, sailcore._core.RunOptions(rtol=1e-12, atol=1e-14), n_threads=1,
                                 cancel=token)
    assert time.perf_counter() - t0 < 2.0 and token.cancelled


# -- 11. coercions and unchecked values ---------------------------------------------------------
def test_bools_are_not_counts(body):
    sim = Simulator(body)
    with pytest.raises(TypeError, match="substeps"):
        sim.step(0.1, substeps=True)
    with pytest.raises(TypeError, match="max_steps"):
        sim.run(1.0, max_steps=True)
    with pytest.raises(TypeError, match="bool"):
        sailcore.SquareSail().analyze(n_modes=True)


def test_sweep_arguments_are_not_coerced(body):
    from concurrent.futures import ThreadPoolExecutor

    from sailcore.sweeps import Case, sweep

    with pytest.raises(TypeError, match="t_end"):
        Case(body, t_end="5")
    with pytest.raises(TypeError, match="t_end"):
        Case(body, t_end=True)
    with ThreadPoolExecutor(1) as ex:
        with pytest.raises(InputError, match="chunk_size"):
            sweep([Case(body, t_end=1.0)], executor=ex, chunk_size=0)
    with pytest.raises(InputError, match="n_threads"):
        sweep([Case(body, t_end=1.0)], n_threads=0)


def test_a_negative_mast_length_is_refused():
    with pytest.raises(InputError, match="invalid mast_length"):
        examples.boom_cross(mast_length=-1.0)


def test_a_step_that_cannot_move_t_is_refused(body):
    sim = Simulator(body)
    sim.set_state(t=1e17)
    before = sim.state
    with pytest.raises(InputError, match=r"invalid dt: expected a step that moves t = 1e17 s.*16 s"):
        sim.step(0.5)
    assert all(np.array_equal(before[k], sim.state[k]) for k in before)
    sim.step(32.0)
    assert sim.state["t"] == 1e17 + 32.0


# -- 13. stale temporaries ------------------------------------------------------------------------
def test_a_save_removes_stale_temporaries_of_its_target_only(body, tmp_path):
    target = tmp_path / "body.npz"
    stale = tmp_path / ".body.npz.0123abcd.tmp"
    other = tmp_path / ".other.npz.0123abcd.tmp"
    stale.write_bytes(b"x" * 1000)
    other.write_bytes(b"x")
    live = tmp_path / ".body.npz.89abcdef.tmp"
    live.write_bytes(b"y")
    fd = os.open(live, os.O_RDONLY)
    try:
        assert io._lock(fd)  # a save in progress holds its temporary locked
        body.save(target)
    finally:
        os.close(fd)
    assert not stale.exists() and other.exists() and live.exists()
    assert ModalBody.load(target).n_modes == body.n_modes


# -- 12. only the named arrays are read, sizes capped ----------------------------------------------
def test_a_body_file_with_an_extra_array_does_not_read_it(body, tmp_path, monkeypatch):
    path = tmp_path / "body.npz"
    body.save(path)
    with zipfile.ZipFile(path, "a", compression=zipfile.ZIP_DEFLATED) as zf:
        with zf.open("junk.npy", "w", force_zip64=True) as fh:
            np.lib.format.write_array(fh, np.zeros(1_000_000))
    read = []
    real = np.lib.format.read_array
    monkeypatch.setattr(np.lib.format, "read_array", lambda fh, **kw: read.append(fh.name) or real(fh, **kw))
    ModalBody.load(path)
    assert "junk.npy" not in read and "nodes.npy" in read


def test_arrays_above_the_cap_are_too_large_not_damaged(body, tmp_path, monkeypatch):
    path = tmp_path / "r.npz"
    Simulator(body).run(1.0, t_eval=np.linspace(0, 1, 50)).save(path)
    monkeypatch.setattr(io, "MAX_READ_BYTES", 2000)
    with pytest.raises(InputError, match=r"r\.npz: too large: array '\w+'"):
        Result.load(path)
    monkeypatch.setattr(io, "MAX_READ_BYTES", 2 << 30)

    def no_memory(*a, **k):
        raise MemoryError

    monkeypatch.setattr(np.lib.format, "read_array", no_memory)
    with pytest.raises(InputError, match="too large: not enough memory") as info:
        Result.load(path)
    assert "damaged" not in str(info.value)


# -- 14. vague messages ------------------------------------------------------------------------------
def test_repr_of_a_simulator_another_thread_runs(body):
    sim = Simulator(body, loads=[sailcore.SolarPressure()])
    def run():
        with pytest.raises(IntegrationError, match="too many steps"):
            sim.run(2e4, rtol=1e-12, atol=1e-14, max_steps=10**5)

    th = threading.Thread(target=run)
    th.start()
    try:
        deadline = time.time() + 5
        seen = ""
        while time.time() < deadline and "another thread" not in seen:
            seen = repr(sim)
        assert "another thread" in seen, seen
    finally:
        th.join()
    assert "t=" in repr(sim)


# -- 11., 14. CalculiX and neutral readers: values checked, messages that name the fault ------
_DECK = """*NODE
1, 0.0, 0.0, 0.0
2, 1.0, 0.0, 0.0
*ELEMENT, TYPE=B31, ELSET=BOOM
1, 1, {end}
*MATERIAL, NAME=M
*DENSITY
{rho}
*BEAM SECTION, ELSET=BOOM, MATERIAL=M, SECTION={section}
{dims}
"""


def _deck(tmp_path, end="2", rho="1000.0", section="PIPE", dims="0.1, 0.01", node2="1.0, 0.0, 0.0"):
    path = tmp_path / "d.inp"
    path.write_text(_DECK.format(end=end, rho=rho, section=section, dims=dims).replace("1.0, 0.0, 0.0", node2))
    return path


def test_a_sound_deck_lumps_its_mass(tmp_path):
    mass, _ = interop.lumped_mass(interop.read_inp(_deck(tmp_path)))
    assert mass[1] == mass[2] > 0


_MIXED_DECK = """*NODE
1, 0.0, 0.0, 0.0
2, 2.0, 0.0, 0.0
3, 2.0, 3.0, 0.0
4, 0.0, 3.0, 0.0
5, 1.0, 0.0, 0.0
6, 4.0, 0.0, 0.0
*ELEMENT, TYPE=B32, ELSET=BOOM
1, 1, 5, 2
*ELEMENT, TYPE=S4, ELSET=FILM
2, 1, 2, 3, 4
*ELEMENT, TYPE=S3, ELSET=FILM
3, 2, 6, 3
*ELEMENT, TYPE=MASS, ELSET=PM
4, 6
*MATERIAL, NAME=M
*DENSITY
1000.0
*MATERIAL, NAME=F
*DENSITY
1500.0
*BEAM SECTION, ELSET=BOOM, MATERIAL=M, SECTION=RECT
0.1, 0.2
*SHELL SECTION, ELSET=FILM, MATERIAL=F
0.01
*MASS, ELSET=PM
7.5
"""


def test_a_deck_lumps_as_the_fe_model_does(tmp_path):
    """Lines ρAL/2 on their end nodes (not the midside node), shells ρtA/n and A/n on their
    corners, point masses on their node: the FE model's own rule (sailcore_fe::lump_masses)."""
    path = tmp_path / "mixed.inp"
    path.write_text(_MIXED_DECK)
    mass, area = interop.lumped_mass(interop.read_inp(path))
    line = 1000.0 * (0.1 * 0.2) * 2.0 / 2
    quad, tri = 2.0 * 3.0, 0.5 * 2.0 * 3.0
    expected = {1: line + 1500.0 * 0.01 * quad / 4, 2: line + 1500.0 * 0.01 * quad / 4 + 1500.0 * 0.01 * tri / 3,
                3: 1500.0 * 0.01 * quad / 4 + 1500.0 * 0.01 * tri / 3, 4: 1500.0 * 0.01 * quad / 4,
                6: 1500.0 * 0.01 * tri / 3 + 7.5}
    assert list(mass) == [1, 2, 3, 4, 6] and 5 not in mass
    assert mass == pytest.approx(expected, rel=1e-15)
    assert area == pytest.approx({1: quad / 4, 2: quad / 4 + tri / 3, 3: quad / 4 + tri / 3, 4: quad / 4, 6: tri / 3}, rel=1e-15)
    assert sum(mass.values()) == pytest.approx(1000.0 * 0.02 * 2.0 + 1500.0 * 0.01 * (quad + tri) + 7.5, rel=1e-14)


def test_lumped_masses_refuses_a_malformed_element_by_position():
    from sailcore import _core

    with pytest.raises(ValueError, match=r"invalid elements\[1\]"):
        _core.lumped_masses(3, [("point", [0], [1.0]), ("line", [0, 1, 2], [1.0, 1.0, 1.0])])
    with pytest.raises(ValueError, match=r"invalid elements\[0\]: expected node indices < n_nodes = 2, got 5"):
        _core.lumped_masses(2, [("line", [0, 5], [1.0, 1.0, 1.0])])


@pytest.mark.parametrize("kw, message", [
    (dict(node2="nan, 0.0, 0.0"), r"line 3: .*node coordinates must be finite"),
    (dict(rho="-1000.0"), r"line 8: .*density must be finite and >= 0"),
    (dict(rho="nan"), r"line 8: .*density must be finite and >= 0"),
])
def test_read_inp_refuses_non_finite_nodes_and_negative_densities(tmp_path, kw, message):
    with pytest.raises(InputError, match=message):
        interop.read_inp(_deck(tmp_path, **kw))


@pytest.mark.parametrize("kw, message", [
    (dict(end="99"), r"element 1 \(B31, ELSET=BOOM\): node 99 is not in the deck"),
    (dict(dims="0.1"), r"section of ELSET=BOOM \(PIPE\): expected 2 dimension\(s\)"),
])
def test_lumped_mass_names_missing_nodes_and_dimensions(tmp_path, kw, message):
    with pytest.raises(InputError, match=message):
        interop.lumped_mass(interop.read_inp(_deck(tmp_path, **kw)), "d.inp")


def test_read_modes_npz_checks_probe_names_against_probe_nodes(body, tmp_path):
    path = tmp_path / "m.npz"
    np.savez(path, nodes=np.zeros((1, 3)), mass=np.ones(1), modes=np.zeros((1, 3, 1)), omega=np.ones(1),
             probe_names=np.array(["hub", "tip1", "tip2", "tip3", "tip4"]), probe_nodes=np.array([0]))
    with pytest.raises(InputError, match="5 probe names but 1 probe nodes"):
        interop.read_modes_npz(path)
    np.savez(path, nodes=np.zeros((1, 3)), mass=np.ones(1), modes=np.zeros((1, 3, 1)), omega=np.ones(1),
             probe_names=np.array(["hub"]), probe_nodes=np.array([3]))
    with pytest.raises(InputError, match="probe 'hub': node 3 is not a node index 0..0"):
        interop.read_modes_npz(path)


def test_concatenating_nothing_and_saving_an_empty_result(body, tmp_path):
    with pytest.raises(ValueError, match="at least one Result"):
        Result.concatenate([])
    sim = Simulator(body)
    empty = sim.run(1.0, t_eval=np.array([]))
    assert len(empty) == 0
    empty.save(tmp_path / "empty.csv")
    header = (tmp_path / "empty.csv").read_text().splitlines()
    assert len(header) == 1 and header[0].startswith("t [s],")
