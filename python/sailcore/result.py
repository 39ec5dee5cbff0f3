"""The samples of a run (``Simulator.run``, ``run_batch``, scenarios) as plain arrays."""

from __future__ import annotations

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
    >>> r = sim.run(20.0, t_eval=[0.0, 10.0, 20.0])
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
        from .files import load_result

        return load_result(path, formulation)

    def __repr__(self) -> str:
        span = f"t = {self.t[0]:g} .. {self.t[-1]:g} s" if len(self.t) else "empty"
        end = "" if self.status == 0 else f", status={self.status}"
        return f"Result({len(self.t)} samples, {span}, {self.formulation}, nfev={self.nfev}{end})"
