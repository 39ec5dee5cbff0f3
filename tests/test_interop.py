"""Modes from other FE programs (issue 11, items 1-3): ModalBody(orthonormalize=True), the
CalculiX deck and .frd reader (a round trip through CalculiX when ``ccx`` is installed),
NASTRAN OP2 through pyNastran (when installed), the neutral .npz, the import/export commands."""

import shutil
import subprocess
import sys
import warnings

import numpy as np
import pytest
import scipy.linalg

import sailcore
from sailcore import examples, interop

from bodies import arrays


def program_modes(seed=3):
    """An example body's modes as another program would give them: mixed and rescaled by a
    regular T (as if normalised on another mass matrix), with frequencies of their own."""
    body = examples.skewed_cross(n_modes=4, per_boom=6)
    d = arrays(body)
    n = body.n_modes
    rng = np.random.default_rng(seed)
    t = np.eye(n) + 0.05 * rng.standard_normal((n, n))
    d["modes"] = np.einsum("ijk,kl->ijl", d["modes"], t)
    d["omega"] = np.sort(d["omega"] * (1 + 0.01 * rng.standard_normal(n)))
    d.pop("parents", None)
    d["probes"] = None
    return d, t


def test_modes_off_the_lumped_masses_are_refused_naming_the_option():
    d, _ = program_modes()
    with pytest.raises(sailcore.InputError, match="orthonormalize=True"):
        sailcore.ModalBody(d["nodes"], d["mass"], d["modes"], d["omega"])
    with pytest.raises(sailcore.InputError, match="orthonormalize=True"):
        sailcore.ModalBody(d["nodes"], d["mass"], d["modes"], d["omega"], normalize=True)


def test_orthonormalize_is_the_ritz_problem_in_the_span():
    # reference: SciPy's generalized symmetric eigensolver on K_r = diag(Ω²), M_r = Φᵀ M Φ
    d, _ = program_modes()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        body = sailcore.ModalBody(d["nodes"], d["mass"], d["modes"], d["omega"], orthonormalize=True)
    m_r = np.einsum("i,ijk,ijl->kl", d["mass"], d["modes"], d["modes"])
    lam, x = scipy.linalg.eigh(np.diag(d["omega"] ** 2), m_r)
    np.testing.assert_allclose(body.omega, np.sqrt(lam), rtol=1e-12)
    np.testing.assert_allclose(body.modal_mass, np.eye(body.n_modes), atol=1e-12)
    expected = np.einsum("ijk,kl->ijl", d["modes"], x)
    for k in range(body.n_modes):  # same shapes up to sign
        s = np.sign(np.sum(expected[:, :, k] * body.modes[:, :, k]))
        np.testing.assert_allclose(body.modes[:, :, k], s * expected[:, :, k], atol=1e-10 * np.abs(expected).max())
    np.testing.assert_allclose(body.given_omega, d["omega"])
    np.testing.assert_allclose(body.frequency_shift, np.sqrt(lam) / d["omega"] - 1, rtol=1e-10, atol=1e-14)


def test_a_large_frequency_move_warns_and_a_small_one_does_not():
    e = arrays(examples.skewed_cross(n_modes=4, per_boom=6))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        small = sailcore.ModalBody(e["nodes"], e["mass"], e["modes"] * 1.001, e["omega"], orthonormalize=True)
    np.testing.assert_allclose(small.frequency_shift, 1 / 1.001 - 1, rtol=1e-9)
    d, _ = program_modes()
    with pytest.warns(UserWarning, match="frequency_shift"):
        sailcore.ModalBody(d["nodes"], d["mass"], d["modes"] * 1.3, d["omega"], orthonormalize=True)
    plain = examples.boom_cross(n_elements=4, n_modes=2)
    assert plain.frequency_shift is None and plain.given_omega is None


def test_dependent_modes_are_refused():
    d, _ = program_modes()
    modes = d["modes"].copy()
    modes[:, :, 2] = modes[:, :, 0] - 2 * modes[:, :, 1]
    with pytest.raises(sailcore.InputError, match="linearly dependent"):
        sailcore.ModalBody(d["nodes"], d["mass"], modes, d["omega"], orthonormalize=True)


# -- neutral .npz ------------------------------------------------------------------------------
def test_neutral_npz_round_trip_and_refusals(tmp_path):
    body = examples.boom_cross(n_elements=6, n_modes=3)
    path = interop.write_modes_npz(tmp_path / "modes.npz", body)
    back = interop.read_modes_npz(path)
    for k in ("nodes", "mass", "modes", "omega", "rotations", "area", "normals"):
        np.testing.assert_array_equal(getattr(back, k), getattr(body, k))
    assert back.probes == body.probes
    rebuilt = back.body()
    np.testing.assert_allclose(rebuilt.omega, body.omega, rtol=1e-12)
    assert np.abs(rebuilt.frequency_shift).max() < 1e-12
    # another program's file: numpy.savez with the four required arrays
    np.savez(tmp_path / "other.npz", nodes=body.nodes, mass=body.mass, modes=body.modes, omega=body.omega)
    assert interop.read_modes_npz(tmp_path / "other.npz").body(orthonormalize=False).n_modes == 3
    np.savez(tmp_path / "bad.npz", nodes=body.nodes, mass=body.mass, modes=body.modes)
    with pytest.raises(sailcore.InputError, match="bad.npz.*missing 'omega'"):
        interop.read_modes_npz(tmp_path / "bad.npz")
    np.savez(tmp_path / "mm.npz", nodes=body.nodes * 1e3, mass=body.mass, modes=body.modes, omega=body.omega,
             units=np.array("nodes=mm"))
    with pytest.raises(sailcore.InputError, match="'nodes' is in 'mm'"):
        interop.read_modes_npz(tmp_path / "mm.npz")


# -- CalculiX ----------------------------------------------------------------------------------
#: A sail variant CalculiX solves robustly (docs/validation.md §6): coarse; a 10 mm film of
#: the real E·t and a thousandth of its ρ·t (expanded shells lock in bending and a thin film
#: buckles in the pretension: see the docs), under half the paper's pressure (CalculiX's
#: Newton stops at 95 % of the full pressure on this variant).
VARIANT = dict(film_divisions=2, boom_elements=6, film_thickness=1e-2, film_density=1.572 * 2.5e-6 / 1e-2,
               film_young=2.48e9 * 2.5e-6 / 1e-2, film_law="linear")
PRESSURE = 4.56e-6


def test_the_deck_names_every_part():
    deck = sailcore.SquareSail(**VARIANT).calculix_deck(PRESSURE, 5)
    for part in ("TYPE=B32R, ELSET=BOOMS", "TYPE=B31, ELSET=HUBCABLES", "TYPE=S6, ELSET=FILM", "TYPE=MASS",
                 "SECTION=PIPE", "*EXPANSION", "*BOUNDARY\n1, 1, 6", "*STEP, PERTURBATION\n*FREQUENCY\n5",
                 "**   probe tip1 = node 7"):
        assert part in deck, part
    assert deck.count("*STEP, NLGEOM") == 2
    with pytest.raises(ValueError, match="n_modes"):
        sailcore.SquareSail().calculix_deck(0.0, 0)


@pytest.fixture(scope="module")
def calculix_run(tmp_path_factory):
    if shutil.which("ccx") is None:
        pytest.skip("CalculiX (ccx) is not installed (.ci/run installs the Debian package calculix-ccx)")
    folder = tmp_path_factory.mktemp("ccx")
    sail = sailcore.SquareSail(**VARIANT)
    interop.write_calculix(folder / "sail.inp", sail, pressure=PRESSURE, n_modes=6)
    done = subprocess.run(["ccx", "-i", "sail"], cwd=folder, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0 and (folder / "sail.frd").exists(), done.stdout[-2000:]
    return folder, sail.analyze(pressure=PRESSURE, n_modes=6)


def test_calculix_statics_match_sailcores(calculix_run):
    # the probes' displacements CalculiX prints at the end of the pressure step (time 2)
    folder, _ = calculix_run
    lines = (folder / "sail.dat").read_text().splitlines()
    start = max(i for i, line in enumerate(lines) if "set PROBES and time  0.2000000E+01" in line)
    printed = {int(r.split()[0]): np.array(r.split()[1:4], dtype=float) for r in lines[start + 2:start + 8]}
    loaded = sailcore.SquareSail(**VARIANT).analyze(pressure=PRESSURE, n_modes=1, reference="loaded").body
    tip = loaded.probes["tip1"]
    w_sailcore = loaded.nodes[tip, 2]
    w_calculix = printed[tip + 1][2]
    assert 0.2 < w_sailcore < 0.4 and abs(w_calculix / w_sailcore - 1) < 0.12, (w_calculix, w_sailcore)


def test_calculix_round_trip_matches_sailcores_own_model(calculix_run):
    folder, own = calculix_run
    imported = interop.read_calculix(folder / "sail.inp", folder / "sail.frd")
    ref = own.body
    # the deck's lumped masses, areas and probes are sailcore's, node for node
    # (the deck holds 13 significant digits)
    np.testing.assert_allclose(imported.mass, ref.mass, rtol=1e-10, atol=1e-15)
    np.testing.assert_allclose(imported.area, ref.area, rtol=1e-9, atol=1e-9)
    # the deck's stress-free nodes; sailcore's r_f are the pretensioned ones (mm in plane)
    np.testing.assert_allclose(imported.nodes, ref.nodes, atol=2e-3)
    assert imported.probes == ref.probes
    # CalculiX normalises on its consistent mass: refused as given, re-solved on request
    with pytest.raises(sailcore.InputError, match="orthonormalize"):
        imported.body(orthonormalize=False)
    body = imported.body()
    assert np.abs(body.frequency_shift).max() < 0.015  # consistent vs lumped mass in the span
    # mode shapes: each of sailcore's first five modes lies in the span of CalculiX's six
    # (a sum of MACs, as modes 2-4 are a near-degenerate set whose basis is arbitrary)
    m = ref.mass

    def mac(a, b):
        return np.einsum("i,ij,ij->", m, a, b) ** 2 / (np.einsum("i,ij,ij->", m, a, a) * np.einsum("i,ij,ij->", m, b, b))

    macs = np.array([[mac(ref.modes[:, :, i], body.modes[:, :, j]) for j in range(6)] for i in range(5)])
    assert np.all(macs.sum(axis=1) > 0.99), macs
    # frequencies: within 6 % (docs/validation.md explains the differences above 2 %)
    rel = body.frequencies_hz[:5] / ref.frequencies_hz[:5] - 1
    assert np.all(np.abs(rel) < 0.06), rel
    # the beam rotations from CalculiX's expanded sections: the tip's out-of-plane rotation
    tip = ref.probes["tip1"]
    k = int(np.argmax(macs[0]))
    sign = np.sign(np.einsum("i,ij,ij->", m, ref.modes[:, :, 0], body.modes[:, :, k]))
    np.testing.assert_allclose(sign * body.rotations[tip, 1, k], ref.rotations[tip, 1, 0], rtol=0.05)


def test_import_and_export_commands(calculix_run, tmp_path):
    folder, _ = calculix_run

    def cli(*args):
        return subprocess.run([sys.executable, "-m", "sailcore", *map(str, args)], cwd=tmp_path,
                              capture_output=True, text=True, timeout=300)

    out = cli("import", folder / "sail.inp", folder / "sail.frd", "--out", "body.npz")
    assert out.returncode == 0, out.stderr
    assert "mode 1:" in out.stdout and "% from the given" in out.stdout
    body = sailcore.ModalBody.load(tmp_path / "body.npz")
    assert body.n_modes == 6
    out = cli("import", folder / "sail.inp", folder / "sail.frd", "--out", "b.npz", "--no-orthonormalize")
    assert out.returncode == 2 and "orthonormalize=True" in out.stderr
    out = cli("export", "--format", "npz", "--body", "body.npz", "--out", "neutral.npz")
    assert out.returncode == 0, out.stderr
    out = cli("import", "neutral.npz", "--out", "again.npz", "-q")
    assert out.returncode == 0 and out.stdout == ""
    np.testing.assert_allclose(sailcore.ModalBody.load(tmp_path / "again.npz").omega, body.omega, rtol=1e-12)
    args = [f"--set={k}={v}" for k, v in VARIANT.items()]
    out = cli("export", "--format", "calculix", "--out", "deck.inp", "--pressure", str(PRESSURE), "--n-modes", "6", *args)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "deck.inp").read_text() == (folder / "sail.inp").read_text()
    out = cli("export", "--format", "calculix", "--out", "deck.txt")
    assert out.returncode == 2 and ".inp" in out.stderr
    out = cli("import", "results.xyz", "--out", "x.npz")
    assert out.returncode == 2 and "--format" in out.stderr


def test_a_damaged_frd_is_an_input_error(tmp_path, calculix_run):
    folder, _ = calculix_run
    lines = (folder / "sail.frd").read_text().splitlines()
    cut = next(i for i, line in enumerate(lines) if "PMODE" in line)
    (tmp_path / "cut.frd").write_text("\n".join(lines[:cut]) + "\n")
    with pytest.raises(sailcore.InputError, match="cut.frd: no modes"):
        interop.read_calculix(folder / "sail.inp", tmp_path / "cut.frd")


# -- NASTRAN -----------------------------------------------------------------------------------
def test_nastran_op2_round_trip(tmp_path):
    """Modes of a small sailcore body written as a SOL 103 OP2 with pyNastran's writer, then
    read back with the masses of the BDF (CONM2); runs where pyNastran is installed
    (``sailcore[nastran]``: pyNastran 1.4 needs numpy < 2, so it is not in the test extra)."""
    try:
        from pyNastran.op2.op2 import OP2  # noqa: F401
    except Exception as exc:  # absent, or pyNastran 1.4 under numpy 2 (AttributeError)
        pytest.skip(f"pyNastran is not usable here: {type(exc).__name__}: {exc}")
    from nastran_fixture import write_sol103

    body = examples.skewed_cross(n_modes=3, per_boom=4)
    op2, bdf = write_sol103(tmp_path, body)
    imported = interop.read_nastran(op2, bdf=bdf)
    np.testing.assert_allclose(imported.nodes, body.nodes, atol=1e-6)
    rod = 10.0 * 0.01 * np.linalg.norm(body.nodes[1] - body.nodes[0])  # the fixture's CONROD
    np.testing.assert_allclose(imported.mass, body.mass + np.r_[rod / 2, rod / 2, np.zeros(body.n_nodes - 2)], rtol=1e-6)
    np.testing.assert_allclose(imported.rotations, body.rotations, rtol=1e-6, atol=1e-7 * np.abs(body.rotations).max())
    # with the body's own masses (a given mass file) the modes come back as they were
    np.save(tmp_path / "mass.npy", body.mass)
    given = interop.read_nastran(op2, mass=tmp_path / "mass.npy")
    np.testing.assert_allclose(given.nodes, body.nodes, atol=1e-6)
    rebuilt = given.body()
    np.testing.assert_allclose(rebuilt.omega, body.omega, rtol=1e-6)
    np.testing.assert_allclose(np.abs(np.einsum("i,ijk,ijk->k", body.mass, rebuilt.modes, body.modes)), 1, rtol=1e-6)
    with pytest.raises(sailcore.InputError, match="mass has shape"):
        interop.read_nastran(op2, mass=body.mass[:-1])
