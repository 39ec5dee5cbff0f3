"""Scenario files: a maneuver described in TOML, validated field by field, and run.

A scenario names the body, the formulations (and stiffness variants) to overlay, the loads,
the initial state, the integrator settings and the outputs.  Every field is checked; an error
is a :class:`ScenarioError` (a ``ValueError``) whose message starts with the field's dotted
name, e.g. ``integrator.t_end: expected a number > 0 (s), got -5``.  Unknown keys are
rejected.  Units: SI throughout (m, s, kg, N, Pa, rad); ``docs/maneuvers.md`` lists the
fields.

Layout (all tables optional except ``integrator.t_end``)::

    name = "translational"                # label of the scenario
    description = "..."
    [body]        kind = "default_sail" | "npz" | "square_sail" | "boom_cross"
                  n_modes = 3             # default_sail, square_sail, boom_cross
                  path = "sail.npz"       # npz (relative to the scenario file)
                  pressure = 9.12e-6      # square_sail: Pa of the prestressed analysis
                  [body.parameters]       # square_sail / boom_cross keyword arguments
    [model]       formulations = ["foreshortening", "conventional", "nonlinear", "full"]
                  stiffness = ["original", "revised"]
                  [model.full]  dt, safety, mass_scaling (s), rotary_inertia: options of
                                the full FE model ("full": SquareSail.transient)
                  stiffness_table = "paper_table_3_relative" | "paper_table_3" | "fe"
                                    | { loads = [...], frequencies_hz = [[...], ...] }
    [[loads]]     type = "solar_pressure"; pressure = 9.12e-6 (Pa); varying = false
    [[loads]]     type = "point_force"; probe = "tip3"; force = [0, 0, 0.01] (N, body);
                  follower = true; varying = false
    [initial]     position (m, inertial), velocity (m/s, inertial), quaternion (λ0..λ3),
                  omega (rad/s, body), q (m), qdot (m/s)
    [integrator]  t_end (s), rtol, atol, max_step (s), first_step (s), max_steps
    [output]      dt (s), probes = ["tip1", ...], kind = "auto" | "translational" |
                  "rotational", angle_axis = "x" | "y" | "z"

A point force with ``varying = true`` scales by Eqs. 54-55 like the pressure (the tip-plate
force of the long-term maneuver): ``force`` is its value at the initial state.
"""

from __future__ import annotations

import inspect
import itertools
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import io
from ._core import ModalBody, PointForce, SolarPressure, StiffnessTable
from ._messages import show as _show
from .loads import PAPER_PRESSURE
from . import progress as _progress
from .progress import Scaled
from .result import Result, _result, _runset_parts, _variant
from .simulator import Simulator
from .structure import SquareSail, default_sail

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on 3.9/3.10 only
    import tomli as tomllib

__all__ = ["ScenarioError", "Scenario", "Variant", "RunSet", "load_scenario", "parse_scenario", "EXAMPLES_DIR"]

#: The shipped example scenarios (package data; ``examples/`` in the source tree links here).
# The shipped scenarios live in the package (so that `sailcore run rotational` works from a
# wheel); `examples/` at the top of the source tree links here.
EXAMPLES_DIR = Path(__file__).resolve().parent / "scenarios"

_BODY_KINDS = ("default_sail", "npz", "square_sail", "boom_cross")
_FORMULATIONS = ("foreshortening", "conventional", "nonlinear", "full")
#: Options of the full FE model's transient (``[model.full]``), with their units.
_FULL_OPTIONS = {"dt": "s", "safety": "", "mass_scaling": "s", "rotary_inertia": ""}
_STIFFNESS = ("original", "revised")
_TABLES = ("paper_table_3_relative", "paper_table_3", "fe")
_KINDS = ("auto", "translational", "rotational")
_STATE_SIZES = {"position": 3, "velocity": 3, "quaternion": 4, "omega": 3}
_MAX_SAMPLES = 10_000_000


class ScenarioError(ValueError):
    """A scenario field is missing, of the wrong type or out of range; the message names it."""


# -- field readers ----------------------------------------------------------------------------
def _fail(where: str, expected: str, got: Any) -> None:
    raise ScenarioError(f"{where or 'scenario'}: expected {expected}, got {_show(got)}")


def _table(data: dict, where: str, allowed: tuple, required: tuple = ()) -> dict:
    if not isinstance(data, dict):
        _fail(where, "a table", data)
    prefix = f"{where}." if where else ""
    for key in data:
        if key not in allowed:
            name = key if isinstance(key, str) and key.isidentifier() else _show(key)
            raise ScenarioError(f"{prefix}{name}: unknown key (expected one of {', '.join(allowed)})")
    for key in required:
        if key not in data:
            raise ScenarioError(f"{prefix}{key}: missing (required)")
    return data


def _number(value, where: str, unit: str = "", *, positive=False, nonneg=False) -> float:
    x = math.nan
    if not isinstance(value, bool) and isinstance(value, (int, float)):
        try:
            x = float(value)
        except OverflowError:  # an integer beyond any float
            pass
    if not math.isfinite(x):
        _fail(where, f"a finite number{unit and f' ({unit})'}", value)
    if positive and x <= 0:
        _fail(where, f"a number > 0{unit and f' ({unit})'}", value)
    if nonneg and x < 0:
        _fail(where, f"a number >= 0{unit and f' ({unit})'}", value)
    return x


#: The largest count a scenario may ask for (n_modes, n_elements, max_steps).
_MAX_COUNT = {"body.n_modes": 10_000, "body.parameters.n_elements": 100_000}


def _integer(value, where: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        _fail(where, f"an integer >= {minimum}", value)
    maximum = _MAX_COUNT.get(where, 2**53)
    if value > maximum:
        _fail(where, f"an integer from {minimum} to {maximum}", value)
    return int(value)


def _bool(value, where: str) -> bool:
    if not isinstance(value, bool):
        _fail(where, "true or false", value)
    return value


def _string(value, where: str, choices: tuple | None = None) -> str:
    if not isinstance(value, str) or (choices is not None and value not in choices):
        _fail(where, "one of " + ", ".join(repr(c) for c in choices) if choices else "a string", value)
    return value


def _vector(value, where: str, size: int, unit: str = "") -> np.ndarray:
    if not isinstance(value, list) or len(value) != size:
        _fail(where, f"a list of {size} numbers{unit and f' ({unit})'}", value)
    return np.array([_number(v, f"{where}[{i}]", unit) for i, v in enumerate(value)])


def _string_list(value, where: str, choices: tuple | None = None) -> list:
    values = [value] if isinstance(value, str) else value
    if not isinstance(values, list) or not values:
        _fail(where, "a string or a non-empty list of strings", value)
    out = [_string(v, f"{where}[{i}]", choices) for i, v in enumerate(values)]
    if len(set(out)) != len(out):
        _fail(where, "distinct entries", value)
    return out


# -- the scenario -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Variant:
    """One overlaid run: a formulation and a stiffness choice."""

    formulation: str
    stiffness: str

    @property
    def label(self) -> str:
        """For legends and summaries: "foreshortening", "foreshortening, revised"."""
        return self.formulation if self.stiffness == "original" else f"{self.formulation}, revised"

    @property
    def key(self) -> str:
        """For files: "foreshortening", "foreshortening_revised"."""
        return self.formulation if self.stiffness == "original" else f"{self.formulation}_revised"


@dataclass
class Scenario:
    """A validated scenario.  Build the body with :meth:`build_body`, run with :meth:`run`."""

    name: str
    description: str
    body: dict
    variants: list
    stiffness_table: Any
    loads: list
    initial: dict
    integrator: dict
    output: dict
    source: Path | None = None
    damping: Any = None
    full: dict = field(default_factory=dict)
    _tables: dict = field(default_factory=dict, repr=False)

    # -- body --------------------------------------------------------------------------
    def build_body(self) -> ModalBody:
        """The ModalBody the scenario names."""
        spec = self.body
        kind = spec["kind"]
        if kind == "npz":
            try:
                return ModalBody.load(spec["path"])
            except OSError as exc:
                raise ScenarioError(f"body.path: cannot read {str(spec['path'])!r} ({exc.strerror or exc})") from None
            except ValueError as exc:  # InputError: the message names the file and the fault
                raise ScenarioError(f"body.path: {' '.join(str(exc).split())}") from None
        if kind == "boom_cross":
            from . import examples

            try:
                return examples.boom_cross(n_modes=spec["n_modes"], **spec["parameters"])
            except (TypeError, ValueError) as exc:
                raise ScenarioError(f"body.parameters: {' '.join(str(exc).split())}") from None
        if kind == "default_sail":
            return default_sail(n_modes=spec["n_modes"])
        return self._square_sail().analyze(pressure=spec["pressure"], n_modes=spec["n_modes"]).body

    def _square_sail(self):
        try:
            return SquareSail(**self.body["parameters"])
        except (TypeError, ValueError) as exc:
            raise ScenarioError(f"body.parameters: {exc}") from None

    def body_label(self) -> str:
        """What the body is, for summaries: "default_sail", "body sail.npz", ..."""
        kind = self.body["kind"]
        if kind == "npz":
            return f"body {Path(self.body['path']).name}"
        return kind

    # -- loads and variants ------------------------------------------------------------
    def _stiffness_table(self, body: ModalBody) -> StiffnessTable:
        table = self.stiffness_table
        if isinstance(table, StiffnessTable):
            return table
        paper = StiffnessTable.paper_table_3()
        if table == "paper_table_3":
            return paper
        if table == "paper_table_3_relative":
            f = np.asarray(paper.frequencies_hz)
            m = min(body.n_modes, f.shape[1])
            scaled = f[:, :m] / f[-1, :m] * body.frequencies_hz[:m]
            return StiffnessTable(paper.loads, scaled, paper.reference_pressure)
        # "fe": the FE model's own Table 3 procedure (the body's parameters, else the paper's),
        # computed once per scenario
        key = ("fe", min(body.n_modes, 3))
        if key not in self._tables:
            sail = self._square_sail()
            self._tables[key] = sail.frequency_table(list(paper.loads), inertia_relief=True, n_modes=key[1],
                                                     pressure=paper.reference_pressure)
        return self._tables[key]

    def resolve_loads(self, body: ModalBody) -> list:
        """The loads as sailcore objects.  A point force with ``varying`` follows Eqs. 54-55
        (``PointForce(solar=...)``) with the initial pressure as its reference (Eqs. 54-55
        at the initial state, evaluated by the core), so that it is the force given at the
        start."""
        loads = []
        for i, spec in enumerate(self.loads):
            where = f"loads[{i}]"
            if spec["type"] == "solar_pressure":
                loads.append(SolarPressure(spec["pressure"], varying=spec["varying"]))
                continue
            try:
                body.probe_index(spec["probe"])
            except ValueError:
                raise ScenarioError(f"{where}.probe: expected one of {sorted(body.probes)}, got {_show(spec['probe'])}") from None
            if spec["follower"] and body.rotations is None:
                raise ScenarioError(f"{where}.follower: the body has no nodal rotations")
            solar = None
            if spec["varying"]:
                position = self.initial.get("position", np.zeros(3))
                if not np.any(position):
                    raise ScenarioError(f"{where}.varying: needs initial.position away from the sun (|R_O| > 0)")
                p0 = SolarPressure(varying=True).pressure_at(position, self.initial.get("quaternion"))
                if p0 <= 0:
                    raise ScenarioError(f"{where}.varying: needs the sail facing the sun at the start (initial.quaternion)")
                solar = SolarPressure(p0, varying=True)
            loads.append(PointForce(spec["probe"], tuple(spec["force"]), follower=spec["follower"], solar=solar))
        return loads

    def nonlinear_body(self, body: ModalBody, loads) -> ModalBody:
        """The body of the "nonlinear" formulation: ``body`` itself when it carries the
        nonlinear terms, else the fit of the sail the scenario names (default_sail: the
        paper's loads; square_sail: this scenario's loads, ``nonlinear_body(n_modes, loads)``)."""
        if body.is_nonlinear:
            return body
        kind = self.body["kind"]
        if kind == "default_sail":
            return default_sail(n_modes=self.body["n_modes"], nonlinear=True)
        if kind == "square_sail":
            key = ("nonlinear", tuple(map(repr, loads)))
            if key not in self._tables:
                self._tables[key] = self._square_sail().nonlinear_body(self.body["n_modes"], list(loads))
            return self._tables[key]
        raise ScenarioError(f"model.formulations: 'nonlinear' needs body.kind = 'default_sail' or 'square_sail', or an npz "
                            f"body saved from SquareSail.nonlinear_body, not {self.body_label()!r}")

    def simulator(self, body: ModalBody, loads, variant: Variant) -> Simulator:
        """A Simulator of one variant, at the scenario's initial state."""
        if variant.formulation == "nonlinear":
            if variant.stiffness == "revised":
                raise ScenarioError("model.stiffness: 'revised' (a stiffness table) does not apply to the 'nonlinear' "
                                    "formulation, whose restoring force already follows the load")
            body = self.nonlinear_body(body, loads)
        table = self._stiffness_table(body) if variant.stiffness == "revised" else None
        try:
            sim = Simulator(body, formulation=variant.formulation, loads=loads, stiffness_table=table, damping=self.damping)
        except ValueError as exc:
            if self.damping is not None and "damping" in str(exc):
                raise ScenarioError(f"model.damping: {exc}") from None
            raise
        state = dict(self.initial)
        for key in ("q", "qdot"):
            if key in state and len(state[key]) != body.n_modes:
                raise ScenarioError(f"initial.{key}: expected {body.n_modes} values (one per mode), got {len(state[key])}")
        sim.set_state(**state)
        return sim

    @property
    def kind(self) -> str:
        """'translational' or 'rotational' (auto: rotational when a point force acts)."""
        kind = self.output["kind"]
        if kind == "auto":
            return "rotational" if any(l["type"] == "point_force" for l in self.loads) else "translational"
        return kind

    def check_probes(self, body: ModalBody) -> None:
        """``ScenarioError`` (``output.probes[i]``) for an output probe ``body`` lacks."""
        for i, name in enumerate(self.output["probes"]):
            if name not in body.probes:
                raise ScenarioError(f"output.probes[{i}]: expected one of {sorted(body.probes)}, got {_show(name)}")

    def sample_times(self, t_end: float | None = None) -> np.ndarray:
        """The output times (s): every ``output.dt`` from 0, and ``t_end`` (default
        ``integrator.t_end``) last."""
        t_end = self.integrator["t_end"] if t_end is None else t_end
        dt = min(self.output["dt"], t_end)
        if t_end / dt > _MAX_SAMPLES:
            raise ScenarioError(f"output.dt: {dt!r} s over {t_end!r} s makes {t_end / dt:.3g} samples "
                                f"(at most {_MAX_SAMPLES:.0e}): expected a larger dt")
        t = np.arange(0.0, t_end + 0.5 * dt, dt)
        t[-1] = min(t[-1], t_end)
        if t[-1] < t_end:
            t = np.append(t, t_end)
        return t

    def run(self, body: ModalBody | None = None, *, t_end: float | None = None,
            progress: Callable[[float], None] | None = None) -> "RunSet":
        """Run every variant.  ``progress``: one bar for all of them (None: shown when
        interactive; True, False, or a callable f(fraction)), each variant an equal share,
        reported from inside each run, the full FE model's too."""
        with _progress.task(progress, total=100.0, desc=f"running {self.name}", unit="%") as bar:
            return self._run(body, t_end, bar)

    def _run(self, body, t_end, progress) -> "RunSet":
        body = self.build_body() if body is None else body
        self.check_probes(body)
        loads = self.resolve_loads(body)
        t_end = self.integrator["t_end"] if t_end is None else t_end
        t_eval = self.sample_times(t_end)
        opts = {k: v for k, v in self.integrator.items() if k != "t_end"}
        results, cpu = {}, {}
        n = len(self.variants)
        for v, variant in enumerate(self.variants):
            # no bar of the run's own: the caller's progress (if any) gets its share
            part = False if progress is None else Scaled(progress, v / n, (v + 1) / n)
            if variant.formulation == "full":
                t0 = time.process_time()
                results[variant.label] = self.run_full(loads, t_end, t_eval, progress=part)
                cpu[variant.label] = time.process_time() - t0
                continue
            sim = self.simulator(body, loads, variant)
            t0 = time.process_time()
            res = sim.run(t_end, t_eval=t_eval, progress=part, **opts)
            cpu[variant.label] = time.process_time() - t0
            results[variant.label] = res
        return RunSet(self, body, results, cpu, t_end)


    def run_full(self, loads, t_end: float, t_eval: np.ndarray, progress=None) -> Result:
        """The full nonlinear FE model of the sail the body names (``SquareSail.transient``),
        from the pretensioned equilibrium at rest, with the same loads and initial position,
        velocity and spin; ``[model.full]`` sets its step."""
        kind = self.body["kind"]
        if kind not in ("default_sail", "square_sail"):
            raise ScenarioError(f"model.formulations: 'full' needs body.kind = 'default_sail' or 'square_sail', not {kind!r}")
        for key in ("q", "qdot"):
            if key in self.initial:
                raise ScenarioError(f"initial.{key}: not used by the full model (it starts at the pretensioned equilibrium)")
        if "quaternion" in self.initial and not np.allclose(self.initial["quaternion"], [1, 0, 0, 0]):
            raise ScenarioError("initial.quaternion: the full model starts with its body frame along the inertial axes "
                                "(expected [1, 0, 0, 0])")
        state = {k: self.initial[k] for k in ("position", "velocity", "omega") if k in self.initial}
        sail = self._square_sail() if kind == "square_sail" else SquareSail()
        return sail.transient(t_end, loads=loads, t_eval=t_eval, progress=progress, **state, **self.full)


@dataclass
class RunSet:
    """The results of all variants of a scenario: ``results`` label -> Result, ``cpu`` label
    -> CPU seconds of the run.  ``runs["conventional"]`` is one run (by label, file key or
    formulation).  A set read back from a file (:meth:`load`, :func:`sailcore.load`) has
    ``scenario`` and ``body`` None and the scenario's ``name``.

    >>> from sailcore.scenario import parse_scenario
    >>> scenario = parse_scenario({"name": "quick", "body": {"kind": "boom_cross", "n_modes": 2},
    ...                            "model": {"formulations": ["foreshortening", "conventional"]},
    ...                            "loads": [{"type": "solar_pressure"}], "integrator": {"t_end": 10.0}})
    >>> runs = scenario.run(progress=False)
    >>> runs
    RunSet('quick': foreshortening, conventional; 10 s)
    >>> runs["conventional"].formulation, float(runs["conventional"].t[-1])
    ('conventional', 10.0)
    """

    scenario: Scenario | None
    body: ModalBody | None
    results: dict
    cpu: dict
    t_end: float
    name: str = ""
    #: label -> file key (:attr:`Variant.key`); None: from the scenario's variants
    keys: dict | None = None

    def __post_init__(self):
        if not self.name and self.scenario is not None:
            self.name = self.scenario.name

    @classmethod
    def load(cls, path) -> "RunSet":
        """Read a run set written by :meth:`save` (``sailcore run --out FILE.npz``)."""
        return load_runset(path)

    def _keys(self) -> dict:
        if self.keys is not None:
            return dict(self.keys)
        return {v.label: v.key for v in self.scenario.variants}

    @property
    def formulations(self) -> list:
        """The runs' file keys ("foreshortening", "conventional_revised", "full", ...)."""
        return [self._keys()[label] for label in self.results]

    def __getitem__(self, name: str) -> Result:
        """One run by its label, its file key or its formulation (when only one run has it)."""
        keys = self._keys()
        if name in self.results:
            return self.results[name]
        for label, key in keys.items():
            if key == name:
                return self.results[label]
        matches = [label for label in self.results if label.split(",")[0] == name]
        if len(matches) == 1:
            return self.results[matches[0]]
        raise KeyError(f"invalid run: expected one of {list(keys.values())}, got {name!r}")

    def __len__(self) -> int:
        return len(self.results)

    def __repr__(self) -> str:
        return f"RunSet({self.name!r}: {', '.join(self.formulations)}; {self.t_end:g} s)"

    def save(self, path) -> None:
        """Write every variant to one ``.npz`` (keys ``<key>/<array>``, plus ``variants``, the
        keys, ``labels`` and ``units``) or one ``.csv`` (columns ``<key>_<array>_<i> [unit]``
        after a shared ``t [s]``); ``<key>`` is :attr:`Variant.key`, e.g.
        ``foreshortening_revised``; the arrays include the derived ones of
        :func:`sailcore.io.derived_arrays`."""
        path = Path(path)
        keys = self._keys()
        if path.suffix == ".npz":
            arrays = {"variants": np.array([keys[k] for k in self.results], dtype=str),
                      "labels": np.array(list(self.results), dtype=str), "scenario": np.array(self.name)}
            for label, res in self.results.items():
                k = keys[label]
                arrays[f"{k}/cpu_seconds"] = np.array(self.cpu[label])
                for key, value in io.result_arrays(res).items():
                    if key != "units":
                        arrays[f"{k}/{key}"] = value
            io.write_npz(path, dict(arrays, units=io.units_array(arrays)))
        elif path.suffix == ".csv":
            first = next(iter(self.results.values()))
            cols, names = [first.t[:, None]], [f"t [{io.unit_of('t')}]"]
            for label, res in self.results.items():
                arrays = {k: v for k, v in io.result_arrays(res, samples_only=True).items() if k != "t"}
                c, n = io.csv_columns(arrays, len(res.t), prefix=f"{keys[label]}_")
                cols.append(c)
                names += n
            io.write_csv(path, np.hstack(cols), names)
        else:
            raise ScenarioError(f"--out: expected a .npz or .csv file, got {str(path)!r}")

    def peak_deflection(self, probe: str | None = None) -> dict:
        """label -> max |u_z| (m) of ``probe`` (default: the first output probe)."""
        if probe is None:
            probe = (self.scenario.output["probes"] or ["tip1"])[0] if self.scenario is not None else "tip1"
        return {label: float(np.max(np.abs(r.probe(probe)[:, 2]))) for label, r in self.results.items()}


# -- parsing ---------------------------------------------------------------------------------
def load_scenario(path) -> Scenario:
    """Read and validate a scenario file (TOML)."""
    from .io import check_regular_file

    path = Path(path)
    try:
        check_regular_file(path)
        text = path.read_bytes().decode("utf-8")
    except ValueError as exc:  # InputError: a FIFO, a device
        raise ScenarioError(str(exc)) from None
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise ScenarioError(f"{path}: not UTF-8 text") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path.name}: invalid TOML ({exc})") from None
    except RecursionError:
        raise ScenarioError(f"{path.name}: invalid TOML (nested too deeply)") from None
    return parse_scenario(data, base=path.parent, source=path)


def parse_scenario(data: dict, *, base=None, source=None) -> Scenario:
    """Validate a scenario given as a dict (as TOML reads it)."""
    base = Path(".") if base is None else Path(base)
    _table(data, "", ("name", "description", "body", "model", "loads", "initial", "integrator", "output"))
    name = _string(data.get("name", source.stem if source else "scenario"), "name")
    description = _string(data.get("description", ""), "description")
    return Scenario(
        name=name,
        description=description,
        body=_parse_body(data.get("body", {}), base),
        variants=_parse_variants(data.get("model", {})),
        stiffness_table=_parse_table(data.get("model", {})),
        damping=_parse_damping(data.get("model", {})),
        full=_parse_full(data.get("model", {})),
        loads=_parse_loads(data.get("loads", [])),
        initial=_parse_initial(data.get("initial", {})),
        integrator=_parse_integrator(data.get("integrator", {})),
        output=_parse_output(data.get("output", {})),
        source=source,
    )


def _parse_body(d, base: Path) -> dict:
    _table(d, "body", ("kind", "n_modes", "path", "pressure", "parameters"))
    kind = _string(d.get("kind", "default_sail"), "body.kind", _BODY_KINDS)
    out = {"kind": kind, "n_modes": _integer(d.get("n_modes", 3), "body.n_modes", 1), "parameters": {}}
    if kind == "npz":
        if "path" not in d:
            raise ScenarioError("body.path: missing (required for kind = 'npz')")
        p = Path(_string(d["path"], "body.path"))
        out["path"] = p if p.is_absolute() else base / p
        for key in ("n_modes", "pressure", "parameters"):
            if key in d:
                raise ScenarioError(f"body.{key}: not used with kind = 'npz' (the file fixes the body)")
        return out
    if "path" in d:
        raise ScenarioError(f"body.path: only used with kind = 'npz', not {kind!r}")
    if "pressure" in d and kind != "square_sail":
        raise ScenarioError(f"body.pressure: only used with kind = 'square_sail', not {kind!r}")
    out["pressure"] = _number(d.get("pressure", PAPER_PRESSURE), "body.pressure", "Pa", nonneg=True)
    params = d.get("parameters", {})
    if not isinstance(params, dict):
        _fail("body.parameters", "a table", params)
    if params and kind == "default_sail":
        raise ScenarioError("body.parameters: not used with kind = 'default_sail' (use 'square_sail')")
    if kind == "boom_cross":
        from . import examples

        allowed = tuple(k for k in inspect.signature(examples.boom_cross).parameters if k != "n_modes")
        _table(params, "body.parameters", allowed)
        for key, value in params.items():
            if key == "in_plane":
                _bool(value, "body.parameters.in_plane")
            elif key == "n_elements":
                _integer(value, "body.parameters.n_elements", 1)
            else:
                _number(value, f"body.parameters.{key}")
    elif kind == "square_sail":
        _table(params, "body.parameters", tuple(sorted(SquareSail.defaults())))
    out["parameters"] = dict(params)
    return out


def _parse_variants(d) -> list:
    _table(d, "model", ("formulations", "stiffness", "stiffness_table", "damping", "full"))
    forms = _string_list(d.get("formulations", ["foreshortening"]), "model.formulations", _FORMULATIONS)
    stiff = _string_list(d.get("stiffness", ["original"]), "model.stiffness", _STIFFNESS)
    # the full FE model has no modal stiffness to vary: one run
    reduced = [f for f in forms if f != "full"]
    return [Variant(f, s) for f, s in itertools.product(reduced, stiff)] + ([Variant("full", "original")] if "full" in forms else [])


def _parse_full(d) -> dict:
    """``[model.full]``: keyword options of ``SquareSail.transient``."""
    full = d.get("full", {})
    if not isinstance(full, dict):
        _fail("model.full", "a table", full)
    _table(full, "model.full", tuple(_FULL_OPTIONS))
    out = {key: _number(value, f"model.full.{key}", _FULL_OPTIONS[key], positive=True) for key, value in full.items()}
    if "safety" in out and out["safety"] > 1:
        _fail("model.full.safety", "a fraction of the stable step in (0, 1]", full["safety"])
    return out


def _parse_damping(d):
    """``model.damping``: a modal damping ratio for all modes, or a list (one per mode)."""
    if "damping" not in d:
        return None
    z = d["damping"]
    if isinstance(z, list):
        if not z:
            _fail("model.damping", "a ratio >= 0 or a non-empty list of ratios (one per mode)", z)
        return [_number(v, f"model.damping[{i}]", nonneg=True) for i, v in enumerate(z)]
    return _number(z, "model.damping", nonneg=True)


def _parse_table(d):
    table = d.get("stiffness_table", "paper_table_3_relative")
    if isinstance(table, str):
        return _string(table, "model.stiffness_table", _TABLES)
    _table(table, "model.stiffness_table", ("loads", "frequencies_hz", "reference_pressure"), ("loads", "frequencies_hz"))
    loads = table["loads"]
    if not isinstance(loads, list) or len(loads) < 2:
        _fail("model.stiffness_table.loads", "a list of at least 2 load factors", loads)
    loads = [_number(v, f"model.stiffness_table.loads[{i}]", nonneg=True) for i, v in enumerate(loads)]
    if any(b <= a for a, b in zip(loads, loads[1:])):
        _fail("model.stiffness_table.loads", "strictly increasing load factors", loads)
    rows = table["frequencies_hz"]
    if not isinstance(rows, list) or len(rows) != len(loads) or not all(isinstance(r, list) and r for r in rows) \
            or len({len(r) for r in rows}) != 1:
        _fail("model.stiffness_table.frequencies_hz", f"{len(loads)} rows (one per load) of equal length", rows)
    freqs = [[_number(v, f"model.stiffness_table.frequencies_hz[{i}][{j}]", "Hz", positive=True) for j, v in enumerate(r)]
             for i, r in enumerate(rows)]
    ref = _number(table.get("reference_pressure", PAPER_PRESSURE), "model.stiffness_table.reference_pressure", "Pa",
                  positive=True)
    try:
        return StiffnessTable(loads, np.array(freqs), ref)
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"model.stiffness_table: {' '.join(str(exc).split())}") from None


def _parse_loads(items) -> list:
    if not isinstance(items, list):
        _fail("loads", "an array of tables ([[loads]])", items)
    out = []
    for i, d in enumerate(items):
        where = f"loads[{i}]"
        if not isinstance(d, dict):
            _fail(where, "a table", d)
        kind = _string(d.get("type"), f"{where}.type", ("solar_pressure", "point_force"))
        if kind == "solar_pressure":
            _table(d, where, ("type", "pressure", "varying"))
            out.append({"type": kind,
                        "pressure": _number(d.get("pressure", PAPER_PRESSURE), f"{where}.pressure", "Pa", nonneg=True),
                        "varying": _bool(d.get("varying", False), f"{where}.varying")})
        else:
            _table(d, where, ("type", "probe", "force", "follower", "varying"), ("probe", "force"))
            probe = d["probe"]
            if isinstance(probe, bool) or not isinstance(probe, (str, int)):
                _fail(f"{where}.probe", "a probe name or a node index", probe)
            out.append({"type": kind, "probe": probe, "force": _vector(d["force"], f"{where}.force", 3, "N"),
                        "follower": _bool(d.get("follower", False), f"{where}.follower"),
                        "varying": _bool(d.get("varying", False), f"{where}.varying")})
    return out


def _parse_initial(d) -> dict:
    _table(d, "initial", ("position", "velocity", "quaternion", "omega", "q", "qdot"))
    units = {"position": "m", "velocity": "m/s", "quaternion": "", "omega": "rad/s"}
    out = {}
    for key, size in _STATE_SIZES.items():
        if key in d:
            out[key] = _vector(d[key], f"initial.{key}", size, units[key])
    if "quaternion" in out:
        if not np.any(out["quaternion"]):
            _fail("initial.quaternion", "a non-zero quaternion (λ0, λ1, λ2, λ3)", d["quaternion"])
        lam = out["quaternion"] / np.max(np.abs(out["quaternion"]))  # no overflow or underflow in its norm
        out["quaternion"] = lam / np.linalg.norm(lam)
    for key, unit in (("q", "m"), ("qdot", "m/s")):
        if key in d:
            if not isinstance(d[key], list) or not d[key]:
                _fail(f"initial.{key}", f"a list of numbers ({unit}), one per mode", d[key])
            out[key] = np.array([_number(v, f"initial.{key}[{i}]", unit) for i, v in enumerate(d[key])])
    return out


def _parse_integrator(d) -> dict:
    _table(d, "integrator", ("t_end", "rtol", "atol", "max_step", "first_step", "max_steps"), ("t_end",))
    out = {"t_end": _number(d["t_end"], "integrator.t_end", "s", positive=True),
           "rtol": _number(d.get("rtol", 1e-6), "integrator.rtol", positive=True),
           "atol": _number(d.get("atol", 1e-9), "integrator.atol", positive=True)}
    for key in ("max_step", "first_step"):
        if key in d:
            out[key] = _number(d[key], f"integrator.{key}", "s", positive=True)
    if "max_steps" in d:
        out["max_steps"] = _integer(d["max_steps"], "integrator.max_steps", 1)
    return out


def _parse_output(d) -> dict:
    _table(d, "output", ("dt", "probes", "kind", "angle_axis"))
    probes = d.get("probes", ["tip1"])
    if not isinstance(probes, list) or not all(isinstance(p, str) for p in probes):
        _fail("output.probes", "a list of probe names", probes)
    return {"dt": _number(d.get("dt", 1.0), "output.dt", "s", positive=True),
            "probes": list(probes),
            "kind": _string(d.get("kind", "auto"), "output.kind", _KINDS),
            "angle_axis": _string(d.get("angle_axis", "y"), "output.angle_axis", ("x", "y", "z"))}


# -- reading run sets back -------------------------------------------------------------------
def load_runset(path):
    """The :class:`~sailcore.scenario.RunSet` of a ``RunSet.save`` / ``sailcore run --out``
    ``.npz`` (its ``scenario`` and ``body`` are None: the file holds the runs)."""
    path = Path(os.fspath(path))
    if path.suffix != ".npz":
        raise ValueError(f"invalid path: only .npz run sets can be read back, got {str(path)!r}")
    f = io._read_npz(path, "run set")
    if "variants" not in f:
        hint = " (a single Result: read it with Result.load or sailcore.load)" if "t" in f else ""
        raise io._input_error(path, f"not a run set file: missing array 'variants'{hint}")
    return _runset(path, f)


def _runset(path, f: dict):
    names, labels, scenario = _runset_parts(path, f)
    results, cpu = {}, {}
    for key, label in zip(names, labels):
        part = _variant(f, key)
        results[label] = _result(path, part)
        c = part.get("cpu_seconds")
        cpu[label] = float(c) if c is not None and c.shape == () and c.dtype.kind == "f" else float("nan")
    t_end = max((float(r.t[-1]) for r in results.values() if len(r.t)), default=0.0)
    return RunSet(None, None, results, cpu, t_end, name=scenario, keys=dict(zip(labels, names)))
