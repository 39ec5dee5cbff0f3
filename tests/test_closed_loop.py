"""The closed-loop example (examples/closed_loop_slew.py), short: an LQR designed on the
linear model settles the nonlinear reduced model's 10° slew, and beats a design that ignores
the flexible modes on tip deflection."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("control")

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "closed_loop_slew.py"


@pytest.fixture(scope="module")
def example():
    spec = importlib.util.spec_from_file_location("closed_loop_slew", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks itself up there
    spec.loader.exec_module(module)
    return module


def test_the_lqr_on_the_linear_model_settles_the_slew_and_tames_the_tips(example, tmp_path):
    runs, target = example.slew(n_modes=3, t_end=1600.0, dt=1.0, torque_limit=2.0)
    flex_design, flex, flex_torque, flex_settle = runs["flexible"]
    rigid_design, rigid, rigid_torque, rigid_settle = runs["rigid"]
    # Both respect the actuator limit and reach 10° about y.
    for torque in (flex_torque, rigid_torque):
        assert np.abs(torque).max() <= 2.0 + 1e-12
    assert flex_settle < 1500.0, f"the flexible design settles to 0.1° (at {flex_settle} s)"
    final = np.degrees(example.attitude.rotation_vector(flex.quaternion[-1]))
    np.testing.assert_allclose(final, [0.0, 10.0, 0.0], atol=0.1)
    # Knowing the modes: a third of the tip deflection, less overshoot, and the modes it can
    # reach damped (the umbrella mode is not coupled to a hub torque: ζ = 0 in both).
    tip = lambda r: np.abs(r.probe("tip1")[:, 2]).max()
    assert tip(flex) < 0.5 * tip(rigid), (tip(flex), tip(rigid))
    overshoot = lambda r: np.degrees(example.attitude.rotation_vector(r.quaternion)[:, 1]).max() - 10.0
    assert overshoot(flex) < 0.5 * overshoot(rigid)
    assert np.all(flex_design.poles.real < 1e-9)
    assert example.modal_damping(flex_design)[2:].min() > 0.3
    assert example.modal_damping(rigid_design)[2:].min() < example.modal_damping(flex_design)[2:].min()
    example.plot(runs, target, tmp_path / "slew.png")
    assert (tmp_path / "slew.png").stat().st_size > 10_000
