"""Sweeps: many variants of a maneuver (grids, Monte Carlo) run in one go, gathered in one table.

A variant is a :class:`Case`: the body (a ``ModalBody``, or a :class:`SailStructure`, the
structural model ``SquareSail(**parameters)`` analysed under a pressure, for prestress
sweeps), the formulation, the loads, the stiffness table, the damping, the initial state, the
held inputs and the end time.  :func:`grid` and :func:`monte_carlo` make lists of cases from a
base case by named axes (``pressure``, ``damping``, ``initial.omega``, ``body.tip_cable_stress``,
...); :func:`from_scenario` makes the base cases of a TOML scenario (one per scenario variant,
formulation x stiffness).  :func:`sweep` runs them and returns a :class:`SweepResult`: a numpy
record array ``table`` (one row per case: the axis values, run counts and summary outputs) and
each run's ``Result``.

Locally, the runs go to the Rust batch runner (``sailcore.run_batch``) in one call, every case
on its own model (cases that share body, formulation, stiffness table and damping share one
model and its integral constants; their loads are per run).  With ``executor`` (any
``concurrent.futures.Executor``, e.g. ``dask.distributed.Client.get_executor()``), chunks of
cases are shipped to it (cases pickle: bodies by their arrays, structures by their
parameters; a worker builds each structure's body once) and each chunk is one local batch on
the worker.  Either way every run is the same pure function of its case, so the results are
bit-for-bit the same (tested on a real local Dask cluster).

Modes are computed once, under one pressure.  A case whose solar pressure differs from it,
with no stiffness table, keeps the stiffness of that pressure: :func:`sweep` warns
(:class:`FixedModesWarning`) and points to ``stiffness_table="fe"``, the load-dependent
stiffness of ``SquareSail(...).frequency_table()`` (Sec. IV.C, Table 3).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import warnings
from concurrent.futures import Executor, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from . import _core, batch
from . import progress as _progress
from ._core import InputError, ModalBody, Model, PointForce, SolarPressure, StiffnessTable
from .loads import PAPER_PRESSURE
from .result import Result
from .simulator import _model_warnings, _run_options, _table
from .structure import SquareSail, default_sail

__all__ = ["Case", "SailStructure", "SweepResult", "FixedModesWarning", "grid", "monte_carlo", "from_scenario", "sweep"]


class FixedModesWarning(UserWarning):
    """A sweep runs a pressure other than the one its modes were computed under, with
    constant modal stiffness."""


# -- what a case is made of ------------------------------------------------------------------
def _frozen_items(mapping) -> tuple:
    """A mapping as sorted (key, value) pairs, values made hashable (lists -> tuples)."""
    if isinstance(mapping, tuple):
        return mapping
    items = []
    for key, value in dict(mapping).items():
        if isinstance(value, np.ndarray):
            value = tuple(value.tolist())
        elif isinstance(value, list):
            value = tuple(value)
        items.append((str(key), value))
    return tuple(sorted(items))


@dataclass(frozen=True)
class SailStructure:
    """The sail's body as the structural model builds it:
    ``SquareSail(**parameters).analyze(pressure, n_modes).body`` (prestressed under
    ``pressure``, Pa, hub-fixed modes).  Built once per process and kept (so a worker of an
    executor analyses each structure once); ``SailStructure()`` is ``default_sail()``.
    ``parameters`` are ``SquareSail`` keywords (``SquareSail.defaults()``), e.g.
    ``tip_cable_stress`` and ``hub_cable_stress`` for the prestress."""

    parameters: Any = ()
    pressure: float = PAPER_PRESSURE
    n_modes: int = 3

    def __post_init__(self):
        object.__setattr__(self, "parameters", _frozen_items(self.parameters))
        unknown = sorted(set(dict(self.parameters)) - set(SquareSail.defaults()))
        if unknown:
            raise InputError(f"invalid SailStructure.parameters: expected SquareSail keywords, got {unknown[0]!r}")

    def with_parameter(self, name: str, value) -> "SailStructure":
        """This structure with ``SquareSail`` keyword ``name`` set to ``value``."""
        params = dict(self.parameters)
        params[name] = value
        return dataclasses.replace(self, parameters=params)

    def sail(self) -> SquareSail:
        """The structural model."""
        return SquareSail(**dict(self.parameters))

    def body(self) -> ModalBody:
        """The prestressed modes as a ModalBody (computed once per process)."""
        return _structure_body(self)

    def frequency_table(self, load_factors: Sequence[float]) -> StiffnessTable:
        """The load-dependent stiffness: the structure's first ``min(n_modes, 3)``
        frequencies at ``load_factors`` x ``pressure`` with pseudo inertia relief (the
        Table 3 procedure, ``SquareSail.frequency_table``); computed once per process."""
        return _structure_table(self, tuple(float(f) for f in load_factors))


@functools.lru_cache(maxsize=64)
def _structure_body(s: SailStructure) -> ModalBody:
    if not s.parameters and s.pressure == PAPER_PRESSURE:
        return default_sail(s.n_modes)  # the same cached body as everywhere else
    return s.sail().analyze(s.pressure, s.n_modes, progress=False).body  # the sweep's bar counts it


@functools.lru_cache(maxsize=64)
def _structure_table(s: SailStructure, load_factors: tuple) -> StiffnessTable:
    return s.sail().frequency_table(list(load_factors), inertia_relief=True, n_modes=min(s.n_modes, 3), pressure=s.pressure,
                                     progress=False)


@dataclass(frozen=True)
class Case:
    """One run of a sweep.

    Parameters
    ----------
    body : a ``ModalBody`` or a :class:`SailStructure` (default: the paper's sail).
    t_end : end time, s.
    formulation : "foreshortening" or "conventional".
    loads : ``SolarPressure`` / ``PointForce`` instances.
    stiffness_table : None (constant stiffness), a ``StiffnessTable`` (or its
        ``(loads, frequencies_hz[, reference_pressure])``), or "fe": the structure's own
        ``frequency_table`` over the sweep's pressures (a :class:`SailStructure` body only).
    damping : modal damping ratio, one or one per mode (None: undamped).
    initial : ``Simulator.set_state`` fields (the rest: at rest, identity, undeformed).
    controls : held inputs ``force``, ``torque`` (3,), ``modal_force`` (n,).
    modes_pressure : the pressure (Pa) the body's modes were computed under, for the
        fixed-modes warning; None: a structure's ``pressure``, unknown for a ModalBody.
    label : a name for the table (e.g. the scenario variant).
    values : the axis values that made this case (filled by :func:`grid`, :func:`monte_carlo`).
    """

    body: Any = field(default_factory=SailStructure)
    t_end: float = 100.0
    formulation: str = "foreshortening"
    loads: tuple = ()
    stiffness_table: Any = None
    damping: Any = None
    initial: Any = ()
    controls: Any = ()
    modes_pressure: float | None = None
    label: str = ""
    values: tuple = ()

    def __post_init__(self):
        if not isinstance(self.body, (ModalBody, SailStructure)):
            raise TypeError(f"invalid Case.body: expected a ModalBody or SailStructure, got {type(self.body).__name__}")
        for i, load in enumerate(self.loads):
            if not isinstance(load, (SolarPressure, PointForce)):
                raise TypeError(f"invalid Case.loads[{i}]: expected SolarPressure or PointForce, got {type(load).__name__}")
        object.__setattr__(self, "loads", tuple(self.loads))
        # A number, not a str or bool that float() would coerce ('5' -> 5.0, True -> 1.0).
        if isinstance(self.t_end, (bool, str, bytes)) or not isinstance(self.t_end, (int, float, np.integer, np.floating)):
            raise TypeError(f"invalid Case.t_end: expected a number (s), got {type(self.t_end).__name__} {self.t_end!r}")
        object.__setattr__(self, "initial", _frozen_items(self.initial))
        object.__setattr__(self, "controls", _frozen_items(self.controls))
        table = self.stiffness_table
        if table == "fe":
            if not isinstance(self.body, SailStructure):
                raise InputError("invalid Case.stiffness_table: 'fe' needs a SailStructure body (the structure computes the table)")
        elif table is not None:
            object.__setattr__(self, "stiffness_table", _table(table))
        if isinstance(self.damping, (list, np.ndarray)):
            object.__setattr__(self, "damping", tuple(np.asarray(self.damping, dtype=float).tolist()))

    @property
    def reference_pressure(self) -> float | None:
        """The pressure the modes were computed under (Pa), if known."""
        if self.modes_pressure is not None:
            return self.modes_pressure
        return self.body.pressure if isinstance(self.body, SailStructure) else None

    def pressures(self) -> list:
        """The levels of the constant solar pressure loads, Pa."""
        return [p.pressure for p in self.loads if isinstance(p, SolarPressure) and not p.varying]

    def with_pressure(self, pressure: float) -> "Case":
        """This case with every constant ``SolarPressure`` at ``pressure`` (Pa), or one
        added if it has none."""
        return dataclasses.replace(self, loads=_with_pressure(self.loads, float(pressure)))


def _with_pressure(loads: tuple, pressure: float) -> tuple:
    if any(isinstance(p, SolarPressure) and p.varying for p in loads):
        raise InputError("invalid pressure axis: the case has a varying SolarPressure (Eq. 54); set its loads instead")
    out = tuple(SolarPressure(pressure) if isinstance(l, SolarPressure) else l for l in loads)
    if not any(isinstance(l, SolarPressure) for l in loads):
        out = (SolarPressure(pressure),) + out
    return out


# -- making cases --------------------------------------------------------------------------------
#: Axis names that are fields of Case, set as they are.
_FIELDS = ("body", "t_end", "formulation", "loads", "stiffness_table", "damping", "modes_pressure", "label")


def _apply(case: Case, name: str, value) -> Case:
    """``case`` with axis ``name`` at ``value``."""
    if name == "pressure":
        return case.with_pressure(value)
    if name in _FIELDS:
        return dataclasses.replace(case, **{name: value})
    head, _, key = name.partition(".")
    if head in ("initial", "controls") and key:
        d = dict(getattr(case, head))
        d[key] = value
        return dataclasses.replace(case, **{head: d})
    if head == "body" and key:
        if not isinstance(case.body, SailStructure):
            raise InputError(f"invalid axis {name!r}: needs a SailStructure body, got a {type(case.body).__name__}")
        if key in ("pressure", "n_modes"):
            return dataclasses.replace(case, body=dataclasses.replace(case.body, **{key: value}))
        return dataclasses.replace(case, body=case.body.with_parameter(key, value))
    raise InputError(f"invalid axis {name!r}: expected pressure, one of {', '.join(_FIELDS)}, "
                     "initial.<state field>, controls.<force|torque|modal_force> or body.<SquareSail keyword>")


def _record(case: Case, name: str, value) -> Case:
    return dataclasses.replace(_apply(case, name, value), values=case.values + ((name, value),))


def _bases(base) -> list:
    bases = [base] if isinstance(base, Case) else list(base)
    if not bases or not all(isinstance(b, Case) for b in bases):
        raise TypeError("invalid base: expected a Case or a non-empty sequence of Cases")
    return bases


def grid(base, axes: Mapping[str, Sequence] | None = None, **more_axes) -> list:
    """Every combination of the axis values applied to ``base`` (a Case, or a list of
    Cases, e.g. :func:`from_scenario`'s: then the product with them), the last axis
    fastest.  Axes: ``pressure`` (Pa, the constant solar pressure), the Case fields
    (``damping``, ``t_end``, ``formulation``, ``loads``, ``stiffness_table``, ...),
    ``initial.<field>`` (``omega``, ``q``, ...), ``controls.<field>``, and, for a
    SailStructure body, ``body.<SquareSail keyword>`` (prestress: ``tip_cable_stress``...),
    ``body.pressure``, ``body.n_modes``.  Dotted names go in ``axes``, plain ones also as
    keywords: ``grid(base, {"initial.omega": [...]}, pressure=[...])``."""
    axes = {**dict(axes or {}), **more_axes}
    for name, values in axes.items():
        if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
            raise TypeError(f"invalid axis {name!r}: expected a sequence of values, got {type(values).__name__}")
    names = list(axes)
    value_lists = [list(v) for v in axes.values()]
    out = []
    # One loads tuple per (loads, pressure), so that the cases of one pressure share a model;
    # the old loads are kept with it (their id stays theirs).
    shared: dict = {}
    for b in _bases(base):
        for combo in _product(value_lists):
            case = b
            for name, value in zip(names, combo):
                if name == "pressure":
                    key = (id(case.loads), float(value))
                    if key not in shared:
                        shared[key] = (case.loads, case.with_pressure(value).loads)
                    case = dataclasses.replace(case, loads=shared[key][1], values=case.values + ((name, value),))
                else:
                    case = _record(case, name, value)
            out.append(case)
    return out


def _product(lists):
    if not lists:
        yield ()
        return
    for head in lists[0]:
        for rest in _product(lists[1:]):
            yield (head,) + rest


def monte_carlo(base, n: int, samplers: Mapping[str, Callable] | None = None, *, seed=None, **more_samplers) -> list:
    """``n`` cases per base case, each axis drawn by its sampler, a callable ``rng -> value``
    (``rng`` is one ``numpy.random.Generator`` seeded by ``seed``, drawn in axis order, so a
    seed gives the same cases everywhere): ``monte_carlo(base, 100, pressure=lambda r:
    r.normal(9.12e-6, 5e-7), seed=1)``.  Axis names as :func:`grid`."""
    samplers = {**dict(samplers or {}), **more_samplers}
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InputError(f"invalid n: expected an integer >= 1, got {n!r}")
    for name, f in samplers.items():
        if not callable(f):
            raise TypeError(f"invalid sampler {name!r}: expected a callable rng -> value, got {type(f).__name__}")
    rng = np.random.default_rng(seed)
    out = []
    for b in _bases(base):
        for _ in range(n):
            case = b
            for name, f in samplers.items():
                case = _record(case, name, f(rng))
            out.append(case)
    return out


def from_scenario(scenario) -> tuple:
    """The base cases of a scenario (``sailcore.scenario.load_scenario``), one per scenario
    variant (formulation x stiffness, labelled as the scenario labels them), and the
    integrator options to pass to :func:`sweep` (``rtol``, ``atol``, ..., ``t_eval`` from
    ``output.dt``): ``cases, options = from_scenario(s); sweep(grid(cases, pressure=[...]),
    **options)``.  A ``default_sail`` or ``square_sail`` body becomes a
    :class:`SailStructure` (so ``body.<keyword>`` axes work); "revised" stiffness takes the
    scenario's table."""
    kind = scenario.body["kind"]
    body = scenario.build_body()
    if kind in ("default_sail", "square_sail"):
        spec = SailStructure(scenario.body["parameters"], scenario.body.get("pressure", PAPER_PRESSURE),
                             scenario.body["n_modes"])
    else:
        spec = body
    scenario.check_probes(body)
    loads = tuple(scenario.resolve_loads(body))
    initial = {k: np.asarray(v).tolist() for k, v in scenario.initial.items()}
    cases = []
    for variant in scenario.variants:
        table = scenario._stiffness_table(body) if variant.stiffness == "revised" else None
        cases.append(Case(body=spec, t_end=scenario.integrator["t_end"], formulation=variant.formulation, loads=loads,
                          stiffness_table=table, damping=scenario.damping, initial=initial, label=variant.label))
    options = {k: v for k, v in scenario.integrator.items() if k != "t_end"}
    options["t_eval"] = scenario.sample_times()
    return cases, options


# -- running ------------------------------------------------------------------------------------
def _fe_tables(cases: list) -> list:
    """Cases with ``stiffness_table="fe"`` given their structure's table, over load factors
    0 ... max(1, the largest pressure / the structure's) in 6 even steps (as Table 3)."""
    top: dict = {}
    for c in cases:
        if c.stiffness_table == "fe":
            levels = [p / c.body.pressure for p in c.pressures()] if c.body.pressure > 0 else []
            top[c.body] = max([top.get(c.body, 1.0), *levels])
    if not top:
        return cases
    structures = list(top)
    built = _in_parallel(lambda s: s.frequency_table(np.linspace(0.0, top[s], 6)), structures, None)
    tables = dict(zip(structures, built))
    return [dataclasses.replace(c, stiffness_table=tables[c.body]) if c.stiffness_table == "fe" else c for c in cases]


def _check_modes_pressure(cases: list) -> None:
    off = [(i, c.reference_pressure, p) for i, c in enumerate(cases) if c.stiffness_table is None
           and c.reference_pressure is not None
           for p in c.pressures() if not math.isclose(p, c.reference_pressure, rel_tol=1e-9, abs_tol=0.0)]
    if not off:
        return
    refs = sorted({r for _, r, _ in off})
    levels = [p for _, _, p in off]
    warnings.warn(
        f"{len({i for i, _, _ in off})} of {len(cases)} cases run a solar pressure from {min(levels):.4g} to {max(levels):.4g} Pa "
        f"with modes computed under {', '.join(f'{r:.4g}' for r in refs)} Pa and no stiffness table: fixed modes keep the "
        "stiffness of that pressure, so the deflection only scales with the load (in exact proportion for the conventional "
        "formulation under pressure alone) where the prestressed film stiffens under it.  Use stiffness_table='fe' (the load-dependent "
        "stiffness of SquareSail(...).frequency_table(), Sec. IV.C) or an axis body.pressure (modes at each pressure).",
        FixedModesWarning, stacklevel=3)


def _body(case: Case) -> ModalBody:
    return case.body.body() if isinstance(case.body, SailStructure) else case.body


def _in_parallel(f: Callable, items: list, n_threads: int | None, progress: Callable | None = None) -> list:
    """``[f(x) for x in items]`` on threads (the FE analyses release the GIL);
    ``progress(fraction)`` after each item."""
    out = []
    if len(items) <= 1:
        results = map(f, items)
    else:
        pool = ThreadPoolExecutor(max_workers=min(len(items), n_threads or os.cpu_count() or 1))
        results = pool.map(f, items)
    try:
        for x in results:
            out.append(x)
            if progress is not None:
                progress(len(out) / len(items))
    finally:
        if len(items) > 1:
            pool.shutdown()
    return out


def _run_local(cases: Sequence[Case], options: _core.RunOptions, n_threads: int | None, progress: Callable | None = None,
               cancel=None) -> batch.BatchResults:
    """All ``cases`` in one Rust batch: one model per distinct (body, formulation, table,
    damping), built here (the one place a sweep de-duplicates), each case's loads on it when
    they are not that model's own (``run_batch(models=, loads_per_run=)``; the core's batch
    puts them on the model, once per distinct loads object).  ``progress(fraction)``: the FE
    analyses of the structures not yet built count for the first half, the batch for the rest."""
    # The structures' FE analyses first, side by side (each once per process).
    structures = list(dict.fromkeys(c.body for c in cases if isinstance(c.body, SailStructure)))
    split = 0.5 if structures else 0.0
    _in_parallel(SailStructure.body, structures, n_threads,
                 None if progress is None or not split else _progress.Scaled(progress, 0.0, split))
    models: dict = {}
    run_models, run_loads = [], []
    for case in cases:
        body = _body(case)
        key = (id(body), case.formulation, id(case.stiffness_table), case.damping)
        if key not in models:
            damping = None if case.damping is None else list(np.atleast_1d(case.damping))
            models[key] = (Model(body, formulation=case.formulation, loads=case.loads, stiffness_table=case.stiffness_table,
                                 damping=damping), case.loads)
            _model_warnings(models[key][0], stacklevel=4)
        model, loads = models[key]
        run_models.append(model)
        run_loads.append(None if case.loads is loads else case.loads)
    initial = [{k: np.asarray(v, dtype=float) for k, v in c.initial} for c in cases]
    controls = [{k: np.asarray(v, dtype=float) for k, v in c.controls} for c in cases]
    return batch._run(None, initial, np.array([float(c.t_end) for c in cases]), options, n_threads=n_threads,
                      models=run_models, loads_per_run=run_loads if any(l is not None for l in run_loads) else None,
                      controls=controls if any(controls) else None, cancel=cancel,
                      progress=None if progress is None else _progress.Scaled(progress, split, 1.0))


def _cancel(futures: list, token) -> None:
    """Cancel the chunks not started and stop the running ones (``token``)."""
    for f in futures:
        f.cancel()
    if token is not None:
        token.cancel()


def _run_chunk(cases: list, options: _core.RunOptions, n_threads: int, cancel=None) -> list:
    """An executor's task: one local batch; per run its Result and its failure (the
    exception, without the samples it carries: they are the Result).  ``cancel``: a
    ``_core.CancelToken`` shared with the waiting thread (thread executors only)."""
    if cancel is not None and cancel.cancelled:
        raise KeyboardInterrupt("cancelled")
    out = _run_local(cases, options, n_threads, cancel=cancel)
    for e in out.errors:
        if e is not None:
            e.result = e.results = None
    return list(zip(out, out.errors))


@dataclass
class SweepResult:
    """The runs of a sweep: ``cases``, ``results`` (a ``Result`` per case, in order),
    ``errors`` (per case None, or the ``IntegrationError`` that stopped it, with ``.index``
    in the sweep, ``.t`` and ``.result``), ``table`` (a numpy record
    array, a row per case) and ``n_threads`` (threads of the local batch; None with an
    executor) or ``n_tasks`` (chunks given to the executor)."""

    cases: list
    results: list
    errors: list
    table: np.ndarray
    n_threads: int | None = None
    n_tasks: int = 1

    def __len__(self) -> int:
        return len(self.results)

    def __getitem__(self, i) -> Result:
        return self.results[i]

    def to_pandas(self):
        """The table as a ``pandas.DataFrame`` (vector columns split into ``name_0``,
        ``name_1``, ...); needs pandas."""
        import pandas as pd

        cols = {}
        for name in self.table.dtype.names:
            col = self.table[name]
            if col.ndim == 1:
                cols[name] = col
            else:
                for j in range(col.shape[1]):
                    cols[f"{name}_{j}"] = col[:, j]
        return pd.DataFrame(cols)


def _summary(case: Case, res: Result, err, probes: Sequence[str], metrics: Mapping[str, Callable]) -> dict:
    q0, q1 = res.quaternion[0], res.quaternion[-1]
    row = {
        "label": case.label,
        "ok": err is None,
        "t_end": float(res.t[-1]),
        "nfev": res.nfev,
        "nsteps": res.nsteps,
        "displacement": float(np.linalg.norm(res.position[-1] - res.position[0])),
        # angle of the attitude change: |<λ(0), λ(end)>| = cos(θ/2)
        "rotation_angle": float(2.0 * np.arccos(min(1.0, abs(float(np.dot(q0, q1)))))),
        "omega_end": float(np.linalg.norm(res.omega[-1])),
    }
    for p in probes:
        row[f"max_deflection_{p}"] = float(np.max(np.abs(res.probe(p)[:, 2])))
    for name, f in metrics.items():
        row[name] = f(res)
    return row


def _make_table(cases: list, rows: list) -> np.ndarray:
    axis_names: list = []
    for c in cases:
        for name, _ in c.values:
            if name not in axis_names:
                axis_names.append(name)
    columns: dict = {"index": np.arange(len(cases))}
    for name in axis_names:
        vals = [dict(c.values).get(name) for c in cases]
        columns[name] = _column(name, vals)
    for key in rows[0] if rows else ():
        columns[key] = _column(key, [r[key] for r in rows])
    dtype = [(k, v.dtype, v.shape[1:]) for k, v in columns.items()]
    table = np.empty(len(cases), dtype=dtype)
    for k, v in columns.items():
        table[k] = v
    return table.view(np.recarray)


def _column(name: str, values: list) -> np.ndarray:
    """A table column: numbers (NaN where a case has none), vectors, bools or strings;
    anything else (a load list, a table) as its repr."""
    if all(isinstance(v, (bool, np.bool_)) for v in values):
        return np.array(values, dtype=bool)
    if all(isinstance(v, str) for v in values):
        return np.array(values, dtype=str)
    if all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=np.int64)
    try:
        present = [np.asarray(v, dtype=float) for v in values if v is not None]
        shapes = {p.shape for p in present}
        if len(shapes) == 1 and len(next(iter(shapes))) <= 1:
            gap = np.full(next(iter(shapes)), np.nan)
            return np.array([gap if v is None else np.asarray(v, dtype=float) for v in values])
    except (TypeError, ValueError):
        pass
    return np.array([repr(v) for v in values], dtype=str)


def sweep(variants: Iterable[Case], *, executor: Executor | None = None, rtol: float = 1e-6, atol: float = 1e-9, t_eval=None,
          max_step: float | None = None, first_step: float | None = None, max_steps: int | None = None,
          method: str = "RK45", probes: Sequence[str] = ("tip1",), metrics: Mapping[str, Callable] | None = None,
          n_threads: int | None = None, chunk_size: int | None = None, progress=None) -> SweepResult:
    """Run every case of ``variants`` and gather them in one table.

    Parameters
    ----------
    executor : None (one Rust batch here, on ``n_threads`` threads, None: all cores) or any
        ``concurrent.futures.Executor`` (a process pool, ``Client.get_executor()`` of Dask):
        chunks of ``chunk_size`` cases (default: as many as make 32 chunks at most) each
        run as one batch on a worker, on ``n_threads`` threads (default 1: the
        executor's workers are the parallelism).  The results are bit for bit the same.
    rtol, atol, t_eval, max_step, first_step, max_steps, method : as ``Simulator.run``, shared
        by every case (``t_eval`` must lie within every case's run).
    probes : probes whose peak |u_z| (m) goes in the table as ``max_deflection_<probe>``.
    metrics : more columns, name -> callable(Result) -> float (evaluated here, not on the
        workers).
    progress : a bar of the work done (None: shown when interactive and the sweep lasts over
        a second; True, False, or a callable f(fraction); :mod:`sailcore.progress`): the FE
        analyses of the structures (a prestress Monte Carlo) and then the runs' simulated
        time; with an executor, the chunks done.

    Returns
    -------
    SweepResult
        Columns of ``table``: ``index``; the axis values (``pressure``, ``initial.omega``,
        ... ; NaN for cases without that axis); ``label``; ``ok`` (False: a numerical
        failure stopped the run, see ``errors``); ``t_end`` reached, ``nfev``, ``nsteps``;
        ``displacement`` |R_O(end) - R_O(0)| (m); ``rotation_angle`` of the attitude change
        (rad); ``omega_end`` |ω(end)| (rad/s); ``max_deflection_<probe>``; the metrics.

    Notes
    -----
    A case rejected as input raises ``InputError`` (``.index``: the case).  Warns
    :class:`FixedModesWarning` when a pressure differs from the modes' own with no stiffness
    table.
    """
    if n_threads is not None and (isinstance(n_threads, bool) or not isinstance(n_threads, int) or n_threads < 1):
        raise InputError(f"invalid n_threads: expected None (all cores) or an integer >= 1, got {n_threads!r}")
    cases = list(variants)
    if not cases:
        raise InputError("invalid variants: expected at least one Case, got none")
    for i, c in enumerate(cases):
        if not isinstance(c, Case):
            raise TypeError(f"invalid variants[{i}]: expected a sailcore.sweep.Case, got {type(c).__name__}")
    options = _run_options(rtol=rtol, atol=atol, t_eval=t_eval, max_step=max_step, first_step=first_step,
                           max_steps=max_steps, method=method)
    cases = _fe_tables(cases)
    _check_modes_pressure(cases)
    metrics = dict(metrics or {})
    with _progress.task(progress, total=100.0, desc=f"sweep ({len(cases)} cases)", unit="%") as bar:
        results, errors, n_used, n_tasks = _sweep_runs(cases, options, executor, n_threads, chunk_size, bar)
    rows = [_summary(c, r, e, probes, metrics) for c, r, e in zip(cases, results, errors)]
    return SweepResult(cases=cases, results=results, errors=errors, table=_make_table(cases, rows), n_threads=n_used,
                       n_tasks=n_tasks)


def _sweep_runs(cases, options, executor, n_threads, chunk_size, bar):
    """The results, errors, threads used and tasks of :func:`sweep`'s runs."""
    if executor is None:
        out = _run_local(cases, options, n_threads, progress=bar)
        results, errors, n_used, n_tasks = list(out), list(out.errors), out.n_threads, 1
    else:
        if not isinstance(executor, Executor):
            raise TypeError(f"invalid executor: expected a concurrent.futures.Executor, got {type(executor).__name__}")
        size = max(1, math.ceil(len(cases) / 32)) if chunk_size is None else chunk_size
        if isinstance(size, bool) or not isinstance(size, int) or size < 1:
            raise InputError(f"invalid chunk_size: expected an integer >= 1, got {chunk_size!r}")
        chunks = [cases[i:i + size] for i in range(0, len(cases), size)]
        # Worker threads do not see Ctrl-C: on one (or any failure) here, the pending chunks
        # are cancelled and the running ones stopped through this token.
        token = _core.CancelToken() if isinstance(executor, ThreadPoolExecutor) else None
        futures = [executor.submit(_run_chunk, chunk, options, n_threads or 1, token) for chunk in chunks]
        results, errors = [], []
        for k, fut in enumerate(futures):
            try:
                part = fut.result()
            except InputError as e:  # name the case in the whole sweep
                _cancel(futures, token)
                if hasattr(e, "index"):
                    e.index += k * size
                raise
            except BaseException:
                _cancel(futures, token)
                raise
            for r, e in part:
                if e is not None:  # its index in the sweep, its samples
                    e.index, e.result = len(results), r
                results.append(r)
                errors.append(e)
            if bar is not None:
                bar((k + 1) / len(futures))
        n_used, n_tasks = None, len(chunks)
    return results, errors, n_used, n_tasks
