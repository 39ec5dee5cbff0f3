"""VTK files (sailcore.io.write_vtk) and mode-shape pictures, read back independently:
meshio reads the .vtu files, ElementTree the .pvd collections, and the deformed positions
are rebuilt here from the Euler parameters (Eq. 50 transcribed) and the core's probes."""

import pickle
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import sailcore
from sailcore import examples, plotting, viewers

meshio = pytest.importorskip("meshio")


@pytest.fixture(scope="module")
def sail():
    """A coarse prestressed sail (4 film divisions: 342 nodes, 384 triangles)."""
    return sailcore.SquareSail(film_divisions=4).analyze(n_modes=3).body


@pytest.fixture(scope="module")
def turning(sail):
    """20 s of the rotational maneuver (pressure plus the tip-3 follower force)."""
    loads = [sailcore.SolarPressure(), sailcore.PointForce("tip3", [0.0, 0.0, 0.01], follower=True)]
    sim = sailcore.Simulator(sail, loads=loads)
    sim.set_state(omega=[0.002, 0.004, -0.001])  # a visible rotation about every axis
    return sim.run(20.0, t_eval=np.linspace(0.0, 20.0, 11))


def attitude(lam):
    """Body -> inertial rotation of Euler parameters (λ0, λ1, λ2, λ3), Eq. 50 written out."""
    l0, e = lam[0], np.asarray(lam[1:])
    cross = np.array([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])
    return (l0 * l0 - e @ e) * np.eye(3) + 2 * np.outer(e, e) + 2 * l0 * cross


def pvd_entries(path):
    root = ET.parse(path).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


def test_the_body_and_its_modes(sail, tmp_path):
    paths = sailcore.io.write_vtk(tmp_path / "vtk", sail)
    names = [p.name for p in paths]
    assert names == ["body.vtu", "mode_1.vtu", "mode_2.vtu", "mode_3.vtu", "modes.pvd"]
    assert all(p.parent == tmp_path / "vtk" and p.stat().st_size > 0 for p in paths)
    mesh = meshio.read(paths[0])
    np.testing.assert_allclose(mesh.points, sail.nodes, rtol=0, atol=1e-12)
    conn = sail.connectivity
    tri = mesh.cells_dict["triangle"]
    np.testing.assert_array_equal(tri, conn["film"])
    lines = mesh.cells_dict["line"]  # beams, then cables
    np.testing.assert_array_equal(lines, np.vstack([conn["beams"], conn["cables"]]))
    part = np.concatenate(mesh.cell_data["part"])
    assert np.bincount(part).tolist() == [0, len(conn["film"]), len(conn["beams"]), len(conn["cables"])]
    np.testing.assert_allclose(mesh.point_data["mass"], sail.mass, rtol=1e-15)
    for k in range(3):
        np.testing.assert_allclose(mesh.point_data[f"mode_{k + 1}"], sail.modes[:, :, k], rtol=1e-15)
    # Each mode file is the mesh deformed by its (scaled) shape: largest displacement 10 % of the size.
    size = np.max(np.linalg.norm(sail.nodes, axis=1))
    for k, path in enumerate(paths[1:4]):
        m = meshio.read(path)
        u = m.points - sail.nodes
        assert np.max(np.linalg.norm(u, axis=1)) == pytest.approx(0.1 * size, rel=1e-12)
        scale = u[np.argmax(np.abs(u[:, 2])), 2] / sail.modes[np.argmax(np.abs(u[:, 2])), 2, k]
        np.testing.assert_allclose(u, scale * sail.modes[:, :, k], atol=1e-9 * size)
        np.testing.assert_allclose(m.point_data["normal_deflection"],
                                   np.einsum("ij,ij->i", u, sail.normals), atol=1e-9 * size)
    assert pvd_entries(paths[-1]) == [(1.0, "mode_1.vtu"), (2.0, "mode_2.vtu"), (3.0, "mode_3.vtu")]
    # A given display scale is the largest drawn displacement, m.
    m = meshio.read(sailcore.io.write_vtk(tmp_path / "scaled", sail, mode_scale=2.5)[1])
    assert np.max(np.linalg.norm(m.points - sail.nodes, axis=1)) == pytest.approx(2.5, rel=1e-12)


def test_a_run_as_a_time_series_in_the_inertial_frame(sail, turning, tmp_path):
    paths = sailcore.io.write_vtk(tmp_path, sail, turning, name="turn", stride=3)
    series = [p for p in paths if p.name.startswith("turn_")]
    # Every third sample and the last one, listed in order with their times.
    assert [p.name for p in series] == ["turn_0000.vtu", "turn_0003.vtu", "turn_0006.vtu", "turn_0009.vtu",
                                        "turn_0010.vtu"]
    assert paths[-1].name == "turn.pvd"
    assert pvd_entries(paths[-1]) == [(t, p.name) for t, p in zip(turning.t[[0, 3, 6, 9, 10]], series)]
    assert hub_turned(turning) > 0.01
    for i, path in zip([0, 3, 6, 9, 10], series):
        m = meshio.read(path)
        a = attitude(turning.quaternion[i] / np.linalg.norm(turning.quaternion[i]))
        for probe in ("tip1", "tip3", "hub"):
            node = sail.probes[probe]
            # R_O + A (r_f + u_f) with the core's own probe displacement (Eq. 10).
            want = turning.position[i] + a @ (sail.nodes[node] + turning.probe(probe)[i])
            np.testing.assert_allclose(m.points[node], want, rtol=0, atol=1e-9)
            np.testing.assert_allclose(m.point_data["elastic_displacement"][node], turning.probe(probe)[i],
                                       rtol=0, atol=1e-12)
        # Rigid parts stay rigid: the distance hub -> node changes only by the elastic part.
        u = m.point_data["elastic_displacement"]
        np.testing.assert_allclose(m.points - turning.position[i], (sail.nodes + u) @ a.T, rtol=0, atol=1e-9)
    assert np.max(np.abs(u[:, 2])) > 1e-3  # the check saw a deformed sail


def test_far_from_the_origin_the_positions_are_relative_to_the_start(sail, tmp_path):
    """Maneuver 3 runs 1.5e11 m from the sun: by default the series is written relative to
    where O starts (inertial axes), so that single-precision rendering keeps millimetres."""
    start = np.array([0.0, 0.0, 1.5254e11])
    sim = sailcore.Simulator(sail, loads=[sailcore.SolarPressure(varying=True)])
    sim.set_state(position=start)
    res = sim.run(10.0, t_eval=[0.0, 5.0, 10.0])
    shifted = meshio.read(sailcore.io.write_vtk(tmp_path / "a", sail, res)[-2])
    absolute = meshio.read(sailcore.io.write_vtk(tmp_path / "b", sail, res, shift_origin=False)[-2])
    np.testing.assert_allclose(absolute.points - start, shifted.points, rtol=0, atol=1e-4)
    np.testing.assert_allclose(absolute.points[:, 2], start[2], rtol=1e-9)
    a = attitude(res.quaternion[-1] / np.linalg.norm(res.quaternion[-1]))
    tip = sail.probes["tip1"]
    np.testing.assert_allclose(shifted.points[tip], res.position[-1] - start + a @ (sail.nodes[tip] + res.probe("tip1")[-1]),
                               rtol=0, atol=1e-9)
    assert np.max(np.abs(shifted.points)) < 200.0  # metres, not 1.5e11


def hub_turned(result):
    return float(np.max(np.linalg.norm(plotting.hub_rotation_vector(result), axis=1)))


def test_the_foreshortening_is_in_the_drawn_displacement(sail, turning):
    """The drawn field is the run's formulation's: the conventional field (Φ q) differs from
    the foreshortening one by the second-order shortening, which the probes include."""
    fore = viewers.elastic_displacements(sail, turning)
    conv = viewers.elastic_displacements(sail, turning, formulation="conventional")
    np.testing.assert_allclose(conv, np.einsum("iak,tk->tia", sail.modes, turning.q), rtol=0, atol=1e-12)
    tip = sail.probes["tip1"]
    np.testing.assert_allclose(fore[:, tip], turning.probe("tip1"), rtol=0, atol=1e-12)
    assert 0 < np.max(np.abs(fore - conv)) < 0.1 * np.max(np.abs(conv))


def test_the_body_frame_draws_the_elastic_motion_alone(sail, turning, tmp_path):
    paths = sailcore.io.write_vtk(tmp_path, sail, turning, frame="body")
    last = meshio.read(paths[-2])
    np.testing.assert_allclose(last.points, sail.nodes + viewers.elastic_displacements(sail, turning)[-1], atol=1e-12)


def test_a_body_without_connectivity_is_written_as_points(tmp_path):
    b = examples.boom_cross(n_elements=3, n_modes=2)
    assert b.connectivity["beams"].shape == (13, 2) and len(b.connectivity["film"]) == 0
    bare = sailcore.ModalBody(b.nodes, b.mass, b.modes, b.omega, probes=b.probes)
    assert bare.connectivity is None
    mesh = meshio.read(sailcore.io.write_vtk(tmp_path, bare)[0])
    np.testing.assert_array_equal(mesh.cells_dict["vertex"][:, 0], np.arange(bare.n_nodes))
    mesh = meshio.read(sailcore.io.write_vtk(tmp_path / "lines", b)[0])
    np.testing.assert_array_equal(mesh.cells_dict["line"], b.connectivity["beams"])


def test_connectivity_is_saved_and_pickled_with_the_body(sail, tmp_path):
    sail.save(tmp_path / "sail.npz")
    again = sailcore.ModalBody.load(tmp_path / "sail.npz")
    for copy in (again, pickle.loads(pickle.dumps(sail))):
        for kind, cells in sail.connectivity.items():
            np.testing.assert_array_equal(copy.connectivity[kind], cells)
    with np.load(tmp_path / "sail.npz") as f:
        units = dict(f["units"])
    assert units["nodes"] == "m" and units["mass"] == "kg" and units["omega"] == "rad/s"
    assert units["modes"] == "m kg^-0.5" and units["connectivity_film"] == "1"
    # A body file without connectivity still loads (older files).
    examples.cantilever_beam(n_elements=4).save(tmp_path / "beam.npz")
    arrays = dict(np.load(tmp_path / "beam.npz"))
    np.savez(tmp_path / "old.npz", **{k: v for k, v in arrays.items() if not k.startswith("connectivity")})
    assert sailcore.ModalBody.load(tmp_path / "old.npz").connectivity is None


@pytest.mark.parametrize("cells, message", [
    ({"film": [[0, 1, 400]]}, 'invalid connectivity["film"]: expected node indices < 342, got 400 in cell 0'),
    ({"beams": [[3, 3]]}, 'invalid connectivity["beams"]: expected distinct nodes in each cell, got [3, 3]'),
    ({"cables": [[0, -1]]}, 'invalid connectivity["cables"]: expected integer node indices >= 0, got -1'),
    ({"film": [[0, 1]]}, 'invalid connectivity["film"]: expected shape (*, 3), got shape [1, 2]'),
    ({"lines": [[0, 1]]}, 'invalid connectivity: expected keys "film", "beams", "cables", got "lines"'),
])
def test_bad_connectivity_is_refused_naming_the_field(sail, cells, message):
    with pytest.raises(sailcore.InputError) as err:
        sailcore.ModalBody(sail.nodes, sail.mass, sail.modes, sail.omega, connectivity=cells)
    assert str(err.value).startswith(message), str(err.value)


@pytest.mark.parametrize("option, message", [
    ({"name": "a/b"}, "invalid name"), ({"stride": 0}, "invalid stride"), ({"frame": "sun"}, "invalid frame"),
    ({"mode_scale": -1.0}, "invalid mode_scale"),
])
def test_bad_options_are_refused(sail, turning, tmp_path, option, message):
    with pytest.raises(ValueError, match=message):
        sailcore.io.write_vtk(tmp_path, sail, turning, **option)


def test_a_file_in_the_way_is_refused(sail, tmp_path):
    (tmp_path / "f").write_text("")
    with pytest.raises(NotADirectoryError):
        sailcore.io.write_vtk(tmp_path / "f", sail)
    with pytest.raises(FileNotFoundError):
        sailcore.io.write_vtk(tmp_path / "no" / "where", sail)


def test_without_meshio_it_says_how_to_install_it(tmp_path):
    code = ("import sys; sys.modules['meshio'] = None; import sailcore; from sailcore import examples; "
            f"sailcore.io.write_vtk({str(tmp_path)!r}, examples.boom_cross(n_elements=2, n_modes=1))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 1
    assert out.stderr.strip().endswith("ImportError: VTK output needs meshio: pip install 'sailcore[vtk]'")


def test_mode_pictures(sail, tmp_path):
    pytest.importorskip("matplotlib")
    paths = plotting.mode_shape_figures(sail, tmp_path, dpi=60)
    assert [p.name for p in paths] == ["mode_1.png", "mode_2.png", "mode_3.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000 for p in paths)
    fig = plotting.mode_shape_figure(sail, 1)
    ax = fig.axes[0]
    assert "mode 2" in ax.get_title() and f"{sail.frequencies_hz[1]:.6g} Hz" in ax.get_title()
    colorbar = fig.axes[1]
    # Mode 2 rocks the sail: the colours run over both signs, symmetric about zero.
    lo, hi = colorbar.get_ylim()
    assert lo == pytest.approx(-hi) and hi == pytest.approx(np.max(np.abs(
        np.einsum("ij,ij->i", sail.modes[:, :, 1], sail.normals))))
    bare = examples.boom_cross(n_elements=3, n_modes=2)
    bare = sailcore.ModalBody(bare.nodes, bare.mass, bare.modes, bare.omega)
    assert plotting.mode_shape_figures(bare, tmp_path, prefix="bare", modes=[1], dpi=50)[0].name == "bare_2.png"
    with pytest.raises(ValueError, match="invalid mode"):
        plotting.mode_shape_figure(sail, 3)
