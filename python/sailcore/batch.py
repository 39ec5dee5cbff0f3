"""Many independent runs (parameter sweeps, Monte Carlo) in parallel in Rust.

``run_batch`` hands every run to ``sailcore._core.run_batch``, which runs them on scoped
threads over one shared, immutable model with the GIL released for the whole batch; each
run is exactly what ``Simulator.run`` would return for the same state (bit for bit, and
whatever the number of threads).
"""

from __future__ import annotations

from typing import Iterable, Mapping, Sequence

import numpy as np

from . import _core
from .body import ModalBody
from .simulator import Result, Simulator

__all__ = ["run_batch"]


def _state_vectors(sim: Simulator, initial_states) -> tuple[np.ndarray, np.ndarray]:
    """(t0 (B,), y0 (B, 13 + 2n)) from an array of state vectors or a sequence of dicts."""
    dim = 13 + 2 * sim.n_modes
    if isinstance(initial_states, np.ndarray) or (
        isinstance(initial_states, Sequence) and len(initial_states) > 0 and not isinstance(initial_states[0], Mapping)
    ):
        y0 = np.asarray(initial_states, dtype=float)
        if y0.ndim != 2 or y0.shape[1] != dim:
            raise ValueError(f"invalid initial_states: expected shape (B, {dim}) state vectors or a list of state dicts, got shape {y0.shape}")
        return np.full(len(y0), float(sim.state["t"])), np.ascontiguousarray(y0)
    # Dicts of Simulator.set_state fields, each on top of the simulator's current state.
    t0, rows = [], []
    saved_t, saved_y = sim._core.get_state()
    try:
        for i, st in enumerate(initial_states):
            if not isinstance(st, Mapping):
                raise TypeError(f"invalid initial_states[{i}]: expected a dict of state fields, got {type(st).__name__}")
            sim._core.set_state(saved_t, saved_y.tolist())
            try:
                sim.set_state(**st)
            except (TypeError, ValueError) as e:
                raise type(e)(f"initial_states[{i}]: {e}") from None
            t, y = sim._core.get_state()
            t0.append(t)
            rows.append(y)
    finally:
        sim._core.set_state(saved_t, saved_y.tolist())
    return np.asarray(t0, dtype=float), np.asarray(rows, dtype=float).reshape(len(rows), dim)


def _controls(sim: Simulator, controls, n_runs: int):
    if controls is None:
        return None
    controls = list(controls)
    if len(controls) != n_runs:
        raise ValueError(f"invalid controls: expected {n_runs} entries (one per run), got {len(controls)}")
    out = []
    for i, c in enumerate(controls):
        if not isinstance(c, Mapping) or set(c) - {"force", "torque", "modal_force"}:
            raise ValueError(f"invalid controls[{i}]: expected a dict with keys force, torque, modal_force, got {c!r}")
        vec = lambda key, size: np.asarray(c.get(key, np.zeros(size)), dtype=float).ravel().tolist()  # noqa: E731
        out.append((vec("force", 3), vec("torque", 3), vec("modal_force", sim.n_modes)))
    return out


def run_batch(
    simulator_or_body: Simulator | ModalBody,
    initial_states,
    t_end,
    *,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    t_eval=None,
    max_step: float | None = None,
    first_step: float | None = None,
    max_steps: int | None = None,
    method: str = "RK45",
    controls: Iterable[Mapping] | None = None,
    n_threads: int | None = None,
    **simulator_options,
) -> list[Result]:
    """Run B independent simulations of one model in parallel; returns B ``Result``\\ s.

    simulator_or_body : a ``Simulator`` (its model, loads and held controls are used; its
        state is not changed) or a ``ModalBody`` (then ``simulator_options`` — formulation,
        loads, stiffness_table — build the simulator).  Prescribed motions are Python
        callbacks and are rejected: run those with ``Simulator.run`` in a loop.
    initial_states : (B, 13 + 2n) state vectors (layout of Eq. 52: position, quaternion, q,
        velocity, omega, qdot), starting at the simulator's time; or B dicts of
        ``Simulator.set_state`` fields (``t`` included), each applied on top of the
        simulator's current state.
    t_end : end time of every run, a float or (B,).
    rtol, atol, t_eval, max_step, first_step, max_steps, method : as ``Simulator.run``
        (shared by all runs).
    controls : None (the simulator's held inputs) or B dicts with ``force``, ``torque``
        (3,) and ``modal_force`` (n,), held during each run.
    n_threads : worker threads; None: all cores.

    A rejected input raises ``ValueError`` (``.index`` names the run when one run's input
    is bad).  A numerical failure raises the first failing run's ``IntegrationError`` after
    all runs finished, with ``.index``, ``.t``, ``.result`` (that run's samples) and
    ``.results`` (all B results).
    """
    if isinstance(simulator_or_body, Simulator):
        if simulator_options:
            raise TypeError(f"invalid argument {sorted(simulator_options)[0]!r}: simulator options need a ModalBody, not a Simulator")
        sim = simulator_or_body
    elif isinstance(simulator_or_body, ModalBody):
        sim = Simulator(simulator_or_body, **simulator_options)
    else:
        raise TypeError(f"invalid simulator_or_body: expected a sailcore.Simulator or ModalBody, got {type(simulator_or_body).__name__}")
    if n_threads is not None and (int(n_threads) != n_threads or n_threads < 1):
        raise ValueError(f"invalid n_threads: expected an integer >= 1 or None, got {n_threads!r}")
    t0, y0 = _state_vectors(sim, initial_states)
    n_runs = len(t0)
    t_end = np.broadcast_to(np.asarray(t_end, dtype=float), (n_runs,)) if np.ndim(t_end) == 0 else np.asarray(t_end, dtype=float)
    if t_end.shape != (n_runs,):
        raise ValueError(f"invalid t_end: expected a float or {n_runs} values (one per run), got shape {t_end.shape}")
    te = None if t_eval is None else np.asarray(t_eval, dtype=float).ravel().tolist()
    raw = _core.run_batch(
        sim._core, t0.tolist(), y0, t_end.tolist(), float(rtol), float(atol), te, max_step, first_step, max_steps,
        _controls(sim, controls, n_runs), 0 if n_threads is None else int(n_threads), method,
    )
    names = sim._core.probe_names
    results = [Result(r, sim.n_modes, names, sim.formulation) for r, _ in raw]
    for i, (_, err) in enumerate(raw):
        if err is not None:
            err.index, err.result, err.results = i, results[i], results
            raise err
    return results
