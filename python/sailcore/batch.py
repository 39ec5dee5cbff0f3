"""Many independent runs (parameter sweeps, Monte Carlo) in parallel in Rust.

``run_batch`` hands every run to ``sailcore._core.run_batch``, which runs them on scoped
threads over one shared, frozen model with the GIL released for the whole batch; each run
is exactly what ``Simulator.run`` would return for the same state (bit for bit, and
whatever the number of threads).
"""

from __future__ import annotations

from typing import Iterable, Mapping

from . import _core
from ._core import ModalBody
from . import progress as _progress
from .result import Result
from .simulator import Simulator, _run_options

__all__ = ["run_batch", "BatchResults"]


class BatchResults(list):
    """The ``Result`` of every run of a batch, in the order of the runs (a list);
    ``n_threads``, the number of worker threads the batch ran on; ``errors``, per run the
    ``IntegrationError`` that stopped it, or None."""

    n_threads: int
    errors: list

    def __init__(self, results, n_threads: int, errors=None):
        super().__init__(results)
        self.n_threads = n_threads
        self.errors = [None] * len(self) if errors is None else list(errors)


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
    models: Iterable | None = None,
    loads_per_run: Iterable | None = None,
    progress=None,
    **simulator_options,
) -> BatchResults:
    """Run B independent simulations of one model in parallel; returns B ``Result``\\ s.

    Parameters
    ----------
    simulator_or_body : a ``Simulator`` (its model and held controls are used; its state is
        not changed) or a ``ModalBody`` (then ``simulator_options`` — formulation, loads,
        stiffness_table — build the simulator).  Prescribed motions are Python callbacks
        and are rejected: run those with ``Simulator.run`` in a loop.
    initial_states : B dicts of ``Simulator.set_state`` fields (``t`` included), each
        applied on top of the simulator's current state; or a (B, 13 + 2n) array of state
        vectors (blocks as ``Model.state_layout``) at the simulator's time.
    t_end : end time of every run, a float or (B,).
    rtol, atol, t_eval, max_step, first_step, max_steps, method : as ``Simulator.run``
        (shared by all runs).
    controls : None (the simulator's held inputs) or B dicts with ``force``, ``torque``
        (3,) and ``modal_force`` (n,), held during each run.
    n_threads : worker threads; None: all cores.  The returned list's ``n_threads`` says
        how many the batch used (never more than the runs).
    models : None or B entries, each None (the simulator's model) or a ``Model`` of that
        run (its own body, formulation, loads, stiffness table, damping).  A run with a
        model of its own starts from that model's rest state (t = 0, at rest, identity
        attitude, undeformed, no held inputs) with its ``initial_states`` and ``controls``
        entries on top.
    loads_per_run : None or B entries, each None or a sequence of ``SolarPressure`` /
        ``PointForce``: the run's model with these loads instead (its integral constants,
        stiffness table and damping kept, so nothing is recomputed; runs given the same
        sequence object share one model).  The state a run starts from is unchanged.
    progress : a bar of the share of all runs' simulated time done (None: shown when
        interactive and the batch lasts over a second; True, False, or a callable
        f(fraction); :mod:`sailcore.progress`).

    Notes
    -----
    A rejected input raises ``InputError`` (a ``ValueError``; ``.index`` names the run).  A
    numerical failure raises the first failing run's ``IntegrationError`` after all runs
    finished, with ``.index``, ``.t``, ``.result`` (that run's samples) and ``.results``
    (all B results).  Ctrl-C stops every run within about 50 ms; the ``KeyboardInterrupt``
    carries ``.results``, each run's samples up to where it stopped.
    """
    if isinstance(simulator_or_body, Simulator):
        if simulator_options:
            raise TypeError(f"invalid argument {sorted(simulator_options)[0]!r}: simulator options need a ModalBody, not a Simulator")
        sim = simulator_or_body
    elif isinstance(simulator_or_body, ModalBody):
        sim = Simulator(simulator_or_body, **simulator_options)
    else:
        raise TypeError(f"invalid simulator_or_body: expected a sailcore.Simulator or ModalBody, got {type(simulator_or_body).__name__}")
    if n_threads is not None and (isinstance(n_threads, bool) or not isinstance(n_threads, int) or n_threads < 1):
        raise ValueError(f"invalid n_threads: expected an integer >= 1 or None, got {n_threads!r}")
    options = _run_options(rtol=rtol, atol=atol, t_eval=t_eval, max_step=max_step, first_step=first_step,
                           max_steps=max_steps, method=method)
    with _progress.task(progress, total=100.0, desc="run_batch", unit="%") as bar:
        results = _run(sim, initial_states, t_end, options, controls=controls, n_threads=n_threads, models=models,
                       loads_per_run=loads_per_run, progress=bar)
    for err in results.errors:
        if err is not None:
            raise err
    return results


def _run(sim: Simulator | None, initial_states, t_end, options: _core.RunOptions, *, controls, n_threads, models,
         loads_per_run, progress=None, cancel=None) -> BatchResults:
    """``run_batch`` with its ``options`` built, without raising a run's numerical failure: it
    is kept in ``errors`` (with ``.index``, ``.t``, ``.result``, ``.results``).  ``sim``: the
    runs' default model and state, or None when ``models`` names every run's (a sweep).
    ``progress``: None or a callable f(fraction of all runs' simulated time)."""
    models = None if models is None else list(models)

    def formulation(i: int) -> str:
        m = None if models is None or i >= len(models) else models[i]
        return sim.formulation if m is None else getattr(m, "formulation", None) or sim.formulation

    try:
        trajectories = _core.run_batch(
            None if sim is None else sim._core, initial_states, t_end, options,
            controls=None if controls is None else list(controls), n_threads=0 if n_threads is None else n_threads,
            models=models, loads=None if loads_per_run is None else list(loads_per_run), progress=progress, cancel=cancel,
        )
    except KeyboardInterrupt as e:  # Ctrl-C: every run's samples up to where it stopped
        e.results = [Result._from_trajectory(tr, formulation(i)) for i, tr in enumerate(getattr(e, "trajectories", ()))]
        raise
    results = BatchResults([Result._from_trajectory(tr, formulation(i)) for i, tr in enumerate(trajectories)],
                           _core.batch_thread_count(len(trajectories), 0 if n_threads is None else n_threads),
                           [tr.error for tr in trajectories])
    for i, err in enumerate(results.errors):
        if err is not None:
            err.result, err.results = results[i], results
    return results
