"""A SOL 103 OP2 and BDF of a sailcore body, written with pyNastran (tests only: NASTRAN itself
cannot run here).  The BDF holds the grids and a CONM2 per lumped mass; the OP2 the modes as
MSC OUGV1 real eigenvectors (T1..T3 the shapes, R1..R3 the rotations, eigenvalues Ω²)
and the grids (GEOM1)."""

from __future__ import annotations

import numpy as np


def write_sol103(folder, body):
    from pyNastran.bdf.bdf import BDF
    from pyNastran.bdf.case_control_deck import CaseControlDeck
    from pyNastran.op2.op2_geom import OP2Geom
    from pyNastran.op2.tables.oug.oug_eigenvectors import RealEigenvectorArray

    n_nodes, n = body.n_nodes, body.n_modes
    model = BDF(debug=False, log=None)
    model.sol = 103
    model.case_control_deck = CaseControlDeck(["SUBCASE 1", "  METHOD = 1", "  DISP = ALL", "BEGIN BULK"])
    for i, x in enumerate(body.nodes):
        model.add_grid(i + 1, list(map(float, x)))
    for i, m in enumerate(body.mass):
        if m > 0:
            model.add_conm2(100000 + i, i + 1, float(m))
    # one element with mass, to check that element masses are lumped on their grids:
    # a CONROD of rho A L = 10 * 0.01 * L kg between the first two grids
    model.add_mat1(1, 1e9, None, 0.3, rho=10.0)
    model.add_conrod(900000, 1, [1, 2], A=0.01)
    model.add_eigrl(1, nd=n)
    bdf = folder / "model.bdf"
    model.write_bdf(str(bdf))

    node_gridtype = np.array([[i + 1, 1] for i in range(n_nodes)], dtype=np.int32)
    data = np.zeros((n, n_nodes, 6), dtype=np.float32)
    data[:, :, :3] = body.modes.transpose(2, 0, 1)
    if body.rotations is not None:
        data[:, :, 3:] = body.rotations.transpose(2, 0, 1)
    omega = np.asarray(body.omega, dtype=float)
    vectors = RealEigenvectorArray.add_modal_case(
        "OUGV1", node_gridtype, data, 1, np.arange(1, n + 1), omega ** 2, omega / (2 * np.pi),
        is_sort1=True, title="sailcore fixture", subtitle="", label="")
    vectors.table_code = 7  # eigenvectors (add_modal_case keeps OUG's displacement code 1)
    op2 = OP2Geom(debug=False, log=None)  # results and the GEOM1 grids
    op2.set_as_msc()
    for i, x in enumerate(body.nodes):
        op2.add_grid(i + 1, list(map(float, x)))
    op2.eigenvectors[1] = vectors
    path = folder / "modes.op2"
    op2.write_op2(str(path), post=-1, endian=b"<", skips=None, nastran_format="msc")
    return path, bdf
