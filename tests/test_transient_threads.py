"""SquareSail.transient(threads=...): the full FE run is the same bits on one and two threads
(the force pass sums every node in element order whatever the split), and a bad count is
refused by name."""

import numpy as np
import pytest

import sailcore

# 558 nodes, 864 membranes: several parallel tasks of elements and of nodes
MESH = dict(film_divisions=6, boom_elements=12)


@pytest.fixture(scope="module")
def sail():
    return sailcore.SquareSail(**MESH)


def test_one_and_two_threads_give_the_same_bits(sail):
    loads = [sailcore.SolarPressure(9.12e-6), sailcore.PointForce("tip3", [0.0, 0.0, 0.01], follower=True)]
    runs = [sail.transient(1.0, loads=loads, t_eval=np.linspace(0, 1.0, 11), threads=n, nodes="film") for n in (1, 2)]
    one, two = runs
    assert one.nsteps == two.nsteps > 1000
    for field in ("position", "quaternion", "omega", "energy", "angular_momentum", "nodal_displacements", "max_film_deflection"):
        np.testing.assert_array_equal(getattr(one, field), getattr(two, field), err_msg=field)
    np.testing.assert_array_equal(one.report["work"], two.report["work"])
    # the film moved: the comparison is not of zeros
    assert np.abs(one.probe("tip1")).max() > 1e-6


@pytest.mark.parametrize("threads", [0, -1, 2000])
def test_bad_thread_counts_name_the_field(sail, threads):
    with pytest.raises(sailcore.InputError, match="threads"):
        sail.transient(0.1, threads=threads)
