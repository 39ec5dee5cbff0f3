"""The CalculiX readers on damaged files (issue 21, item 14): a truncated or partial MODE
block, a truncated element block and an element on a node without coordinates each give
one ``InputError`` naming the file and what is missing, never a ``KeyError`` or an
``IndexError``.  The fixtures are small hand-written texts in the formats CalculiX writes
(``.inp`` deck, ASCII ``.frd`` results): no ``ccx`` needed."""

from __future__ import annotations

import numpy as np
import pytest

from sailcore import InputError, interop

#: A three-node deck: point masses on every node, node 3 is the probe "tip".
DECK = """\
*HEADING
three point masses
** probe hub = node 1
** probe tip = node 3
*NODE
1, 0.0, 0.0, 0.0
2, 1.0, 0.0, 0.0
3, 2.0, 0.0, 0.0
*ELEMENT, TYPE=MASS, ELSET=M1
11, 1
*ELEMENT, TYPE=MASS, ELSET=M2
12, 2
*ELEMENT, TYPE=MASS, ELSET=M3
13, 3
*MASS, ELSET=M1
1.0
*MASS, ELSET=M2
1.0
*MASS, ELSET=M3
1.0
"""


def frd_node(node: int, xyz) -> str:
    """One " -1" record: the id in 10 columns, then 12-column values (CalculiX's wide format)."""
    return f" -1{node:10d}" + "".join(f"{v:12.5E}" for v in xyz)


def frd_text(modes, *, elements=(), nodes=None, end=True) -> str:
    """An ASCII .frd: the node block (``nodes``, default the deck's), an element block of
    ``elements`` [(id, [node ids])] when given, and one DISP block per mode (number, ω²,
    {node: (3,)}); ``end=False`` stops the file inside the last DISP block."""
    nodes = nodes if nodes is not None else {1: (0.0, 0.0, 0.0), 2: (1.0, 0.0, 0.0), 3: (2.0, 0.0, 0.0)}
    lines = ["    1C", f"    2C{len(nodes):30d}{'':37}1"]
    lines += [frd_node(n, x) for n, x in nodes.items()] + [" -3"]
    if elements:
        lines.append(f"    3C{len(elements):30d}{'':37}1")
        for eid, conn in elements:
            lines.append(f" -1{eid:10d}{11:5d}{0:5d}{1:5d}")
            if conn:
                lines.append(" -2" + "".join(f"{c:10d}" for c in conn))
        lines.append(" -3")
    for k, (number, eig, disp) in enumerate(modes):
        lines += [f"    1PMODE{number:16d}", f"    1PGK{eig:18.5E}", f"  100CL  {100 + number:3d}{eig:12.5E}{len(disp):12d}{'':37}1",
                  " -4  DISP        4    1", " -5  D1          1    2    1    0", " -5  D2          1    2    2    0",
                  " -5  D3          1    2    3    0", " -5  ALL         1    2    0    0    1ALL"]
        lines += [frd_node(n, v) for n, v in disp.items()]
        if end or k < len(modes) - 1:
            lines.append(" -3")
    if end:
        lines.append("9999")
    return "\n".join(lines) + "\n"


MODE1 = {1: (0.0, 0.0, 0.0), 2: (0.0, 0.0, 0.5), 3: (0.0, 0.0, 1.0)}
MODE2 = {1: (0.0, 0.0, 0.0), 2: (0.0, 0.0, -0.8), 3: (0.0, 0.0, 0.6)}


@pytest.fixture
def deck(tmp_path):
    path = tmp_path / "three.inp"
    path.write_text(DECK)
    return path


def read(deck, tmp_path, text, name="three.frd"):
    path = tmp_path / name
    path.write_text(text)
    return interop.read_calculix(deck, path)


def test_the_hand_written_fixture_reads(deck, tmp_path):
    """The fixture itself is a valid pair: two modes on three nodes (so that the failures
    below come from what each case removes)."""
    got = read(deck, tmp_path, frd_text([(1, 4.0, MODE1), (2, 9.0, MODE2)]))
    np.testing.assert_allclose(got.omega, [2.0, 3.0])
    np.testing.assert_allclose(got.modes[:, 2, 1], [0.0, -0.8, 0.6])
    assert got.probes == {"hub": 0, "tip": 2} and got.mass.tolist() == [1.0, 1.0, 1.0]


def test_a_file_that_ends_inside_a_mode_block_names_the_mode(deck, tmp_path):
    # Cut after node 2 of mode 2: before this was read as one mode, silently.
    partial = {1: MODE2[1], 2: MODE2[2]}
    with pytest.raises(InputError) as e:
        read(deck, tmp_path, frd_text([(1, 4.0, MODE1), (2, 9.0, partial)], end=False), name="cut.frd")
    msg = str(e.value)
    assert "cut.frd" in msg and "ends inside" in msg and "mode 2" in msg and "truncated" in msg, msg


def test_a_partial_mode_block_names_the_mode_and_the_missing_node(deck, tmp_path):
    # Mode 2 lacks node 3, which mode 1 has (KeyError: 3 before the guard).
    partial = {1: MODE2[1], 2: MODE2[2]}
    with pytest.raises(InputError) as e:
        read(deck, tmp_path, frd_text([(1, 4.0, MODE1), (2, 9.0, partial)]), name="partial.frd")
    msg = str(e.value)
    assert "partial.frd" in msg and "mode 2" in msg and "node 3" in msg and "partial MODE block" in msg, msg
    assert not isinstance(e.value, (KeyError, IndexError))


def test_a_mode_block_without_a_deck_node_names_the_node(deck, tmp_path):
    # Every mode lacks node 3: the first mode is checked against the deck.
    with pytest.raises(InputError) as e:
        read(deck, tmp_path, frd_text([(1, 4.0, {1: MODE1[1], 2: MODE1[2]})]), name="nodes.frd")
    msg = str(e.value)
    assert "nodes.frd" in msg and "node 3" in msg and "*NODE FILE U" in msg, msg


def test_an_element_without_its_node_list_is_named(deck, tmp_path):
    # A truncated element block: element 12's " -2" line is gone (IndexError in the
    # expanded-node search before).
    text = frd_text([(1, 4.0, MODE1)], elements=[(11, [1]), (12, [])])
    with pytest.raises(InputError) as e:
        read(deck, tmp_path, text, name="elements.frd")
    msg = str(e.value)
    assert "elements.frd" in msg and "element 12" in msg and "no nodes" in msg, msg
    assert not isinstance(e.value, (KeyError, IndexError))


def test_an_element_on_a_node_without_coordinates_is_named(deck, tmp_path):
    text = frd_text([(1, 4.0, MODE1)], elements=[(12, [2, 7])])
    with pytest.raises(InputError) as e:
        read(deck, tmp_path, text, name="coords.frd")
    msg = str(e.value)
    assert "coords.frd" in msg and "element 12" in msg and "node 7" in msg and "coordinates" in msg, msg


@pytest.mark.parametrize("cut", ["nodes", "elements"])
def test_a_file_that_ends_inside_the_node_or_element_block_says_so(deck, tmp_path, cut):
    text = frd_text([(1, 4.0, MODE1)], elements=[(12, [2])])
    lines = text.splitlines()
    marker = "    3C" if cut == "nodes" else "    1PMODE"
    text = "\n".join(lines[:next(i for i, l in enumerate(lines) if l.startswith(marker)) - 1]) + "\n"
    with pytest.raises(InputError) as e:
        read(deck, tmp_path, text, name="short.frd")
    msg = str(e.value)
    assert "short.frd" in msg and "ends inside" in msg and ("node" if cut == "nodes" else "element") in msg, msg
