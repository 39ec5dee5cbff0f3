"""`sailcore export --format vtk|png`: the viewers' files from the command line."""

from __future__ import annotations

import numpy as np
import pytest

from sailcore import Simulator, SolarPressure, cli, examples

meshio = pytest.importorskip("meshio")


def test_export_vtk_with_a_result_and_png(tmp_path, capsys):
    body = examples.boom_cross(n_modes=2, n_elements=3)
    body_file = tmp_path / "body.npz"
    body.save(body_file)
    res = Simulator(body, loads=[SolarPressure()]).run(100.0, t_eval=np.linspace(0, 100, 5))
    run_file = tmp_path / "run.npz"
    res.save(run_file)
    out = tmp_path / "vtk"
    assert cli.main(["export", "--format", "vtk", "--body", str(body_file), "--result", str(run_file), "--out", str(out)]) == 0
    assert "open modes.pvd and result.pvd" in capsys.readouterr().out
    assert (out / "modes.pvd").exists() and (out / "result.pvd").exists()
    mesh = meshio.read(out / "body.vtu")
    np.testing.assert_allclose(mesh.points, body.nodes, atol=1e-9)
    assert len(list(out.glob("result_*.vtu"))) == 5
    pngs = tmp_path / "png"
    assert cli.main(["export", "--format", "png", "--body", str(body_file), "--out", str(pngs), "-q"]) == 0
    assert sorted(p.name for p in pngs.glob("*.png")) == ["mode_1.png", "mode_2.png"]


def test_export_to_a_directory_refuses_a_file_name(tmp_path, capsys):
    body = examples.boom_cross(n_modes=1, n_elements=2)
    body.save(tmp_path / "b.npz")
    assert cli.main(["export", "--format", "vtk", "--body", str(tmp_path / "b.npz"), "--out", str(tmp_path / "x.vtu")]) == 2
    assert "writes a directory (no suffix), got" in capsys.readouterr().err
