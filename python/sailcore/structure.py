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

__all__ = ["SquareSail", "StructuralResult", "MassProperties", "FilmStress", "default_sail", "PAPER_PRESSURE"]


#: More modes than any use of the built-in sail needs (the FE model refuses more than it has).
_MAX_MODES = 10_000


def _show(value) -> str:
    if isinstance(value, int) and abs(value).bit_length() > 64:
        return f"an integer of about {int(abs(value).bit_length() * 0.30103) + 1} digits"
    try:
        text = repr(value)
    except ValueError:
        return type(value).__name__
    return text if len(text) <= 80 else text[:70] + "..."


@functools.lru_cache(maxsize=8)
def _default_result(n_modes: int) -> StructuralResult:
    return SquareSail().analyze(PAPER_PRESSURE, n_modes)


def default_sail(n_modes: int = 3):
    """The paper's sail, prestressed, under 9.12e-6 Pa, hub fixed: its ``n_modes`` lowest
    modes as a ``ModalBody`` (computed on first use, about a second; cached)."""
    try:
        if isinstance(n_modes, bool):  # True is an int to Python, not a number of modes
            raise TypeError
        n = operator.index(n_modes)
    except TypeError:
        raise TypeError(f"invalid n_modes: expected an integer >= 1, got {type(n_modes).__name__} {_show(n_modes)}") from None
    if n < 1 or n > _MAX_MODES:
        raise ValueError(f"invalid n_modes: expected an integer from 1 to {_MAX_MODES}, got {_show(n)}")
    return _default_result(n).body
