"""Rebuilders of the core's frozen objects for pickle (``__reduce__`` of ModalBody, Model and RunOptions):
a pickled body is its constructor arrays, validated again when it is loaded."""

from __future__ import annotations

from . import _core


def body(arrays: dict):
    """A ModalBody from the arrays of its constructor (``nodes``, ``mass``, ``modes``,
    ``omega`` and the optional ones)."""
    a = dict(arrays)
    given = a.pop("given_omega", None)  # the report of a Ritz solve (frequency_shift)
    guessed = a.pop("parents_guessed", None)  # "mesh"/"geometry": the tree was guessed, not given
    b = _core.ModalBody(a.pop("nodes"), a.pop("mass"), a.pop("modes"), a.pop("omega"), **a)
    b = b if given is None else b._with_given_omega(given)
    return b if guessed is None else b._with_parents_guessed(guessed)


def model(body, formulation: str, loads: tuple, stiffness_table, damping=None, quasi_static=None):
    """A Model from its body, formulation, loads, stiffness table, damping ratios and
    quasi-static coordinates."""
    return _core.Model(body, formulation=formulation, loads=loads, stiffness_table=stiffness_table, damping=damping,
                       quasi_static=quasi_static)


def run_options(rtol, atol, t_eval, max_step, first_step, max_steps, method):
    """A RunOptions from its keywords (a sweep ships it to its executor's workers)."""
    return _core.RunOptions(rtol=rtol, atol=atol, t_eval=t_eval, max_step=max_step, first_step=first_step,
                            max_steps=max_steps, method=method)
