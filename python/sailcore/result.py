"""The samples of a run (``Simulator.run``, ``run_batch``, scenarios) as plain arrays."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from . import io

__all__ = ["Result"]


class Result:
    """Samples of a run.  Arrays: ``t`` (T,), ``position``/``velocity`` (T, 3) of O in the
    inertial frame, ``quaternion`` (T, 4) (λ0..λ3), ``omega`` (T, 3) body frame, ``q``,
    ``qdot`` (T, n), ``energy`` (T,), ``linear_momentum``, ``angular_momentum`` (T, 3,
    inertial, the latter about the inertial origin); ``probe(name)`` (T, 3); ``nfev``,
    ``nsteps``, ``nrejected``; ``formulation``."""

    def __init__(self, *, t, position, velocity, quaternion, omega, q, qdot, energy, linear_momentum,
                 angular_momentum, probes: dict, nfev: int = 0, nsteps: int = 0, nrejected: int = 0,
                 formulation: str = ""):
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

    @classmethod
    def _from_trajectory(cls, tr, formulation: str) -> "Result":
        probes = tr.probes
        return cls(t=tr.t, position=tr.position, velocity=tr.velocity, quaternion=tr.quaternion, omega=tr.omega,
                   q=tr.q, qdot=tr.qdot, energy=tr.energy, linear_momentum=tr.linear_momentum,
                   angular_momentum=tr.angular_momentum,
                   probes={name: probes[:, i, :] for i, name in enumerate(tr.probe_names)},
                   nfev=tr.nfev, nsteps=tr.nsteps, nrejected=tr.nrejected, formulation=formulation)

    @classmethod
    def concatenate(cls, parts: Sequence["Result"]) -> "Result":
        """Consecutive runs joined into one Result (counts added)."""
        parts = list(parts)
        if not parts:
            raise ValueError("invalid parts: expected at least one Result to concatenate, got none")
        if len(parts) == 1:
            return parts[0]
        first = parts[0]
        keys = ("t", "position", "velocity", "quaternion", "omega", "q", "qdot", "energy", "linear_momentum",
                "angular_momentum")
        return cls(**{k: np.concatenate([getattr(p, k) for p in parts]) for k in keys},
                   probes={n: np.concatenate([p.probe(n) for p in parts]) for n in first.probe_names},
                   nfev=sum(p.nfev for p in parts), nsteps=sum(p.nsteps for p in parts),
                   nrejected=sum(p.nrejected for p in parts), formulation=first.formulation)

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
    def load(cls, path) -> "Result":
        """Read a ``.npz`` written by :meth:`save` (only ``.npz`` can be read back: a ``.csv``
        has no probe names or counts to rebuild a Result from)."""
        arrays, probes, meta = io.read_result_npz(path)
        return cls(**arrays, probes=probes, **meta)

    def __repr__(self) -> str:
        span = f"t = {self.t[0]:g} .. {self.t[-1]:g} s" if len(self.t) else "empty"
        return f"Result({len(self.t)} samples, {span}, {self.formulation}, nfev={self.nfev})"
