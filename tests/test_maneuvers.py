"""The paper's maneuvers (Sec. IV) as the shipped scenarios run them: rigid-body checks,
the tip stretching of the two formulations, and original against revised stiffness.

They run on the example boom cross (no FE analysis, first mode 0.045 Hz, period 22 s) with
durations of a few of its periods, so the whole module takes about a second.
"""

import numpy as np
import pytest

from sailcore import examples
from sailcore.plotting import hub_angle, hub_angular_velocity, hub_displacement, hub_velocity
from sailcore.scenario import EXAMPLES_DIR, load_scenario
from sailcore.structure import default_sail


@pytest.fixture(scope="module")
def body():
    return examples.boom_cross(n_elements=8, n_modes=3)


def run(name, body, t_end):
    return load_scenario(EXAMPLES_DIR / f"{name}.toml").run(body, t_end=t_end)


@pytest.fixture(scope="module")
def translational(body):
    return run("translational", body, 60.0)


def test_hub_displacement_tracks_the_rigid_parabola(body, translational):
    """z_O(t) = F t² / 2m + (elastic motion of the centre of mass relative to O): the hub
    stays within the elastic oscillation of the parabola, and removing the modal
    contribution G q / m to the centre of mass recovers it to the integration error."""
    force = 9.12e-6 * body.area.sum()
    m = body.total_mass
    G = np.einsum("i,ijk->jk", body.mass, body.modes)  # Σ m φ_k (3, n)
    for label, res in translational.results.items():
        rigid = force * res.t**2 / (2 * m)
        z = hub_displacement(res)
        elastic = res.q @ G[2] / m  # z of the centre of mass moved by the modes, body frame
        assert np.max(np.abs(z - rigid)) <= 1.01 * np.max(np.abs(elastic)) + 1e-9, label
        assert np.max(np.abs(z + elastic - rigid)) < 1e-6 * rigid[-1], label
        assert np.allclose(hub_velocity(res)[-1] * res.t[-1] / 2, rigid[-1], rtol=0.05)
        assert np.max(np.abs(elastic)) > 1e-3 * rigid[-1], "the rigid motion is visibly influenced by the vibration"


def test_tip_stretching_differs_between_formulations(translational):
    """Fig. 4c: the conventional formulation has (for transverse modes) no stretching; the
    foreshortening one shortens the boom by ½ ∫ w'² dx (u_x < 0 at tip 1 on the +x boom),
    while the deflections agree (Fig. 4d)."""
    fs = translational.results["foreshortening"].probe("tip1")
    cv = translational.results["conventional"].probe("tip1")
    assert np.max(np.abs(cv[:, 0])) < 1e-12
    assert np.min(fs[:, 0]) < -1e-4 and np.max(fs[:, 0]) <= 1e-12
    assert np.max(np.abs(fs[:, 0])) < 1e-2 * np.max(np.abs(fs[:, 2])), "the stretching is small"
    assert np.allclose(fs[:, 2], cv[:, 2], atol=1e-3 * np.max(np.abs(fs[:, 2])))
    # second order: the shortening goes as the deflection squared
    k = np.argmax(np.abs(fs[:, 2]))
    assert fs[k, 0] < 0 and np.all(fs[:, 0] >= fs[k, 0] * 1.05)


def test_rotational_maneuver_turns_about_y_as_torque_over_inertia(body):
    """Fig. 5: a +z follower force at tip 3 (on -x) turns the sail about +y; the angle
    follows τ t² / 2 I_yy (inertia about the centre of mass) to within the elastic part."""
    runs = run("rotational", body, 40.0)
    L = -body.nodes[body.probes["tip3"], 0]
    c = body.center_of_mass
    iyy = body.inertia[1, 1] - body.total_mass * (c[0] ** 2 + c[2] ** 2)
    for label, res in runs.results.items():
        theta = hub_angle(res, "y")
        rigid = 0.01 * L * res.t**2 / (2 * iyy)
        assert theta[-1] > 0 and hub_angular_velocity(res, "y")[-1] > 0
        assert abs(theta[-1] - rigid[-1]) < 0.05 * rigid[-1], label
        assert np.all(np.abs(hub_angle(res, "x")) < 1e-6 * theta[-1] + 1e-12)
    fs, cv = (runs.results[k].probe("tip1")[:, 0] for k in ("foreshortening", "conventional"))
    assert np.max(np.abs(cv)) < 1e-9 < np.max(np.abs(fs))


def test_long_term_revised_stiffness_changes_the_response(body):
    """Fig. 7: with Eq. 54 the pressure falls as the sail turns; the revised stiffness
    follows it, so the vibration drifts out of phase with the original while the rigid
    rotation stays nearly the same."""
    runs = run("long_term", body, 200.0)
    orig, rev = runs.results["foreshortening"], runs.results["foreshortening, revised"]
    th_o, th_r = hub_angle(orig, "y"), hub_angle(rev, "y")
    assert 0.1 < th_o[-1] < np.pi / 2
    assert abs(th_r[-1] - th_o[-1]) < 0.02 * th_o[-1], "rigid motion barely changes"
    dz = np.max(np.abs(rev.probe("tip1")[:, 2] - orig.probe("tip1")[:, 2]))
    assert dz > 1e-3 * np.max(np.abs(orig.probe("tip1")[:, 2])), "the vibration changes"
    # at the start both models are the same (table at load 1 = the body's frequencies)
    n0 = len(orig.t) // 20
    assert np.allclose(rev.probe("tip1")[:n0], orig.probe("tip1")[:n0], atol=1e-3 * dz + 1e-9)


def test_long_term_pressure_follows_eq_54(body):
    """The varying loads weaken as cos α: the angular acceleration at the end is the start's
    times cos θ (rigid estimate), smaller than with constant loads."""
    lt = run("long_term", body, 200.0).results["foreshortening"]
    rot = run("rotational", body, 200.0).results["foreshortening"]
    assert hub_angle(lt, "y")[-1] < hub_angle(rot, "y")[-1]
    # the hub is pushed along +Z less and less: velocity stays positive, acceleration drops
    v = lt.velocity[:, 2]
    assert v[-1] > 0 and (v[-1] - v[-len(v) // 4]) < (v[len(v) // 4] - v[0])


@pytest.fixture(scope="module")
def sail():
    return default_sail(n_modes=3)


def test_paper_sail_maneuver_1_short(sail):
    """On the paper's sail (FE modes with in-plane parts): over one period of mode 1 the hub
    lags F t²/2m by the elastic shift of the centre of mass, and the foreshortening
    formulation stretches tip 1 more than the conventional one (Fig. 4c) while the
    deflections agree (Fig. 4d)."""
    runs = run("translational", sail, 110.0)
    force = 9.12e-6 * sail.area.sum()
    G = np.einsum("i,ijk->jk", sail.mass, sail.modes)
    for label, res in runs.results.items():
        rigid = force * res.t**2 / (2 * sail.total_mass)
        dev = hub_displacement(res) - rigid
        elastic = res.q @ G[2] / sail.total_mass
        assert np.all(dev <= 1e-9), "the hub lags the centre of mass pushed ahead by the deflection"
        assert np.max(np.abs(dev)) <= 1.01 * np.max(np.abs(elastic)), label
        assert np.max(np.abs(dev + elastic)) < 0.02 * np.max(np.abs(elastic)), label
    fs, cv = (runs.results[k].probe("tip1") for k in ("foreshortening", "conventional"))
    assert np.min(fs[:, 0]) < 1.5 * np.min(cv[:, 0]) < 0
    assert np.allclose(fs[:, 2], cv[:, 2], atol=0.01 * np.max(fs[:, 2]))


def test_paper_sail_maneuver_2_angle_against_table_2(sail):
    """Fig. 5: the angle follows τ t² / 2 I_yy with Table 2's I_yy = 1.92267e5 kg m² to 1 %."""
    res = run("rotational", sail, 100.0).results["foreshortening"]
    rigid = 0.01 * 106.0 * res.t[-1] ** 2 / (2 * 1.92267e5)
    assert abs(hub_angle(res, "y")[-1] / rigid - 1) < 0.01


def test_hub_angle_and_attitude_of_a_known_rotation():
    """A rotation by θ about +y: λ = (cos θ/2, 0, sin θ/2, 0); the body z axis tilts to
    (sin θ, 0, cos θ) and the hub angle about y is θ, measured from the initial attitude."""
    from types import SimpleNamespace

    from sailcore.plotting import attitude_matrix

    theta = np.array([0.0, 0.3, 1.2, 2.5])
    lam = np.column_stack([np.cos(theta / 2), 0 * theta, np.sin(theta / 2), 0 * theta])
    a = attitude_matrix(lam)
    assert np.allclose(a[:, :, 2], np.column_stack([np.sin(theta), 0 * theta, np.cos(theta)]))
    assert np.allclose(a @ np.swapaxes(a, 1, 2), np.eye(3))
    res = SimpleNamespace(quaternion=lam, omega=np.zeros((4, 3)))
    assert np.allclose(hub_angle(res, "y"), theta) and np.allclose(hub_angle(res, "x"), 0)
    res.quaternion = lam[1:]  # measured from the first sample's attitude
    assert np.allclose(hub_angle(res, "y"), theta[1:] - theta[1])
