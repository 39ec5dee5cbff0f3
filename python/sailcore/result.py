"""The samples of a run (``Simulator.run``, ``run_batch``, scenarios) as plain arrays."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

import numpy as np

from . import io

__all__ = ["Result"]


#: ``Result.message`` of a run that reached its end time (scipy's ``solve_ivp`` words).
MESSAGE_DONE = "The solver successfully reached the end of the integration interval."


class Result:
    """Samples of a run.

    Arrays: ``t`` (T,) s; ``position``/``velocity`` (T, 3) of O in the inertial frame (m,
    m/s); ``quaternion`` (T, 4) (λ0..λ3, body → inertial); ``omega`` (T, 3) body frame
    (rad/s); ``q``, ``qdot`` (T, n) modal coordinates; ``energy`` (T,) J;
    ``linear_momentum``, ``angular_momentum`` (T, 3, inertial, the latter about the inertial
    origin); ``probe(name)`` (T, 3) elastic displacement of a probe node, body frame, m.

    How it ended, with scipy's ``solve_ivp`` meanings: ``status`` 0 (reached the end time),
    -1 (a step failed: the samples stop where it did; Ctrl-C too) or 1 (a terminal event);
    ``success`` (``status >= 0``); ``message`` (what happened, in words).  Counts: ``nfev``
    (right-hand side evaluations, of a stepping recording too), ``nsteps``, ``nrejected``;
    ``formulation``.

    Held inputs: ``force``, ``torque`` (T, 3) at O, body frame (N, N m) and ``modal_force``
    (T, n), those held over the step that ended at each sample (a run holds them
    throughout); None when unknown (a full FE run, an old file).

    A full FE run (``SquareSail.transient``) also carries ``nodal_displacements`` (T, N, 3),
    the elastic displacement of every node in the body frame (m), and ``mesh``, a dict of
    ``nodes`` (N, 3) m and the cells ``film``, ``beams``, ``cables``: what
    :func:`sailcore.io.write_vtk` draws (``body`` may then be None).

    >>> import sailcore
    >>> from sailcore import examples
    >>> sim = sailcore.Simulator(examples.boom_cross(n_modes=2))
    >>> sim.set_controls(torque=[0.0, 0.0, 1e-3])
    >>> r = sim.run(20.0, t_eval=[0.0, 10.0, 20.0], method="LAWSON45")
    >>> r.success, r.status, r.message
    (True, 0, 'The solver successfully reached the end of the integration interval.')
    >>> r.torque[-1].tolist(), r.probe("tip1").shape
    ([0.0, 0.0, 0.001], (3, 3))
    """

    def __init__(self, *, t, position, velocity, quaternion, omega, q, qdot, energy, linear_momentum,
                 angular_momentum, probes: dict, nfev: int = 0, nsteps: int = 0, nrejected: int = 0,
                 formulation: str = "", status: int = 0, message: str = MESSAGE_DONE, force=None, torque=None,
                 modal_force=None, nodal_displacements=None, mesh: dict | None = None):
        self.t = np.asarray(t)
        self.position = np.asarray(position)
        self.velocity = np.asarray(velocity)
        self.quaternion = np.asarray(quaternion)
        self.omega = np.asarray(omega)
        self.q = np.asarray(q)
        self.qdot = np.asarray(qdot)
        self.energy = np.asarray(energy)
        self.linear_momentum = np.asarray(linear_momentum)
        self.angular_momentum = np.asarray(angular_momentum)
        self.probe_names = list(probes)
        self._probes = {name: np.asarray(v) for name, v in probes.items()}
        self.nfev, self.nsteps, self.nrejected = int(nfev), int(nsteps), int(nrejected)
        self.formulation = formulation
        if status not in (-1, 0, 1):
            raise ValueError(f"invalid status: expected -1, 0 or 1 (scipy's meanings), got {status!r}")
        self.status, self.message = int(status), str(message)
        self.force, self.torque, self.modal_force = (None if a is None else np.asarray(a)
                                                     for a in (force, torque, modal_force))
        self.nodal_displacements = None if nodal_displacements is None else np.asarray(nodal_displacements)
        self.mesh = None if mesh is None else {k: np.asarray(v) for k, v in mesh.items()}

    @property
    def success(self) -> bool:
        """Whether the run reached its end time or a terminal event (``status >= 0``)."""
        return self.status >= 0

    @classmethod
    def _from_trajectory(cls, tr, formulation: str, *, error=None, controls=None) -> "Result":
        """The Result of a core ``Trajectory``; ``error``: the exception that ended the run
        (status -1, its message); ``controls``: the inputs held throughout (a dict of
        ``force``, ``torque``, ``modal_force``), when the trajectory did not record them."""
        probes = tr.probes
        held = {}
        recorded = getattr(tr, "controls", None)
        n_t = len(tr.t)
        if recorded is not None:
            held = {"force": recorded[:, 0:3], "torque": recorded[:, 3:6], "modal_force": recorded[:, 6:]}
        elif controls is not None:
            held = {k: np.broadcast_to(np.asarray(controls[k], dtype=float), (n_t, len(controls[k])))
                    for k in ("force", "torque", "modal_force")}
        end = {}
        if error is not None:
            end = {"status": -1, "message": " ".join(str(error).split()) or type(error).__name__}
        return cls(t=tr.t, position=tr.position, velocity=tr.velocity, quaternion=tr.quaternion, omega=tr.omega,
                   q=tr.q, qdot=tr.qdot, energy=tr.energy, linear_momentum=tr.linear_momentum,
                   angular_momentum=tr.angular_momentum,
                   probes={name: probes[:, i, :] for i, name in enumerate(tr.probe_names)},
                   nfev=tr.nfev, nsteps=tr.nsteps, nrejected=tr.nrejected, formulation=formulation, **held, **end)

    @classmethod
    def concatenate(cls, parts: Sequence["Result"]) -> "Result":
        """Consecutive runs joined into one Result (counts added)."""
        parts = list(parts)
        if not parts:
            raise ValueError("invalid parts: expected at least one Result to concatenate, got none")
        if len(parts) == 1:
            return parts[0]
        first, last = parts[0], parts[-1]
        keys = ("t", "position", "velocity", "quaternion", "omega", "q", "qdot", "energy", "linear_momentum",
                "angular_momentum")
        held = {k: np.concatenate([getattr(p, k) for p in parts]) for k in ("force", "torque", "modal_force")
                if all(getattr(p, k) is not None for p in parts)}
        failed = next((p for p in parts if p.status != 0), last)
        return cls(**{k: np.concatenate([getattr(p, k) for p in parts]) for k in keys},
                   probes={n: np.concatenate([p.probe(n) for p in parts]) for n in first.probe_names},
                   nfev=sum(p.nfev for p in parts), nsteps=sum(p.nsteps for p in parts),
                   nrejected=sum(p.nrejected for p in parts), formulation=first.formulation,
                   status=failed.status, message=failed.message, **held)

    def __len__(self) -> int:
        return len(self.t)

    def probe(self, name: str) -> np.ndarray:
        """Elastic displacement u_f (T, 3) of a probe node in the body frame, m."""
        try:
            return self._probes[name]
        except KeyError:
            raise ValueError(f"invalid probe: expected one of {self.probe_names}, got {name!r}") from None

    def arrays(self) -> dict:
        """All sample arrays by name (probes as ``probe_<name>``)."""
        out = {k: getattr(self, k) for k in ("t", "position", "velocity", "quaternion", "omega", "q", "qdot", "energy",
                                             "linear_momentum", "angular_momentum")}
        for name in self.probe_names:
            out[f"probe_{name}"] = self.probe(name)
        return out

    def save(self, path) -> None:
        """Write the samples to ``.npz`` or ``.csv`` (``sailcore.io.save_result``)."""
        io.save_result(self, path)

    @classmethod
    def load(cls, path, formulation: str | None = None) -> "Result":
        """Read a ``.npz`` written by :meth:`save`, or one run of a run set's ``.npz``
        (``sailcore run --out``, :meth:`RunSet.save <sailcore.scenario.RunSet.save>`):
        ``formulation`` names it (a variant's label or key, e.g. "conventional"; needed when
        the set holds more than one).  Only ``.npz`` can be read back: a ``.csv`` has no
        probe names or counts to rebuild a Result from.  ``InputError`` (naming the file)
        for anything else; :func:`sailcore.load` reads every file sailcore writes."""
        return load_result(path, formulation)

    def __repr__(self) -> str:
        span = f"t = {self.t[0]:g} .. {self.t[-1]:g} s" if len(self.t) else "empty"
        end = "" if self.status == 0 else f", status={self.status}"
        return f"Result({len(self.t)} samples, {span}, {self.formulation}, nfev={self.nfev}{end})"


# -- reading results back (sailcore.files.load dispatches here) ------------------------------
def _str(a) -> str:
    return str(a.item() if isinstance(a, np.ndarray) else a)


def _result(path, f: dict):
    """A Result from the arrays ``f`` of one result (prefix taken off), checked as
    :func:`sailcore.io.read_result_npz` checks a file."""
    arrays, probes, meta = io.read_result_npz(path, f)
    extra: dict = {}
    status = f.get("status")
    if status is not None:
        if status.shape != () or status.dtype.kind not in "iu" or int(status) not in (-1, 0, 1):
            raise io._input_error(path, f"not a Result file: 'status' is {io._short(status)}, expected -1, 0 or 1")
        extra["status"] = int(status)
    message = f.get("message")
    if message is not None:
        if message.shape != () or message.dtype.kind not in "US":
            raise io._input_error(path, f"not a Result file: 'message' is {io._short(message)}, expected a string")
        extra["message"] = _str(message)
    n_t = len(arrays["t"])
    n = arrays["q"].shape[1]
    for k, width in (("force", 3), ("torque", 3), ("modal_force", n)):
        a = f.get(k)
        if a is not None:
            if a.shape != (n_t, width) or a.dtype.kind not in "iuf":
                raise io._input_error(path, f"not a Result file: array {k!r} has shape {io._shape(a)}, expected "
                                            f"({n_t}, {width}) real numbers")
            extra[k] = a
    mesh = {k[len("mesh_"):]: v for k, v in f.items() if k.startswith("mesh_")}
    nodal = f.get("nodal_displacements")
    if nodal is not None or mesh:
        nodes = mesh.get("nodes")
        if nodal is None or nodes is None:
            raise io._input_error(path, "not a Result file: 'nodal_displacements' and 'mesh_nodes' come together")
        if nodes.ndim != 2 or nodes.shape[1] != 3 or nodes.dtype.kind != "f":
            raise io._input_error(path, f"not a Result file: 'mesh_nodes' has shape {io._shape(nodes)}, expected (N, 3)")
        if nodal.shape != (n_t, len(nodes), 3) or nodal.dtype.kind != "f":
            raise io._input_error(path, f"not a Result file: 'nodal_displacements' has shape {io._shape(nodal)}, "
                                        f"expected ({n_t}, {len(nodes)}, 3)")
        for kind, width in (("film", 3), ("beams", 2), ("cables", 2)):
            cells = mesh.get(kind)
            if cells is not None and (cells.ndim != 2 or cells.shape[1] != width or cells.dtype.kind not in "iu"
                                      or (cells.size and (cells.min() < 0 or cells.max() >= len(nodes)))):
                raise io._input_error(path, f"not a Result file: 'mesh_{kind}' is not a (k, {width}) array of node "
                                            f"indices below {len(nodes)}")
        extra["nodal_displacements"], extra["mesh"] = nodal, mesh
    return Result(**arrays, probes=probes, **meta, **extra)


def _pick(path, names: list, labels: list, formulation: str | None) -> int:
    """The index of the run ``formulation`` names (a key, a label or a formulation)."""
    if formulation is None:
        if len(names) == 1:
            return 0
        raise io._input_error(path, f"a run set of {len(names)} runs ({', '.join(names)}): name one "
                                    "(Result.load(path, formulation=...), or sailcore.load(path) for all)")
    for i, (k, label) in enumerate(zip(names, labels)):
        if formulation in (k, label):
            return i
    matches = [i for i, k in enumerate(names) if k.split("_")[0] == formulation]
    if len(matches) == 1:
        return matches[0]
    import difflib

    close = difflib.get_close_matches(formulation, names, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise ValueError(f"invalid formulation: expected one of {names} (the runs of {os.fspath(path)}), "
                     f"got {formulation!r}{hint}")


def _runset_parts(path, f: dict) -> tuple[list, list, str]:
    names, labels = f["variants"], f.get("labels", f["variants"])
    for key, a in (("variants", names), ("labels", labels)):
        if a.ndim != 1 or a.dtype.kind not in "US":
            raise io._input_error(path, f"not a run set file: {key!r} is {io._short(a)}, expected a 1-D array of strings")
    names, labels = [str(s) for s in names.tolist()], [str(s) for s in labels.tolist()]
    if len(labels) != len(names) or len(set(names)) != len(names) or not names:
        raise io._input_error(path, f"not a run set file: variants {names} and labels {labels} do not match")
    scenario = f.get("scenario")
    return names, labels, "" if scenario is None else _str(scenario)


def _variant(f: dict, key: str) -> dict:
    prefix = f"{key}/"
    return {k[len(prefix):]: v for k, v in f.items() if k.startswith(prefix)}


def load_result(path, formulation: str | None = None):
    """A Result from a ``Result.save`` file, or the run ``formulation`` names in a run set
    (``sailcore run --out``; a set of one run needs no name)."""
    path = Path(os.fspath(path))
    if path.suffix != ".npz":
        raise ValueError(f"invalid path: only .npz results can be read back, got {str(path)!r}")
    f = io._read_npz(path, "Result")
    if "variants" in f:
        names, labels, _ = _runset_parts(path, f)
        i = _pick(path, names, labels, formulation)
        return _result(path, _variant(f, names[i]))
    if formulation is not None and "formulation" in f and formulation != _str(f["formulation"]):
        raise ValueError(f"invalid formulation: {path} holds one {_str(f['formulation'])!r} run, got {formulation!r}")
    return _result(path, f)
