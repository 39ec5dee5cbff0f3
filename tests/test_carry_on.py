"""Work that carries into the next piece (issue 23): files that load back (`sailcore.load`,
`RunSet.load`, `Result.load` of a run set), results that say how they ended and what was
held, the full FE run's nodal field in VTK, progress through the interrupt hook, and the
small frictions of the command line and the figures."""

import math
import pickle
import subprocess
import sys

import numpy as np
import pytest

import sailcore
from sailcore import examples
from sailcore.progress import Scaled, bar, interactive, task

COARSE = dict(film_divisions=2, boom_elements=6)


def cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "sailcore", *map(str, args)], cwd=cwd, capture_output=True, text=True,
                          timeout=600)


@pytest.fixture(scope="module")
def body():
    return examples.boom_cross(n_elements=6, n_modes=3)


@pytest.fixture(scope="module")
def body_file(tmp_path_factory, body):
    path = tmp_path_factory.mktemp("body") / "boom_cross.npz"
    body.save(path)
    return path


@pytest.fixture(scope="module")
def full_run():
    sail = sailcore.SquareSail(**COARSE)
    return sail.transient(6.0, loads=[sailcore.SolarPressure(9.12e-6)], t_eval=np.linspace(0, 6, 13), progress=False)


# -- 1. every file sailcore writes loads back -----------------------------------------------
def test_run_output_loads_back_as_a_run_set_and_each_run_as_a_result(tmp_path, body_file):
    out = cli("run", "rotational", "--body", body_file, "--t-end", 20, "--out", "r.npz", "-q", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    runs = sailcore.load(tmp_path / "r.npz")
    assert isinstance(runs, sailcore.RunSet) and runs.name == "rotational"
    assert runs.formulations == ["foreshortening", "conventional"]
    assert sailcore.RunSet.load(tmp_path / "r.npz").formulations == runs.formulations
    conv = sailcore.Result.load(tmp_path / "r.npz", "conventional")
    assert conv.formulation == "conventional" and conv.t[-1] == 20.0
    np.testing.assert_array_equal(conv.probe("tip3"), runs["conventional"].probe("tip3"))
    assert conv.success and conv.status == 0 and conv.torque.shape == (len(conv.t), 3)
    with pytest.raises(sailcore.InputError, match="name one"):
        sailcore.Result.load(tmp_path / "r.npz")
    with pytest.raises(ValueError, match="did you mean 'conventional'"):
        sailcore.Result.load(tmp_path / "r.npz", "conventionl")
    # the run set saves and loads again as it was
    runs.save(tmp_path / "again.npz")
    again = sailcore.load(tmp_path / "again.npz")
    np.testing.assert_array_equal(again["foreshortening"].q, runs["foreshortening"].q)
    assert again.cpu.keys() == runs.cpu.keys()


def test_load_tells_the_files_apart(tmp_path, body):
    sim = sailcore.Simulator(body, loads=[sailcore.SolarPressure(9.12e-6)])
    result = sim.run(5.0)
    result.save(tmp_path / "r.npz")
    body.save(tmp_path / "b.npz")
    checkpoint = sim.checkpoint()
    checkpoint.save(tmp_path / "c.ckpt")
    assert isinstance(sailcore.load(tmp_path / "r.npz"), sailcore.Result)
    loaded_body = sailcore.load(tmp_path / "b.npz")
    assert isinstance(loaded_body, sailcore.ModalBody)
    np.testing.assert_array_equal(loaded_body.modes, body.modes)
    c = sailcore.load(tmp_path / "c.ckpt")
    assert isinstance(c, sailcore.Checkpoint) and c.state == checkpoint.state
    assert sailcore.Checkpoint.load(tmp_path / "c.ckpt").t == checkpoint.t
    # a restored checkpoint goes on bit for bit
    a = sailcore.Simulator.restore(c).run(8.0)
    b = sim.run(8.0)
    np.testing.assert_array_equal(a.q, b.q)
    result.save(tmp_path / "r.csv")
    with pytest.raises(sailcore.InputError, match="cannot be read back"):
        sailcore.load(tmp_path / "r.csv")
    (tmp_path / "x.npz").write_bytes(pickle.dumps({"a": 1}))
    with pytest.raises(sailcore.InputError, match="x.npz"):
        sailcore.load(tmp_path / "x.npz")
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    with pytest.raises(sailcore.InputError, match="not a file sailcore wrote"):
        sailcore.load(tmp_path / "other.npz")
    (tmp_path / "bad.ckpt").write_bytes(sailcore.files.CHECKPOINT_MAGIC + b"garbage")
    with pytest.raises(sailcore.InputError, match="damaged checkpoint"):
        sailcore.load(tmp_path / "bad.ckpt")


def test_export_vtk_takes_a_run_set_and_a_formulation(tmp_path, body_file):
    pytest.importorskip("meshio")
    assert cli("run", "translational", "--body", body_file, "--t-end", 10, "--out", "r.npz", "-q",
               cwd=tmp_path).returncode == 0
    out = cli("export", "--format", "vtk", "--out", "vtk", "--body", body_file, "--result", "r.npz",
              "--formulation", "conventional", "--every", 5, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    series = sorted((tmp_path / "vtk").glob("result_*.vtu"))
    assert len(series) == 5  # 21 samples: 0, 5, 10, 15, 20
    out = cli("export", "--format", "vtk", "--out", "vtk2", "--body", body_file, "--result", "r.npz", cwd=tmp_path)
    assert out.returncode == 2 and "name one" in out.stderr
    out = cli("export", "--format", "vtk", "--out", "vtk2", "--body", body_file, "--result", "r.npz",
              "--formulation", "conventional", "--every", 0, cwd=tmp_path)
    assert out.returncode == 2 and "--every" in out.stderr


# -- 4. how a run ended, and what was held ---------------------------------------------------
def test_results_say_how_they_ended_with_scipys_names(body):
    sim = sailcore.Simulator(body, loads=[sailcore.SolarPressure(9.12e-6)])
    sim.set_controls(torque=[0.0, 0.0, 2e-3])
    r = sim.run(5.0, t_eval=[0.0, 2.5, 5.0])
    assert r.success and r.status == 0 and "end of the integration interval" in r.message
    np.testing.assert_array_equal(r.torque, [[0, 0, 2e-3]] * 3)
    assert r.force.shape == (3, 3) and r.modal_force.shape == (3, body.n_modes)
    with pytest.raises(sailcore.IntegrationError) as e:
        sim.run(1e6, max_steps=3)
    failed = e.value.result
    assert not failed.success and failed.status == -1 and "too many steps" in failed.message
    joined = sailcore.Result.concatenate([r, failed])
    assert joined.status == -1 and joined.torque.shape == (len(joined.t), 3)


def test_a_stepping_recording_counts_evaluations_and_records_the_held_inputs(tmp_path, body):
    sim = sailcore.Simulator(body)
    sim.start_recording()
    for k in range(4):
        sim.step(0.5, torque=[0.0, 0.0, 1e-3 * k], substeps=2)
    r = sim.stop_recording()
    assert r.nsteps == 4 and r.nfev == 4 * 2 * 6  # Dormand-Prince 5: six evaluations a step
    np.testing.assert_array_equal(r.torque[:, 2], [0.0, 0.0, 1e-3, 2e-3, 3e-3])
    r.save(tmp_path / "rec.npz")
    back = sailcore.Result.load(tmp_path / "rec.npz")
    np.testing.assert_array_equal(back.torque, r.torque)
    assert back.nfev == r.nfev and back.status == 0


# -- 2. the full FE run in ParaView ----------------------------------------------------------
def test_the_full_runs_result_carries_its_nodal_field_and_mesh(full_run, tmp_path):
    r = full_run
    n = len(r.mesh["nodes"])
    assert r.nodal_displacements.shape == (13, n, 3)
    assert r.mesh["film"].shape[1] == 3 and r.mesh["beams"].shape[1] == 2
    # the probes are the same field at their nodes
    tip = int(np.argmin(np.linalg.norm(r.mesh["nodes"] - [106.0, 0.0, 0.0], axis=1)))
    np.testing.assert_allclose(r.nodal_displacements[:, tip], r.probe("tip1"), atol=1e-12)
    assert np.abs(r.nodal_displacements[-1, :, 2]).max() > 1e-4  # the film deflects under the pressure
    r.save(tmp_path / "full.npz")
    back = sailcore.load(tmp_path / "full.npz")
    np.testing.assert_array_equal(back.nodal_displacements, r.nodal_displacements)
    np.testing.assert_array_equal(back.mesh["film"], r.mesh["film"])


def test_write_vtk_writes_a_full_run_on_its_own_mesh_every_nth_sample(full_run, tmp_path, body):
    meshio = pytest.importorskip("meshio")
    paths = sailcore.io.write_vtk(tmp_path / "v", None, full_run, stride=4)
    names = [p.name for p in paths]
    assert names == ["result_0000.vtu", "result_0004.vtu", "result_0008.vtu", "result_0012.vtu", "result.pvd"]
    mesh = meshio.read(paths[-2])
    np.testing.assert_allclose(mesh.point_data["elastic_displacement"], full_run.nodal_displacements[-1], atol=1e-6)
    # with a body of another mesh, the run is still drawn on its own
    paths = sailcore.io.write_vtk(tmp_path / "w", body, full_run, stride=100)
    assert {p.name for p in paths} >= {"body.vtu", "result_0000.vtu", "result_0012.vtu"}
    with pytest.raises(ValueError, match="carries its own mesh"):
        sailcore.io.write_vtk(tmp_path / "x", None, sailcore.Simulator(body).run(1.0))


def test_cli_run_vtk_writes_every_run_side_by_side(tmp_path):
    pytest.importorskip("meshio")
    scenario = tmp_path / "coarse.toml"
    scenario.write_text(
        '[body]\nkind = "square_sail"\n[body.parameters]\nfilm_divisions = 2\nboom_elements = 6\n'
        '[model]\nformulations = ["foreshortening", "full"]\n[[loads]]\ntype = "solar_pressure"\n'
        '[integrator]\nt_end = 4.0\n[output]\ndt = 1.0\n')
    out = cli("run", scenario, "--vtk", "vtk", "--every", 2, "--compare", "cmp.png", "--probe", "tip1", "--probe", "tip3",
              cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    # one comparison figure per probe, named in the summary
    assert (tmp_path / "cmp.png").is_file() and (tmp_path / "cmp_tip3.png").is_file()
    assert "comparison with the full FE model: cmp.png, cmp_tip3.png" in out.stdout
    files = {p.name for p in (tmp_path / "vtk").iterdir()}
    assert {"body.vtu", "modes.pvd", "foreshortening.pvd", "full.pvd", "full_0000.vtu", "full_0004.vtu"} <= files
    assert "full_0001.vtu" not in files
    assert "VTK files: vtk" in out.stdout


# -- 3. progress through the interrupt hook -------------------------------------------------
def test_a_run_reports_its_progress_from_rust(body):
    seen = []
    sim = sailcore.Simulator(body, loads=[sailcore.SolarPressure(9.12e-6)])
    sim.run(20000.0, rtol=1e-10, atol=1e-12, t_eval=[20000.0], progress=seen.append)
    fractions = [f for f in seen if not math.isnan(f)]
    assert fractions, "no progress reported"
    assert all(0.0 <= f <= 1.0 for f in fractions)
    assert fractions == sorted(fractions) or max(fractions) > 0.5
    with pytest.raises(TypeError, match="progress"):
        sim.run(1.0, progress=3)


def test_a_callback_that_raises_stops_the_run_like_ctrl_c(body):
    sim = sailcore.Simulator(body, loads=[sailcore.SolarPressure(9.12e-6)])
    calls = []

    def stop(f):
        calls.append(f)
        raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        sim.run(1e6, rtol=1e-10, atol=1e-12, t_eval=[1e6], progress=stop)
    assert calls and sim.t < 1e6


def test_batch_and_sweep_report_their_progress(body):
    seen = []
    out = sailcore.run_batch(body, [{"q": [0.01 * i, 0, 0]} for i in range(6)], 3000.0, rtol=1e-10, atol=1e-12,
                             t_eval=[3000.0], progress=seen.append)
    assert len(out) == 6 and seen
    assert max(f for f in seen if not math.isnan(f)) == pytest.approx(1.0)
    seen.clear()
    cases = [sailcore.sweeps.Case(body=body, t_end=2000.0, loads=(sailcore.SolarPressure(p),)) for p in (1e-6, 2e-6, 3e-6)]
    sailcore.sweep(cases, rtol=1e-10, atol=1e-12, t_eval=[2000.0], progress=seen.append)
    assert seen and seen[-1] == pytest.approx(1.0)


def test_the_full_transient_reports_its_progress():
    seen = []
    sailcore.SquareSail(**COARSE).transient(20.0, t_eval=[20.0], progress=seen.append, nodal_displacements=False)
    fractions = [f for f in seen if not math.isnan(f)]
    assert fractions and 0.0 < max(fractions) <= 1.0


def test_bars_only_where_someone_is_watching(capsys):
    assert not interactive()  # pytest captures stderr: not a terminal
    assert bar(None) is None and bar(False) is None
    seen = []
    cb = bar(seen.append)
    cb(0.5)
    assert seen == [0.5]
    with pytest.raises(TypeError, match="progress"):
        bar("yes")
    scaled = Scaled(seen.append, 0.5, 1.0)
    scaled(0.5)
    scaled(float("nan"))
    assert seen[1] == 0.75 and math.isnan(seen[2])
    with task(True, total=10.0, desc="forced", unit="s") as b:
        b(0.3)
        assert b._bar.n == pytest.approx(3.0)
    assert b._bar.n == pytest.approx(10.0)  # closed at 100 %


def test_the_cli_prints_no_bar_in_a_log_and_one_with_progress(tmp_path, body_file):
    out = cli("run", "translational", "--body", body_file, "--t-end", 2, cwd=tmp_path)
    assert out.returncode == 0 and out.stderr == ""
    out = cli("run", "translational", "--body", body_file, "--t-end", 3e5, "--progress", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "running translational" in out.stderr and "100%" in out.stderr


# -- 7. the small frictions ------------------------------------------------------------------
def test_a_bad_probe_of_a_toml_load_names_the_load(tmp_path, body_file):
    scenario = tmp_path / "s.toml"
    scenario.write_text('[[loads]]\ntype = "point_force"\nprobe = "tip9"\nforce = [0, 0, 0.01]\n'
                        '[integrator]\nt_end = 1.0\n')
    out = cli("run", scenario, "--body", body_file, cwd=tmp_path)
    assert out.returncode == 2
    assert "loads[0].probe" in out.stderr and "--probe" not in out.stderr


def test_mode_shape_figures_create_their_folder(tmp_path, body):
    pytest.importorskip("matplotlib")
    from sailcore.plotting import mode_shape_figures

    paths = mode_shape_figures(body, tmp_path / "new_dir")
    assert len(paths) == body.n_modes and all(p.exists() for p in paths)
    with pytest.raises(FileNotFoundError, match="no such folder"):
        mode_shape_figures(body, tmp_path / "missing" / "deeper")


def test_comparison_figure_picks_the_kind_of_the_run():
    from sailcore.comparison import _kind_of

    sim = sailcore.Simulator(examples.boom_cross(n_elements=6, n_modes=3), loads=[sailcore.SolarPressure(9.12e-6)])
    assert _kind_of(sim.run(50.0)) == "translational"
    sim.set_controls(torque=[0.0, 1.0, 0.0])
    assert _kind_of(sim.run(100.0)) == "rotational"


def test_several_probes_are_told_apart_by_line_style(body):
    pytest.importorskip("matplotlib")
    from sailcore.plotting import maneuver_figure

    r = sailcore.Simulator(body, loads=[sailcore.SolarPressure(9.12e-6)]).run(10.0)
    fig = maneuver_figure({"foreshortening": r}, kind="translational", probe=["tip1", "tip2", "tip4"])
    lines = fig.axes[3].get_lines()
    styles = [line._dash_pattern for line in lines]
    assert len({str(s) for s in styles}) == 3  # tip2 and tip4 no longer hide one under the other


def test_run_help_says_which_figure_files_it_writes(tmp_path):
    out = cli("run", "--help", cwd=tmp_path)
    assert "FILE.pdf or FILE.svg" in " ".join(out.stdout.split())
    assert "FILE_<probe>.png" in " ".join(out.stdout.split())


def test_a_load_far_beyond_the_modes_is_named_when_the_mass_matrix_fails():
    sim = sailcore.Simulator(sailcore.default_sail(), loads=[sailcore.SolarPressure(9.12)])
    with pytest.raises(sailcore.SingularMassError) as e:
        sim.run(400.0)
    message = str(e.value)
    assert "far beyond the range of the modes" in message
    assert "loads[0] = SolarPressure(9.12 Pa, 1e+06 × the paper's 9.12e-06 Pa)" in message
    assert e.value.result.status == -1


def test_a_difference_at_round_off_is_drawn_as_zero_and_said_so():
    pytest.importorskip("matplotlib")
    from sailcore.plotting import maneuver_figure

    b = examples.boom_cross(n_elements=6, n_modes=3)
    runs = {f: sailcore.Simulator(b, formulation=f, loads=[sailcore.SolarPressure(9.12e-6)]).run(50.0, t_eval=range(51))
            for f in ("foreshortening", "conventional")}
    fig = maneuver_figure(runs, kind="translational", probe="tip1", difference=("foreshortening", "conventional"))
    panel = fig.axes[4]
    assert "round-off" in panel.get_ylabel()
    assert all(np.all(line.get_ydata() == 0) for line in panel.get_lines())


def test_a_notebook_counts_as_watching(monkeypatch):
    import types

    import sailcore.progress as progress

    class ZMQInteractiveShell:  # what ipykernel's get_ipython() returns
        pass

    fake = types.ModuleType("IPython")
    fake.get_ipython = lambda: ZMQInteractiveShell()
    monkeypatch.setitem(sys.modules, "IPython", fake)
    monkeypatch.setattr(progress, "_DEFAULT", None)  # an in-process CLI call of another test sets it
    assert progress.interactive()
    b = progress.bar(None, total=5.0, desc="notebook")
    assert isinstance(b, progress.Bar)
    b.close()
    assert progress.bar(False) is None  # off with the keyword
    progress.set_default(False)  # the CLI's -q
    try:
        assert progress.bar(None) is None
    finally:
        progress.set_default(None)
