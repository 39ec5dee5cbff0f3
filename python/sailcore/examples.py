"""Example bodies, built by the Rust core (``sailcore_core::examples``): the same builders
the Rust tests and the benches use.

- :func:`boom_cross`: four Euler-Bernoulli cantilever booms (defaults: the paper's booms,
  tip plates, stowage and payload) with hub-fixed beam modes;
- :func:`cantilever_beam`: one uniform cantilever with its FE bending modes;
- :func:`skewed_cross`: a synthetic, deliberately asymmetric four-boom body on which no
  term of the equations vanishes by symmetry (tests and benches).

Each returns a ``ModalBody``; its arrays (``nodes``, ``mass``, ``modes``, ``rotations``,
``omega``, ``area``, ``normals``, ``probes``, ``parents``) are properties of the body.
"""

from __future__ import annotations

import operator

from . import _core

__all__ = ["boom_cross", "cantilever_beam", "skewed_cross"]


#: Larger counts would only exhaust the memory (the core checks the real limits).
_MAX_COUNT = 1_000_000


def _count(value, name: str):
    """A count as an int, or a TypeError/ValueError naming it (the core checks the range;
    this only keeps negative and huge integers from the binding's unsigned conversion and
    the allocator)."""
    try:
        if isinstance(value, bool):
            raise TypeError
        n = operator.index(value)
    except TypeError:
        raise TypeError(f"invalid {name}: expected an integer, got {type(value).__name__}") from None
    if not 0 <= n <= _MAX_COUNT:
        raise ValueError(f"invalid {name}: expected an integer from 0 to {_MAX_COUNT}, "
                         f"got {n if abs(n) < 10**20 else 'a huge integer'}")
    return n


def boom_cross(boom_length: float = 106.0, n_elements: int = 6, EI: float | None = None,
               mass_per_length: float | None = None, tip_mass: float = 0.58,
               hub_mass: float = 54.84, payload_mass: float = 228.0,
               mast_length: float = 2.0, n_modes: int = 3, in_plane: bool = False,
               EI_in_plane: float | None = None, sail_area: float | None = None):
    """Four cantilever booms along +x, +y, -x, -y from a hub, with a mast and payload.

    Defaults: the paper's thin-walled pipe booms (radius 0.229 m, wall 7.5 µm, 1908 kg/m³,
    E = 124 GPa: EI ≈ 3.5e4 N m², μ ≈ 0.0206 kg/m), tip plates, stowage and payload (on a
    rigid mast of ``mast_length`` m).  ``n_elements`` beam elements per boom; ``in_plane``
    adds in-plane bending (``EI_in_plane``, default EI); ``sail_area`` m² of notional
    pressure area on the boom nodes (default 2 boom_length²).  Modes are hub-fixed, as the
    symmetric combinations of the four booms' cantilever modes (umbrella, two rockings,
    saddle), lowest first.  Probes: "hub", "tip1".."tip4", "payload".
    """
    return _core.example_boom_cross(
        boom_length=boom_length, n_elements=_count(n_elements, "n_elements"), ei=EI, mass_per_length=mass_per_length, tip_mass=tip_mass,
        hub_mass=hub_mass, payload_mass=payload_mass, mast_length=mast_length, n_modes=_count(n_modes, "n_modes"), in_plane=in_plane,
        ei_in_plane=EI_in_plane, sail_area=sail_area,
    )


def cantilever_beam(length: float = 10.0, n_elements: int = 20, EI: float = 1.0e4,
                    mass_per_length: float = 1.0, n_modes: int = 3, axis: str = "x",
                    bending: str = "z", tip_mass: float = 0.0, hub_mass: float = 0.0,
                    cross_mass: float = 0.0, cross_half_width: float = 1.0):
    """A uniform cantilever from the hub O along ``axis``, bending along ``bending``, with
    its ``n_modes`` lowest FE bending modes.  ``cross_mass`` > 0 adds two rigid masses at
    ±``cross_half_width`` m on the third axis (a bare beam has no rigid inertia about its
    axis).  Probes: "hub", "root" (node 0), "tip"."""
    return _core.example_cantilever_beam(
        length=length, n_elements=_count(n_elements, "n_elements"), ei=EI, mass_per_length=mass_per_length,
        n_modes=_count(n_modes, "n_modes"), axis=axis,
        bending=bending, tip_mass=tip_mass, hub_mass=hub_mass, cross_mass=cross_mass, cross_half_width=cross_half_width,
    )


def skewed_cross(n_modes: int = 3, per_boom: int = 8, length: float = 30.0):
    """The synthetic skewed four-boom body of the Rust tests and benches."""
    return _core.example_skewed_cross(_count(n_modes, "n_modes"), _count(per_boom, "per_boom"), length)
