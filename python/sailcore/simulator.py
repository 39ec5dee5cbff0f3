"""The Simulator: the reduced model of a ModalBody integrated in Rust.

``Simulator`` is a thin front of two core objects: a frozen ``sailcore._core.Model`` (the
body's integral constants, loads and stiffness law; shareable between simulators) and a
``sailcore._core.Simulator`` (the state, held controls and prescribed motion).  Its runs
return a :class:`~sailcore.result.Result`.
"""

from __future__ import annotations

import functools
import inspect
import operator
import pickle
import warnings
from dataclasses import dataclass, field
from typing import Callable, Iterable

import numpy as np

from . import _core, io
from ._core import InputError, IntegrationError, Model, StiffnessTable
from .result import Result

__all__ = ["Simulator", "Result", "StiffnessTable", "Model", "Checkpoint", "FittedRangeWarning", "GuessedPathTreeWarning"]


class FittedRangeWarning(RuntimeWarning):
    """A run of the "nonlinear" formulation went beyond the modal amplitudes its body's fit
    sampled (``ModalBody.fitted_range``): the polynomial restoring force and expansion are
    extrapolated there."""


class GuessedPathTreeWarning(UserWarning):
    """A "foreshortening" simulator on a body whose path tree was guessed, not given
    (``ModalBody.parents_guessed``): the foreshortening (Eqs. 6, 10-12) integrates along that
    tree, and a wrong guess changes the stretching it predicts (issue 21: a nearest-node tree
    made tip 1's stretching -0.614 m instead of -0.0101 m).  Give ``parents`` to silence it: a
    tree guessed along the mesh's edges warns too (shortest paths need not be load paths)."""


_GUESSES = {
    "mesh": "along the mesh's edges (shortest paths from the hub), since the body was built without parents",
    "geometry": "by geometry alone (each node's nearest node towards the hub), since the body was built without "
                "parents and without connectivity that reaches every node",
}


def _model_warnings(model, stacklevel: int) -> None:
    """What a run of ``model`` warns about before it starts (``stacklevel`` as ``warnings.warn``'s
    from the caller): a fitted nonlinear body under another formulation, which ignores the fit,
    and a foreshortening model on a guessed path tree."""
    if model.body.is_nonlinear and model.formulation != "nonlinear":
        # the fit would silently do nothing: only the basis' modes and Ω are used
        warnings.warn(f"the body carries the nonlinear terms of a fit, which the {model.formulation!r} formulation "
                      f"ignores (it uses the body's modes and frequencies only): pass formulation='nonlinear' to "
                      f"use them", UserWarning, stacklevel=stacklevel + 1)
    _warn_if_tree_guessed(model, stacklevel + 1)


def _warn_if_tree_guessed(model, stacklevel: int) -> None:
    """``GuessedPathTreeWarning`` for a foreshortening ``model`` whose body's tree was guessed."""
    how = model.body.parents_guessed
    if model.formulation == "foreshortening" and how is not None:
        warnings.warn(f"the foreshortening formulation integrates along the path tree of {model.body!r}, which was "
                      f"guessed {_GUESSES.get(how, how)} (parents_guessed={how!r}); pass ModalBody(..., parents=) "
                      f"from the structural model (or sailcore import a file that keeps them) if the guess is not "
                      f"the structure's load paths", GuessedPathTreeWarning, stacklevel=stacklevel + 1)


def _check_fitted_range(q, fitted_range) -> None:
    """Warn (FittedRangeWarning) when any |q_k| of the samples ``q`` (T, n) exceeds the range."""
    if fitted_range is None or len(q) == 0:
        return
    import numpy as np

    reach = np.max(np.abs(q), axis=0)
    over = np.flatnonzero(reach > fitted_range)
    if over.size:
        k = int(over[np.argmax(reach[over] / fitted_range[over])])
        warnings.warn(f"the run left the nonlinear body's fitted range: |q_{k}| reached {reach[k]:.4g} against the "
                      f"{fitted_range[k]:.4g} its fit sampled ({reach[k] / fitted_range[k]:.2f} times; {over.size} of "
                      f"{len(reach)} coordinates beyond); refit with larger loads (SquareSail.nonlinear_body(..., amplitude=))",
                      FittedRangeWarning, stacklevel=3)


@dataclass(frozen=True)
class Checkpoint:
    """Everything a :class:`Simulator` uses to go on, picklable: the frozen ``model`` (body,
    formulation, loads, stiffness table), the time ``t`` (s), the state vector ``state``
    (13 + 2n, exactly, blocks as ``Model.state_layout``), the held inputs ``force``,
    ``torque`` (3,) and ``modal_force`` (n,), the prescribed-motion callables (which
    pickle only if they are module-level functions) and the ``method`` of ``step``.  ``Simulator.restore(checkpoint)`` goes
    on bit for bit."""

    model: Model
    t: float
    state: tuple
    force: tuple
    torque: tuple
    modal_force: tuple
    prescribed: dict = field(default_factory=dict)
    #: The method of ``Simulator.step`` (checkpoints written before it was kept: RK45).
    method: str = "RK45"
    #: Held forces at the probe nodes (``Simulator.set_probe_forces``): (P,) tuples of 3,
    #: in the model's probe order, or () for none.
    probe_forces: tuple = ()

    def save(self, path) -> None:
        """Write the checkpoint to ``path`` (by convention ``.ckpt``; a pickle behind a
        sailcore header, so its prescribed-motion callables must be module-level functions);
        :meth:`load` or :func:`sailcore.load` reads it back (load only files you trust)."""
        save_checkpoint(self, path)

    @classmethod
    def load(cls, path) -> "Checkpoint":
        """Read a checkpoint written by :meth:`save` (a pickle: only files you trust)."""
        return load_checkpoint(path)


def _named(e: TypeError) -> TypeError:
    """The binding's TypeError with the argument it names (pyo3 keeps it in a note:
    "while processing 't_end'") moved into the message: "invalid t_end: must be real
    number, not str"."""
    for note in getattr(e, "__notes__", ()):
        if note.startswith("while processing "):
            return TypeError(f"invalid {note[len('while processing '):].strip(chr(39))}: {e}")
    return e


def _not_bool(name: str, value) -> None:
    """A count given as True/False is a mistake (True would run as 1): TypeError naming it."""
    if isinstance(value, bool):
        raise TypeError(f"invalid {name}: expected an integer, got bool {value!r}")


def _run_options(*, rtol=1e-6, atol=1e-9, t_eval=None, max_step=None, first_step=None, max_steps=None,
                 method="RK45") -> "_core.RunOptions":
    """The run keywords of :meth:`Simulator.run` (and of ``run_batch`` and ``sweep``) as the one
    ``_core.RunOptions`` the binding takes, checked once here; a TypeError names the keyword."""
    _not_bool("max_steps", max_steps)
    try:
        return _core.RunOptions(rtol=rtol, atol=atol, t_eval=t_eval, max_step=max_step, first_step=first_step,
                                max_steps=max_steps, method=method)
    except TypeError as e:
        raise _named(e) from None


class _instance_or_class:
    """A method that also works on the class: ``obj.f(...)`` and ``Cls.f(...)`` (then with
    ``self = None``).  What it returns is a plain function with ``f``'s name, docstring and
    signature (less ``cls`` and ``self``), so that ``help()`` shows them."""

    def __init__(self, f):
        self.f = f
        functools.update_wrapper(self, f)

    def __get__(self, obj, cls):
        f = self.f

        @functools.wraps(f)
        def bound(*args, **kwargs):
            return f(cls, obj, *args, **kwargs)

        sig = inspect.signature(f)
        bound.__signature__ = sig.replace(parameters=list(sig.parameters.values())[2:])
        del bound.__wrapped__  # help() and inspect read the signature above, not f's
        return bound


def _table(stiffness_table):
    if stiffness_table is None or isinstance(stiffness_table, StiffnessTable):
        return stiffness_table
    if isinstance(stiffness_table, (tuple, list)):
        return StiffnessTable(*stiffness_table)
    raise TypeError(f"invalid stiffness_table: expected a StiffnessTable or (loads, frequencies_hz[, reference_pressure]), "
                    f"got {type(stiffness_table).__name__}")


def _explain_singular(e, result: Result, sim) -> None:
    """Say, in the message of a ``SingularMassError``, how far the deformation had gone and
    which loads drove it there (a pressure far above the one the modes were computed under
    deforms the body far beyond the range its modes describe)."""
    import numpy as np

    from .loads import PAPER_PRESSURE

    size = float(np.max(np.linalg.norm(np.asarray(sim.body.nodes), axis=1)))
    moved = max((float(np.max(np.linalg.norm(result.probe(n), axis=1), initial=0.0)) for n in result.probe_names),
                default=0.0)
    named = []
    for i, load in enumerate(sim.loads):
        if isinstance(load, _core.SolarPressure):
            named.append(f"loads[{i}] = SolarPressure({load.pressure:g} Pa, {load.pressure / PAPER_PRESSURE:.3g} × "
                         f"the paper's {PAPER_PRESSURE:g} Pa)")
        else:
            named.append(f"loads[{i}] = {load!r}")
    cause = (f"the load is far beyond the range of the modes ({'; '.join(named)})" if named
             else "the state is far beyond the range of the modes (no loads: the initial q or qdot?)")
    where = (f"; by the last sample the probes had moved {moved:.3g} m ({100 * moved / size:.3g} % of the body's "
             f"size {size:.4g} m)") if size > 0 and len(result.t) else ""
    e.args = (f"{e}: {cause}{where}; the modes describe small deformations, about 5 % of the size at most",)


def _coordinates(field: str, value):
    """None, or a list of coordinate indices (ints >= 0), else InputError naming ``field``."""
    if value is None:
        return None
    items = list(value) if isinstance(value, (list, tuple, range, np.ndarray)) else None
    if items is None or not all(isinstance(k, (int, np.integer)) and not isinstance(k, bool) and k >= 0 for k in items):
        raise InputError(f"invalid {field}: expected a sequence of coordinate indices >= 0, got {value!r}")
    return [int(k) for k in items]


class Simulator:
    """The reduced floating-frame model of ``body`` (Li, Ma & Wang 2011, Eqs. 26-53).

    Parameters
    ----------
    body : a ModalBody, or a ``Model`` to share (then formulation, loads and
        stiffness_table come from it).
    formulation : "foreshortening" (Eqs. 4-12, geometric stiffening), "conventional", or
        "nonlinear" for a body from ``SquareSail.nonlinear_body`` (its fitted polynomial
        restoring force and quadratic displacement field; docs/formulation.md §14; a run
        beyond the body's ``fitted_range`` warns ``FittedRangeWarning``).
    loads : SolarPressure and PointForce instances.
    stiffness_table : StiffnessTable, or (loads, frequencies_hz[, reference_pressure]);
        makes K_f follow the solar pressure by Lagrange interpolation (Sec. IV.C).
    damping : modal viscous damping ratio ζ (of critical), one for all modes or one per mode;
        adds −2 ζ_k Ω_k q̇_k to the modal equations.  None (default): undamped, as the paper.
    quasi_static : indices of coordinates kept quasi-static (nonlinear formulation only):
        no inertia of their own, q_c at every evaluation the root of their rows of the mass
        system (docs/formulation.md §14, "Quasi-static corrections"), e.g. the static
        corrections of a ``nonlinear_body`` (its coordinates: the modes, then the corrections
        in ascending Ritz frequency, named by ``verbose=True``).  None (default): all dynamic.
    prescribed_omega : callable t -> (3,) body-frame angular velocity driving the frame;
        O stays at rest and only q responds.  ``prescribed_omega_dot`` gives its derivative,
        else the core differentiates it (fourth-order central difference).
        ``prescribed_acceleration`` (t -> (3,), inertial, m/s²) moves O as well.
    method : the method of :meth:`step`, "RK45" (default), "DOP853" or "LAWSON45" (the
        elastic oscillators propagated exactly: many modes at a control period that RK45
        would have to resolve with substeps; docs/formulation.md, "The Lawson integrator").
    """

    __slots__ = ("_core", "model", "_prescribed", "_fitted_range", "_warned_steps", "_warned_spin")

    def __init__(
        self,
        body,
        *,
        formulation: str = "foreshortening",
        loads: Iterable = (),
        stiffness_table=None,
        damping=None,
        quasi_static=None,
        prescribed_omega: Callable | None = None,
        prescribed_omega_dot: Callable | None = None,
        prescribed_acceleration: Callable | None = None,
        method: str = "RK45",
    ):
        if isinstance(body, Model):
            if formulation != "foreshortening" or tuple(loads) or stiffness_table is not None or damping is not None or quasi_static is not None:
                raise TypeError("invalid arguments: a Model fixes formulation, loads, stiffness_table, damping and quasi_static; pass a ModalBody to set them")
            model = body
        elif isinstance(body, _core.ModalBody):
            model = Model(body, formulation=formulation, loads=tuple(loads), stiffness_table=_table(stiffness_table), damping=damping,
                          quasi_static=_coordinates("quasi_static", quasi_static))
        else:
            raise TypeError(f"invalid body: expected a sailcore.ModalBody or Model, got {type(body).__name__}")
        self.model = model
        self._fitted_range = model.body.fitted_range if model.formulation == "nonlinear" else None
        _model_warnings(model, stacklevel=2)
        self._prescribed = {k: v for k, v in (("prescribed_omega", prescribed_omega), ("prescribed_omega_dot", prescribed_omega_dot),
                                              ("prescribed_acceleration", prescribed_acceleration)) if v is not None}
        self._core = _core.Simulator(model, prescribed_omega=prescribed_omega, prescribed_omega_dot=prescribed_omega_dot,
                                     prescribed_acceleration=prescribed_acceleration)
        self._warned_steps = self._warned_spin = False
        if not isinstance(method, str):
            raise TypeError(f"invalid method: expected a str, got {type(method).__name__}")
        self._core.step_method = method

    # -- what it is -------------------------------------------------------------------
    @property
    def body(self):
        """The ModalBody."""
        return self.model.body

    @property
    def loads(self) -> tuple:
        """The loads, as given."""
        return self.model.loads

    @property
    def formulation(self) -> str:
        """The formulation: "foreshortening", "conventional" or "nonlinear"."""
        return self.model.formulation

    @property
    def n_modes(self) -> int:
        """The number of modal coordinates n."""
        return self.model.n_modes

    # -- state ------------------------------------------------------------------------
    @property
    def state(self) -> dict:
        """The current state: ``t``, ``position``, ``velocity`` (inertial), ``quaternion``,
        ``omega`` (body), ``q``, ``qdot`` (copies)."""
        return self._core.state

    def set_state(self, **values) -> None:
        """Set any subset of ``t``, ``position``, ``velocity``, ``quaternion``, ``omega``,
        ``q``, ``qdot``; the rest keep their values.  The quaternion is normalised."""
        try:
            self._core.set_state(**values)
        except TypeError as e:
            raise _named(e) from None

    @property
    def controls(self) -> dict:
        """The held inputs: ``force``, ``torque`` (3,) at O, body frame, ``modal_force`` (n,)."""
        return self._core.controls

    def set_controls(self, *, force=None, torque=None, modal_force=None) -> None:
        """Hold a force and a torque at O (body frame, N and N m) and modal forces (n,)."""
        try:
            self._core.set_controls(force=force, torque=torque, modal_force=modal_force)
        except TypeError as e:
            raise _named(e) from None

    # -- integration ------------------------------------------------------------------
    def run(self, t_end: float, *, rtol: float = 1e-6, atol: float = 1e-9, t_eval=None,
            max_step: float | None = None, first_step: float | None = None, max_steps: int | None = None,
            method: str = "RK45", progress=None) -> Result:
        """Integrate adaptively from the current state to exactly ``t_end``; output at
        ``t_eval`` (by dense output: the steps are the same with or without it) or, when
        None, at every step.  ``method``: "RK45" (Dormand-Prince 5(4), the paper's ode45),
        "DOP853" (Dormand-Prince 8(5,3), fewer evaluations at tight tolerances) or "LAWSON45"
        (Dormand-Prince 5(4) on top of the exact flow of the free-free elastic oscillators: its
        steps are not limited by the highest mode when the rigid/geometric coupling is slow,
        docs/formulation.md §"The Lawson integrator").  Leaves the
        simulator at the final state.  On a numerical failure raises ``IntegrationError``
        with ``.t`` (time reached) and ``.result`` (the samples up to it); the simulator
        stays there.  Ctrl-C stops the run within about 50 ms; the ``KeyboardInterrupt``
        carries ``.t`` and ``.result`` likewise.  A run whose probes move more than 5 % of
        the body's size warns once (``RuntimeWarning``): the modes describe small
        deformations.  ``progress``: a bar of the simulated time (None: shown when
        interactive and the run lasts over a second; True, False, or a callable
        f(fraction); :mod:`sailcore.progress`).  The Result records the held inputs
        (``force``, ``torque``, ``modal_force``) and how the run ended (``status``,
        ``message``)."""
        from . import progress as _progress

        options = _run_options(rtol=rtol, atol=atol, t_eval=t_eval, max_step=max_step, first_step=first_step,
                               max_steps=max_steps, method=method)
        t0 = self._core.t
        held = self._core.controls
        try:
            span = float(t_end) - self._core.t
        except (TypeError, ValueError):
            span = None
        bar = _progress.bar(progress, total=span if span and span > 0 else None,
                            desc=f"Simulator.run ({self.formulation})", unit="s")
        try:
            tr = self._core.run(t_end, options, progress=bar)
        except (IntegrationError, KeyboardInterrupt, SystemExit) as e:  # the samples reached come along
            if bar is not None:
                bar.close(False)
            tr = getattr(e, "trajectory", None)
            if tr is not None:
                e.result = Result._from_trajectory(tr, self.formulation, error=e, controls=held)
                if isinstance(e, _core.SingularMassError):
                    _explain_singular(e, e.result, self)
            raise
        except TypeError as e:
            if bar is not None:
                bar.close(False)
            raise _named(e) from None
        except BaseException:
            if bar is not None:
                bar.close(False)
            raise
        if bar is not None:
            bar.close(True)
        result = Result._from_trajectory(tr, self.formulation, controls=held)
        _check_fitted_range(result.q, self._fitted_range)
        if method.upper() != "LAWSON45" and not self._warned_steps:
            self._warn_if_unresolved(result, float(t_end) - t0, rtol, atol)
        if not self._warned_spin:
            self._warn_if_spin_near_a_mode(result)
        return result

    #: Spin rates above this fraction of the lowest modal frequency warn: the centrifugal
    #: load (Ω² of the modal stiffness Ω_1²) is then beyond what linear modes about the
    #: non-spinning state describe.
    SPIN_WARNING_RATIO = 0.5

    def _warn_if_spin_near_a_mode(self, result: Result) -> None:
        """``RuntimeWarning`` (once per simulator) when |ω| reached ``SPIN_WARNING_RATIO`` of
        the lowest modal frequency: at 0.05 rad/s on the coarse sail (86 % of Ω_1) the full
        FE model's tip moved 0.449 m, the foreshortening model 0.050 m and the conventional
        0.087 m, with only the conventional run warning (large deformation)."""
        omega = self.model.body.omega
        if not len(omega) or not len(result.t):
            return
        w1 = float(np.min(omega))
        spin = float(np.max(np.linalg.norm(result.omega, axis=1)))
        if w1 > 0.0 and spin > self.SPIN_WARNING_RATIO * w1:
            self._warned_spin = True
            warnings.warn(
                f"the body spins at up to {spin:.3g} rad/s, {100 * spin / w1:.0f} % of the lowest modal frequency "
                f"({w1:.3g} rad/s): the centrifugal stiffening and softening are beyond the range of modes about the "
                f"non-spinning state, and the {self.formulation} model's deflections may be far off (compare "
                f"SquareSail.transient)", RuntimeWarning, stacklevel=3)

    def _warn_if_unresolved(self, result: Result, span: float, rtol, atol) -> None:
        """``RuntimeWarning`` (once per simulator) when the error control cannot have resolved
        the elastic response: it took steps longer than 1/Ω of the highest mode (fewer than 2π
        per period: that mode is held by the method's stability bound), or, over more than
        100/Ω_max, the modal amplitudes stayed below 100 atol (the error test then ignores
        them while the stiff mode's phase drifts).  With 1 kHz
        modes and a 0.01 N tip force RK45 was 27-92 % off at the default tolerances and
        LAWSON45 0.2 % (docs/errors.md)."""
        omega = self.model.body.omega
        w = float(np.max(omega)) if len(omega) else 0.0
        q = result.q
        q_max = float(np.max(np.abs(q))) if q.size else 0.0
        a = float(np.max(atol))
        if result.nsteps <= 0 or w <= 0.0 or span <= 0.0 or q_max == 0.0:
            return
        h = span / result.nsteps
        if h * w > 1.0:
            why = f"the steps the error control took (mean {h:.3g} s = {h * w:.2g}/Omega) exceed 1/Omega"
        elif q_max < 100.0 * a and w * span >= 100.0:  # over many periods of a stiff mode
            why = f"the modal amplitudes (max |q| = {q_max:.3g}) stay below 100 atol (atol = {a:g})"
        else:
            return
        self._warned_steps = True
        warnings.warn(
            f"the elastic response is not resolved at rtol={rtol:g}, atol={a:g}: {why} (highest mode "
            f"{w / (2 * np.pi):.4g} Hz, period {2 * np.pi / w:.3g} s) and may be far off; use method='LAWSON45' "
            f"or tighter tolerances (atol well below max |q|)", RuntimeWarning, stacklevel=3)

    def step(self, dt: float, *, force=None, torque=None, modal_force=None, substeps: int = 1,
             method: str | None = None) -> None:
        """Advance exactly ``dt`` with ``substeps`` fixed steps of ``method`` (the control
        path, no error control); the given inputs are held from now on, and so is a given
        ``method``.  ``method``: "RK45" (Dormand-Prince 5, six evaluations a substep),
        "DOP853" (order 8, twelve) or "LAWSON45" (Dormand-Prince 5 on the exact flow of the
        free-free elastic oscillators: the highest mode sets no limit on the step, which
        pays at many modes); ``None``: the simulator's (``Simulator(..., method=...)``,
        RK45 by default)."""
        _not_bool("substeps", substeps)
        try:  # a method that is not a str: the binding's TypeError, named by _named
            self._core.step(dt, substeps, force, torque, modal_force, method)
        except TypeError as e:
            raise _named(e) from None

    @property
    def step_method(self) -> str:
        """The method of :meth:`step`: "RK45", "DOP853" or "LAWSON45"."""
        return self._core.step_method

    @property
    def probe_forces(self) -> dict:
        """The held forces at the probe nodes {probe: (3,)} (body frame, N); empty when none
        are held (:meth:`set_probe_forces`)."""
        held = self._core._probe_forces()
        return {name: f for name, f in zip(self.model.probe_names, held)} if len(held) else {}

    def set_probe_forces(self, forces: dict | None) -> None:
        """Hold forces at probe nodes from now on: ``forces`` {probe name: (3,) force, body
        frame, N}; the probes not named get none, ``None`` or ``{}`` removes them all.  Each
        acts as ``PointForce(probe, force, follower=False)`` (an actuator such as a tip vane,
        ``linearize``'s input ``"force:PROBE"``) but is an input, changed between steps like
        ``force`` and ``torque``; a checkpoint keeps them."""
        names = list(self.model.probe_names)
        if not forces:
            self._core._set_probe_forces(np.zeros((0, 3)))
            return
        if not isinstance(forces, dict):
            raise TypeError(f"invalid probe_forces: expected a dict {{probe name: (3,) force}}, got {type(forces).__name__}")
        unknown = [k for k in forces if k not in names]
        if unknown:
            raise InputError(f"invalid probe_forces: expected probe names of the body ({', '.join(names)}), got {unknown[0]!r}")
        held = np.zeros((len(names), 3))
        for k, f in forces.items():
            v = np.asarray(f, dtype=float)
            if v.shape != (3,):
                raise InputError(f"invalid probe_forces[{k!r}]: expected 3 values (N, body frame), got shape {v.shape}")
            held[names.index(k)] = v
        self._core._set_probe_forces(held)

    def invariants(self) -> dict:
        """Energy (J) and linear / angular momentum (inertial) of the current state."""
        return self._core.invariants()

    # -- what a controller senses (cheap reads of the current state, new arrays) ---------
    # The getters are C-level attribute lookups on the core simulator (``attrgetter``), so a
    # read from a control loop costs no Python frame (docs/performance.md).
    t = property(operator.attrgetter("_core.t"), doc="Current time, s.")
    position = property(operator.attrgetter("_core.position"), doc="O's position (3,), inertial, m.")
    velocity = property(operator.attrgetter("_core.velocity"), doc="O's velocity (3,), inertial, m/s.")
    quaternion = property(operator.attrgetter("_core.quaternion"),
                          doc="Euler parameters (λ0, λ1, λ2, λ3) of the attitude, body → inertial (4,).")
    omega = property(operator.attrgetter("_core.omega"), doc="Body rates ω (3,), body frame, rad/s.")
    q = property(operator.attrgetter("_core.q"), doc="Modal coordinates (n,).")
    qdot = property(operator.attrgetter("_core.qdot"), doc="Modal rates (n,).")

    def probe(self, name: str):
        """Elastic displacement u_f (3,) of the probe ``name`` now, body frame, m (Eq. 10)."""
        return self._core.probe(name)

    # -- recording a stepping run ----------------------------------------------------------
    def start_recording(self) -> None:
        """Record the current state and the state after every :meth:`step` from now on (a
        :meth:`run` returns its own Result and is not recorded); restarts a recording."""
        self._core.start_recording()

    def stop_recording(self) -> Result | None:
        """Stop recording; the recorded states as a :class:`Result` (energy, momenta, probes
        filled in; ``nfev`` the evaluations of the steps; ``force``, ``torque``,
        ``modal_force`` the inputs held over each step), or None when nothing was being
        recorded."""
        tr = self._core.stop_recording()
        if tr is None:
            return None
        result = Result._from_trajectory(tr, self.formulation)
        _check_fitted_range(result.q, self._fitted_range)
        return result

    @property
    def recording(self) -> bool:
        """Whether steps are being recorded."""
        return self._core.recording

    # -- linear models ---------------------------------------------------------------------
    def linearize(self, *, inputs=("torque",), outputs=("attitude", "omega"), state=None):
        """The linear model δẋ = A δx + B δu, δy = C δx + D δu about the current state, or
        about it with the blocks in ``state`` (a dict like :attr:`state`) replaced, the held
        inputs at their values.  Exact derivatives of the Rust right-hand side (dual numbers).

        Parameters
        ----------
        inputs : "torque", "force" (3 each, at O, body frame), "force:PROBE" (3, at a probe
            node, body frame, e.g. a tip vane), "modal_force" (n).
        outputs : "attitude" (small rotation vector from the nominal attitude, body frame),
            "omega", "position", "velocity", "q", "qdot", "probe:PROBE" (elastic
            displacement, body frame).

        Returns
        -------
        LinearModel
            With ``A``, ``B``, ``C``, ``D`` (read-only numpy arrays),
            ``state_names``, ``input_names``, ``output_names``, ``residual`` (the nominal
            accelerations: zero at an equilibrium) and ``to_statespace()`` (python-control).
            The states are ``[position (3), attitude (3), q (n), velocity (3), omega (3),
            qdot (n)]``, deviations from the nominal state (docs/formulation.md §7).
        """
        if isinstance(inputs, str) or isinstance(outputs, str):
            raise TypeError("invalid inputs/outputs: expected a sequence of names, e.g. inputs=('torque',), got a str")
        if state is not None and not isinstance(state, dict):
            raise TypeError(f"invalid state: expected a dict like Simulator.state, got {type(state).__name__}")
        return self._core.linearize(list(inputs), list(outputs), state)

    # -- checkpoints ------------------------------------------------------------------
    def checkpoint(self) -> Checkpoint:
        """A picklable snapshot of everything this simulator would use to go on (time, state,
        held inputs, model, prescribed motion); :meth:`restore` continues bit for bit."""
        t, y, force, torque, modal_force = self._core._snapshot()
        probe_forces = tuple(tuple(f) for f in self._core._probe_forces().tolist())
        return Checkpoint(self.model, t, tuple(y), tuple(force), tuple(torque), tuple(modal_force), dict(self._prescribed),
                          self.step_method, probe_forces)

    @_instance_or_class
    def restore(cls, self, checkpoint: Checkpoint) -> "Simulator":
        """Continue from ``checkpoint`` exactly.  On a simulator (``sim.restore(c)``): its
        state and held inputs become the checkpoint's (its model must have the same
        formulation and number of modes); on the class (``Simulator.restore(c)``): a new
        simulator of the checkpoint's model.  Returns the simulator."""
        if not isinstance(checkpoint, Checkpoint):
            raise TypeError(f"invalid checkpoint: expected a sailcore.Checkpoint, got {type(checkpoint).__name__}")
        if self is None:
            self = cls(checkpoint.model, **checkpoint.prescribed, method=checkpoint.method)
        elif self.model is not checkpoint.model and (self.model.formulation, self.model.n_modes) != (
                checkpoint.model.formulation, checkpoint.model.n_modes):
            raise InputError(f"invalid checkpoint: expected one of a {self.model.formulation} model with {self.model.n_modes} modes, "
                             f"got one of a {checkpoint.model.formulation} model with {checkpoint.model.n_modes}")
        self._core._restore(checkpoint.t, list(checkpoint.state), list(checkpoint.force), list(checkpoint.torque),
                            list(checkpoint.modal_force))
        self._core.step_method = checkpoint.method
        self._core._set_probe_forces(np.asarray(checkpoint.probe_forces, dtype=float).reshape(-1, 3))
        return self

    def __repr__(self) -> str:
        try:
            t = f"t={self._core.t:g} s"
        except _core.SailcoreError:  # another thread's run holds the state
            t = "running in another thread"
        return f"Simulator({self.formulation}, n_modes={self.n_modes}, {t})"


# -- checkpoint files ------------------------------------------------------------------------
#: The first line of a checkpoint file (then a pickle of the Checkpoint).
CHECKPOINT_MAGIC = b"sailcore checkpoint 1\n"


def save_checkpoint(checkpoint, path) -> None:
    """Write a :class:`~sailcore.Checkpoint` to ``path`` (a pickle behind
    :data:`CHECKPOINT_MAGIC`), atomically; its prescribed-motion callables must pickle."""
    try:
        data = pickle.dumps(checkpoint, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError) as exc:
        raise ValueError(f"invalid checkpoint: it does not pickle ({exc}); a prescribed motion must be "
                         "module-level functions") from exc
    with io.atomic_write(path) as fh:
        fh.write(CHECKPOINT_MAGIC + data)


def load_checkpoint(path):
    """The :class:`~sailcore.Checkpoint` of a :func:`save_checkpoint` file (a pickle: load only
    files you trust)."""
    with open(path, "rb") as fh:
        head = fh.read(len(CHECKPOINT_MAGIC))
        if head != CHECKPOINT_MAGIC:
            raise io._input_error(path, "not a sailcore checkpoint file (no checkpoint header)")
        try:
            value = pickle.load(fh)
        except Exception as exc:
            raise io._input_error(path, f"damaged checkpoint file: {type(exc).__name__}: {exc}") from exc
    if not isinstance(value, Checkpoint):
        raise io._input_error(path, f"not a sailcore checkpoint file: it holds a {type(value).__name__}")
    return value
