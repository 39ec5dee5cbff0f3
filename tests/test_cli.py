"""The command line, run as a user would (``python -m sailcore`` in a temporary folder)."""

import subprocess
import sys

import numpy as np
import pytest

import sailcore
from sailcore import examples
from sailcore.scenario import EXAMPLES_DIR

SHIPPED = sorted(EXAMPLES_DIR.glob("*.toml"))


def sailcore_cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "sailcore", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def body_file(tmp_path_factory):
    """A small saved body so that the scenario runs need no FE analysis."""
    path = tmp_path_factory.mktemp("body") / "boom_cross.npz"
    examples.boom_cross(n_elements=6, n_modes=3).save(path)
    return path


def test_help_lists_the_commands(tmp_path):
    out = sailcore_cli("--help", cwd=tmp_path)
    assert out.returncode == 0 and "run" in out.stdout and "modes" in out.stdout
    out = sailcore_cli("run", "--help", cwd=tmp_path)
    assert out.returncode == 0 and "--plot" in out.stdout and "--out" in out.stdout


@pytest.mark.parametrize("scenario", SHIPPED, ids=lambda p: p.stem)
def test_each_shipped_scenario_runs_and_its_outputs_load_back(scenario, tmp_path, body_file):
    out = sailcore_cli("run", scenario, "--body", body_file, "--t-end", 30, "--out", "r.npz",
                       "--plot", "f.png", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "CPU" in out.stdout and "steps" in out.stdout and "peak tip1 deflection" in out.stdout
    with np.load(tmp_path / "r.npz") as f:
        labels = list(f["variants"])
        assert len(labels) == (2 if scenario.stem != "long_term" else 2)
        for label in labels:
            t = f[f"{label}/t"]
            assert t[0] == 0.0 and np.isclose(t[-1], 30.0)
            assert f[f"{label}/probe_tip1"].shape == (len(t), 3)
            assert f[f"{label}/quaternion"].shape == (len(t), 4)
    assert (tmp_path / "f.png").stat().st_size > 10_000


def test_csv_output_loads_back(tmp_path, body_file):
    out = sailcore_cli("run", EXAMPLES_DIR / "translational.toml", "--body", body_file, "--t-end", 5,
                       "--out", "r.csv", "-q", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout == ""
    header = (tmp_path / "r.csv").read_text().splitlines()[0].split(",")
    table = np.loadtxt(tmp_path / "r.csv", delimiter=",", skiprows=1)
    column = dict(zip(header, table.T))
    assert header[0] == "t [s]" and column["t [s]"][-1] == 5.0
    assert {"foreshortening_probe_tip1_2 [m]", "conventional_energy [J]", "conventional_q_0 [m kg^0.5]",
            "foreshortening_hub_displacement [m]", "foreshortening_hub_angle_1 [rad]"} <= set(header)
    # Every column says its unit.
    assert all(name.endswith("]") and " [" in name for name in header)


def test_a_scenario_can_name_a_shipped_example(tmp_path, body_file):
    out = sailcore_cli("run", "rotational", "--body", body_file, "--t-end", 2, cwd=tmp_path)
    assert out.returncode == 0, out.stderr and "hub angle" in out.stdout


def test_scenario_with_an_npz_body_relative_to_it(tmp_path, body_file):
    (tmp_path / "s.toml").write_text(
        f'[body]\nkind = "npz"\npath = "{body_file.name}"\n[[loads]]\ntype = "solar_pressure"\n'
        '[integrator]\nt_end = 3.0\n')
    (tmp_path / body_file.name).write_bytes(body_file.read_bytes())
    out = sailcore_cli("run", "s.toml", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "hub displacement" in out.stdout


def test_no_scenario_runs_maneuver_1_on_the_default_sail(tmp_path):
    out = sailcore_cli("run", "--t-end", 2, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    first = out.stdout.splitlines()[0]
    assert first.startswith("sailcore: translational")
    assert "default_sail" in first


def test_modes_saves_a_body(tmp_path):
    out = sailcore_cli("modes", "--out", "sail.npz", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "mode 1:" in out.stdout
    body = sailcore.ModalBody.load(tmp_path / "sail.npz")
    assert body.n_modes == 3 and {"tip1", "tip3"} <= set(body.probes)


BAD = {
    "missing": "[integrator]\nrtol = 1e-6\n",
    "wrong_type": '[integrator]\nt_end = "long"\n',
    "negative": "[integrator]\nt_end = -100.0\n",
    "unknown_key": "[integrator]\nt_end = 1.0\nstep = 0.1\n",
    "bad_toml": "[integrator\nt_end = 1.0\n",
    "probe": '[body]\nkind = "boom_cross"\n[integrator]\nt_end = 1.0\n[output]\nprobes = ["tip7"]\n',
    "load_probe": '[body]\nkind = "boom_cross"\n[[loads]]\ntype = "point_force"\nprobe = "top"\n'
                  'force = [0, 0, 1]\n[integrator]\nt_end = 1.0\n',
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_scenarios_exit_non_zero_with_one_line(name, tmp_path):
    (tmp_path / "bad.toml").write_text(BAD[name])
    out = sailcore_cli("run", "bad.toml", cwd=tmp_path)
    assert out.returncode != 0
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sailcore: error:"), out.stderr
    assert "Traceback" not in out.stderr and out.stdout == ""


@pytest.mark.parametrize("args", [("run", "nowhere.toml"), ("run", "--t-end", "-1"),
                                  ("run", "--out", "r.txt"), ("run", "--body", "missing.npz")])
def test_bad_arguments_exit_non_zero_with_one_line(args, tmp_path):
    out = sailcore_cli(*args, cwd=tmp_path)
    assert out.returncode != 0
    assert len(out.stderr.strip().splitlines()) == 1 and "Traceback" not in out.stderr


def test_plot_without_matplotlib_says_how_to_install_it(tmp_path):
    code = ("import sys; sys.modules['matplotlib'] = None; from sailcore.cli import main; "
            "sys.exit(main(['run', '--plot', 'f.png']))")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.strip() == "sailcore: error: plotting needs matplotlib: pip install 'sailcore[plot]'"
