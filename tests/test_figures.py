"""Figures and files people can read (issue 11, items 5-6): the extra panels of the
maneuver figures, units in the files, the command line's probes, --dpi, signed summaries and
shipped scenario names.  On the example boom cross (no FE analysis) and short runs."""

import struct
import subprocess
import sys

import numpy as np
import pytest

import sailcore
from sailcore import examples, plotting
from sailcore.cli import main
from sailcore.scenario import EXAMPLES_DIR, load_scenario

pytest.importorskip("matplotlib")


@pytest.fixture(scope="module")
def body():
    return examples.boom_cross(n_elements=6, n_modes=3)


@pytest.fixture(scope="module")
def body_file(body, tmp_path_factory):
    path = tmp_path_factory.mktemp("body") / "cross.npz"
    body.save(path)
    return path


@pytest.fixture(scope="module")
def translational(body):
    return load_scenario(EXAMPLES_DIR / "translational.toml").run(body, t_end=40.0)


@pytest.fixture(scope="module")
def long_term(body):
    return load_scenario(EXAMPLES_DIR / "long_term.toml").run(body, t_end=40.0)


def png_size(path):
    with open(path, "rb") as fh:
        head = fh.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", head[16:24])


def test_rigid_acceleration_and_the_hub_deviation(body, translational):
    """F/m of the pressure is p Σ a / m (flat body, normals z); the hub's deviation from
    F t²/2m is minus the centre-of-mass offset of the modes, -(Σ m Φ q)_z / m."""
    loads = [sailcore.SolarPressure(), sailcore.PointForce("tip1", [0.0, 0.0, 0.002])]
    a = plotting.rigid_acceleration(body, loads)
    assert a == pytest.approx((9.12e-6 * body.area.sum() + 0.002) / body.total_mass, rel=1e-14)
    accel = plotting.rigid_acceleration(body, [sailcore.SolarPressure()])
    G = np.einsum("i,ijk->jk", body.mass, body.modes)
    res = translational.results["conventional"]
    deviation = plotting.hub_deviation(res, accel)
    lag = -res.q @ G[2] / body.total_mass
    assert np.max(np.abs(lag)) > 1e-3
    np.testing.assert_allclose(deviation, lag, rtol=0, atol=1e-6 * np.max(np.abs(lag)))


def test_the_translational_figure_shows_the_lag_and_the_difference(translational, tmp_path):
    res = translational.results
    accel = 1e-3
    fig = plotting.maneuver_figure(res, probe="tip1", difference=("foreshortening", "conventional"),
                                   rigid_acceleration=accel)
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title(loc="left") for ax in visible] == ["a)", "b)", "c)", "d)", "e)", "f)"]
    e, f = visible[4], visible[5]
    assert "F t²/2m" in e.get_ylabel() and "conventional − foreshortening" in f.get_ylabel()
    for line, r in zip(e.get_lines(), res.values()):
        np.testing.assert_allclose(line.get_ydata(), 1e3 * plotting.hub_deviation(r, accel))
    (diff,) = f.get_lines()
    a, b = res["foreshortening"].probe("tip1")[:, 2], res["conventional"].probe("tip1")[:, 2]
    if np.abs(b - a).max() <= plotting.ROUNDOFF * max(np.abs(a).max(), np.abs(b).max()):
        # the two formulations agree to round-off here: drawn as zero and said so (issue 23)
        np.testing.assert_array_equal(diff.get_ydata(), 0.0)
        assert "equal to round-off" in f.get_ylabel()
    else:
        np.testing.assert_allclose(diff.get_ydata(), b - a)
    with pytest.raises(ValueError, match="invalid difference"):
        plotting.maneuver_figure(res, difference=("foreshortening", "revised"))
    with pytest.raises(ValueError, match="only for the translational"):
        plotting.maneuver_figure(res, kind="rotational", rigid_acceleration=accel)


def test_every_probe_can_be_plotted(long_term):
    fig = plotting.maneuver_figure(long_term.results, kind="rotational", probe=["tip1", "tip3"],
                                   difference=tuple(long_term.results))
    visible = [ax for ax in fig.axes if ax.get_visible()]
    c, d = visible[2], visible[3]
    assert len(c.get_lines()) == len(d.get_lines()) == 4  # 2 runs x 2 probes
    tip3 = long_term.results["foreshortening, revised"].probe("tip3")
    np.testing.assert_allclose(d.get_lines()[3].get_ydata(), tip3[:, 2])
    labels = [t.get_text() for t in visible[0].get_legend().get_texts()]
    assert labels == ["foreshortening", "foreshortening, revised", "tip1", "tip3"]
    assert "hub angle difference" in visible[4].get_ylabel() and len(visible[5].get_lines()) == 2


def test_scenario_files_carry_units_and_the_hub_angle(long_term, tmp_path):
    long_term.save(tmp_path / "r.npz")
    with np.load(tmp_path / "r.npz") as f:
        units = dict(f["units"])
        angle = f["foreshortening_revised/hub_angle"]
    assert units["foreshortening/t"] == "s" and units["foreshortening_revised/probe_tip3"] == "m"
    assert units["foreshortening/hub_angle"] == "rad" and units["foreshortening/q"] == "m kg^0.5"
    res = long_term.results["foreshortening, revised"]
    np.testing.assert_allclose(angle[:, 1], plotting.hub_angle(res, "y"), rtol=0, atol=1e-15)
    assert np.max(np.abs(angle[:, 1])) > 1e-3
    # A single Result: the same units; it reads back as a Result, and a .csv plainly cannot be.
    res.save(tmp_path / "one.npz")
    with np.load(tmp_path / "one.npz") as f:
        assert dict(f["units"])["energy"] == "J" and f["hub_angle"].shape == (len(res.t), 3)
    back = sailcore.Result.load(tmp_path / "one.npz")
    assert isinstance(back, sailcore.Result) and np.array_equal(back.probe("tip3"), res.probe("tip3"))
    res.save(tmp_path / "one.csv")
    header = (tmp_path / "one.csv").read_text().splitlines()[0].split(",")
    assert header[:2] == ["t [s]", "position_0 [m]"] and "hub_angle_1 [rad]" in header
    with pytest.raises(ValueError, match="only .npz results can be read back"):
        sailcore.Result.load(tmp_path / "one.csv")


def cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "sailcore", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=600)


def test_cli_probes_dpi_and_signed_summary(tmp_path, body_file):
    out = cli("run", "rotational", "--body", body_file, "--t-end", 10, "--plot", "f.png", "--dpi", 40, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    # The loaded tip 3 is summarised (and plotted) by default, with signed values in mm and m.
    assert "peak tip1 deflection u_z +" in out.stdout and "peak tip3 deflection u_z" in out.stdout
    assert "stretching u_x" in out.stdout and " mm" in out.stdout and "hub angle about y +" in out.stdout
    small = png_size(tmp_path / "f.png")
    out = cli("run", "rotational", "--body", body_file, "--t-end", 10, "--plot", "g.png", "--dpi", 80,
              "--probe", "all", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert all(f"peak tip{i} deflection" in out.stdout for i in range(1, 5))
    assert png_size(tmp_path / "g.png") == (2 * small[0], 2 * small[1])


@pytest.mark.parametrize("args, message", [
    (["--probe", "tip7"], "--probe: expected one of"),
    (["--probe", "tp3"], "did you mean 'tip3'?"),
    (["--dpi", "0"], "--dpi: expected an integer from 10 to 1200, got 0"),
])
def test_cli_bad_probe_or_dpi(tmp_path, body_file, capsys, args, message):
    assert main(["run", "rotational", "--body", str(body_file), "--t-end", "1", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("sailcore: error:") and message in err and len(err.splitlines()) == 1


def test_cli_finds_the_shipped_scenarios_outside_a_checkout(tmp_path, body_file):
    """A folder with no examples/: the source tree's path and NAME.toml name the shipped files."""
    assert EXAMPLES_DIR.name == "scenarios" and EXAMPLES_DIR.parent.name == "sailcore"  # inside the package
    for arg in ("examples/rotational.toml", "rotational.toml"):
        out = cli("run", arg, "--body", body_file, "--t-end", 1, cwd=tmp_path)
        assert out.returncode == 0, out.stderr
        assert out.stdout.startswith("sailcore: rotational:")
    out = cli("run", "examples/rotatinal.toml", cwd=tmp_path)
    assert out.returncode == 2 and "did you mean 'rotational'" in out.stderr
    # A file of that name here wins over the shipped one.
    (tmp_path / "examples").mkdir()
    (tmp_path / "examples" / "rotational.toml").write_text('name = "mine"\n[body]\nkind = "boom_cross"\n'
                                                           '[integrator]\nt_end = 1.0\n')
    out = cli("run", "examples/rotational.toml", "--body", body_file, cwd=tmp_path)
    assert out.returncode == 0 and out.stdout.startswith("sailcore: mine:"), out.stderr
