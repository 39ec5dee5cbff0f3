"""The sail's structural model: the five-point connected square sail of Li, Ma & Wang
(2011), Sec. III, analysed by sailcore's own FE code (rust/sailcore-fe).

``SquareSail(**parameters)`` holds the parameters (defaults: the paper's sail);
``.analyze()`` runs pretension, pressure and the prestressed modes and returns a
``StructuralResult`` whose ``.body`` is the ``ModalBody`` the FE crate built;
``.frequency_table()`` is the Table 3 procedure.  All three are the Rust core's objects.
``default_sail(n_modes)`` is the paper's sail ready to simulate.  The model, its open
geometric choices and its validation: docs/structure.md.
"""

from __future__ import annotations

import functools
import operator

from ._core import PAPER_PRESSURE, FilmStress, MassProperties, SquareSail, StructuralResult
from ._messages import show as _show

__all__ = ["SquareSail", "StructuralResult", "MassProperties", "FilmStress", "default_sail", "PAPER_PRESSURE"]


#: More modes than any use of the built-in sail needs (the FE model refuses more than it has).
_MAX_MODES = 10_000


@functools.lru_cache(maxsize=8)
def _default_result(n_modes: int) -> StructuralResult:
    return SquareSail().analyze(PAPER_PRESSURE, n_modes)


@functools.lru_cache(maxsize=4)
def _default_nonlinear(n_modes: int):
    from .loads import PointForce, SolarPressure

    # the paper's loads (Sec. IV): the reference pressure and the 0.01 N follower force at tip 3
    loads = (SolarPressure(PAPER_PRESSURE), PointForce("tip3", (0.0, 0.0, 0.01), follower=True))
    return SquareSail().nonlinear_body(n_modes, loads)


def default_sail(n_modes: int = 3, nonlinear: bool = False):
    """The paper's sail, prestressed, under 9.12e-6 Pa, hub fixed: its ``n_modes`` lowest
    modes as a ``ModalBody`` (computed on first use, about a second; cached).

    With ``nonlinear=True``, the body of the "nonlinear" formulation instead
    (``SquareSail().nonlinear_body``): those of the ``n_modes`` lowest modes of the flat
    pretensioned sail that the paper's loads excite (mode 1 and the tilt about y for
    ``n_modes`` 2 or 3) plus the static corrections of those loads (the reference pressure,
    the 0.01 N follower force at tip 3, and the translational and rotational inertia relief
    they drive), with the restoring force and displacement expansion fitted to the FE's
    nonlinear statics over 2.5 times those loads, alone and together (6 coordinates for
    ``n_modes=3``; about 25 CPU s; cached)."""
    if not isinstance(nonlinear, bool):
        raise TypeError(f"invalid nonlinear: expected True or False, got {type(nonlinear).__name__} {_show(nonlinear)}")
    try:
        if isinstance(n_modes, bool):  # True is an int to Python, not a number of modes
            raise TypeError
        n = operator.index(n_modes)
    except TypeError:
        raise TypeError(f"invalid n_modes: expected an integer >= 1, got {type(n_modes).__name__} {_show(n_modes)}") from None
    if n < 1 or n > _MAX_MODES:
        raise ValueError(f"invalid n_modes: expected an integer from 1 to {_MAX_MODES}, got {_show(n)}")
    if nonlinear:
        return _default_nonlinear(n)
    return _default_result(n).body
