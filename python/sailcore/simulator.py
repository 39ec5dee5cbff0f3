"""The Simulator: the reduced model of a ModalBody integrated in Rust."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np

from . import _core
from .body import ModalBody
from .loads import PointForce, SolarPressure

__all__ = ["Simulator", "Result", "StiffnessTable"]

_STATE_KEYS = ("position", "velocity", "quaternion", "omega", "q", "qdot")


@dataclass(frozen=True)
class StiffnessTable:
    """Modal frequencies against the pressure load (Table 3 form).

    loads : (L,) load factors, multiples of ``reference_pressure`` (strictly increasing)
    frequencies_hz : (L, m) frequencies of modes 0..m-1 (m <= n_modes), Hz
    reference_pressure : Pa that load factor 1 stands for; default: the simulator's
        SolarPressure level.
    """

    loads: Sequence[float]
    frequencies_hz: Sequence[Sequence[float]]
    reference_pressure: float | None = None

    @classmethod
    def paper_table_3(cls) -> "StiffnessTable":
        """Table 3 of Li, Ma & Wang (mode 1; modes 2 and 3 share a column)."""
        f1 = [8.97923e-3, 9.03306e-3, 9.12915e-3, 9.20158e-3, 9.23770e-3, 9.24898e-3]
        f23 = [1.05492e-2, 1.06165e-2, 1.07474e-2, 1.08972e-2, 1.10390e-2, 1.11625e-2]
        return cls([0.0, 0.2, 0.4, 0.6, 0.8, 1.0], np.column_stack([f1, f23, f23]), 9.12e-6)


class Result:
    """Samples of a run.  Arrays: ``t`` (T,), ``position``/``velocity`` (T, 3) of O in the
    inertial frame, ``quaternion`` (T, 4) (λ0..λ3), ``omega`` (T, 3) body frame, ``q``,
    ``qdot`` (T, n), ``energy`` (T,), ``linear_momentum``, ``angular_momentum`` (T, 3,
    inertial, the latter about the inertial origin); ``nfev``, ``nsteps``, ``nrejected``."""

    def __init__(self, raw: dict, n_modes: int, probe_names: Sequence[str], formulation: str):
        y = raw["y"]
        n = n_modes
        self.t = raw["t"]
        self.position = y[:, 0:3]
        self.quaternion = y[:, 3:7]
        self.q = y[:, 7:7 + n]
        self.velocity = y[:, 7 + n:10 + n]
        self.omega = y[:, 10 + n:13 + n]
        self.qdot = y[:, 13 + n:13 + 2 * n]
        self.energy = raw["energy"]
        self.linear_momentum = raw["linear_momentum"]
        self.angular_momentum = raw["angular_momentum"]
        self._probes = raw["probes"]
        self.probe_names = list(probe_names)
        self.nfev = int(raw["nfev"])
        self.nsteps = int(raw["nsteps"])
        self.nrejected = int(raw["nrejected"])
        self.formulation = formulation

    def __len__(self) -> int:
        return len(self.t)

    def probe(self, name: str) -> np.ndarray:
        """Elastic displacement u_f (T, 3) of a probe node in the body frame, m."""
        try:
            return self._probes[:, self.probe_names.index(name), :]
        except ValueError:
            raise ValueError(f"invalid probe: expected one of {self.probe_names}, got {name!r}") from None

    def arrays(self) -> dict:
        """All sample arrays by name (probes as ``probe_<name>``)."""
        out = {k: getattr(self, k) for k in ("t", "position", "velocity", "quaternion", "omega", "q", "qdot", "energy", "linear_momentum", "angular_momentum")}
        for name in self.probe_names:
            out[f"probe_{name}"] = self.probe(name)
        return out

    def save(self, path) -> None:
        """Write the samples to ``.npz`` or ``.csv`` (one column per component)."""
        path = Path(path)
        arrays = self.arrays()
        if path.suffix == ".npz":
            np.savez_compressed(path, nfev=self.nfev, nsteps=self.nsteps, formulation=self.formulation, **arrays)
        elif path.suffix == ".csv":
            cols, names = [], []
            for k, v in arrays.items():
                v = v.reshape(len(self.t), -1)
                cols.append(v)
                names += [k] if v.shape[1] == 1 else [f"{k}_{i}" for i in range(v.shape[1])]
            np.savetxt(path, np.hstack(cols), delimiter=",", header=",".join(names), comments="")
        else:
            raise ValueError(f"invalid path: expected a .npz or .csv file, got {str(path)!r}")

    @classmethod
    def load(cls, path) -> dict:
        """Read a ``.npz`` written by :meth:`save` as a dict of arrays."""
        with np.load(Path(path), allow_pickle=False) as f:
            return {k: f[k] for k in f.files}


class Simulator:
    """The reduced floating-frame model of ``body`` (Li, Ma & Wang 2011, Eqs. 26-53).

    formulation : "foreshortening" (Eqs. 4-12, geometric stiffening) or "conventional".
    loads : SolarPressure and PointForce instances.
    stiffness_table : StiffnessTable, or (loads, frequencies_hz[, reference_pressure]);
        makes K_f follow the solar pressure by Lagrange interpolation (Sec. IV.C).
    prescribed_omega : callable t -> (3,) body-frame angular velocity driving the frame;
        O stays at rest and only q responds.  ``prescribed_omega_dot`` gives its derivative,
        else it is differentiated by a fourth-order central difference.
        ``prescribed_acceleration`` (t -> (3,), inertial, m/s²) moves O as well; the
        velocity and position of O then integrate it.
    """

    def __init__(
        self,
        body: ModalBody,
        *,
        formulation: str = "foreshortening",
        loads: Iterable = (),
        stiffness_table=None,
        prescribed_omega: Callable | None = None,
        prescribed_omega_dot: Callable | None = None,
        prescribed_acceleration: Callable | None = None,
    ):
        if not isinstance(body, ModalBody):
            raise TypeError(f"invalid body: expected a sailcore.ModalBody, got {type(body).__name__}")
        if formulation not in ("foreshortening", "conventional"):
            raise ValueError(f"invalid formulation: expected 'foreshortening' or 'conventional', got {formulation!r}")
        loads = tuple(loads)
        for i, load in enumerate(loads):
            if not isinstance(load, (SolarPressure, PointForce)):
                raise TypeError(f"invalid loads[{i}]: expected SolarPressure or PointForce, got {type(load).__name__}")
        if prescribed_omega is not None and not callable(prescribed_omega):
            raise TypeError("invalid prescribed_omega: expected a callable t -> (3,)")
        for name, f in (("prescribed_omega_dot", prescribed_omega_dot), ("prescribed_acceleration", prescribed_acceleration)):
            if f is not None and not callable(f):
                raise TypeError(f"invalid {name}: expected a callable t -> (3,)")
        table = None
        if stiffness_table is not None:
            if not isinstance(stiffness_table, StiffnessTable):
                stiffness_table = StiffnessTable(*stiffness_table)
            ref = stiffness_table.reference_pressure
            if ref is None:
                pressures = [l.pressure for l in loads if isinstance(l, SolarPressure)]
                ref = pressures[0] if pressures else 0.0
            table = (np.asarray(stiffness_table.loads, dtype=float), np.atleast_2d(np.asarray(stiffness_table.frequencies_hz, dtype=float).T).T
                     if np.ndim(stiffness_table.frequencies_hz) == 1 else np.asarray(stiffness_table.frequencies_hz, dtype=float), float(ref))
        self.body = body
        self.loads = loads
        self.formulation = formulation
        self._core = _core.Simulator(
            body._core, formulation, [load._spec(body) for load in loads], table,
            prescribed_omega, prescribed_omega_dot, prescribed_acceleration,
        )
        self._n = body.n_modes

    # -- state -------------------------------------------------------------------------
    @property
    def n_modes(self) -> int:
        return self._n

    @property
    def state(self) -> dict:
        """The current state: ``t``, ``position``, ``velocity`` (inertial), ``quaternion``,
        ``omega`` (body), ``q``, ``qdot`` (copies)."""
        t, y = self._core.get_state()
        n = self._n
        return {
            "t": t, "position": y[0:3], "quaternion": y[3:7], "q": y[7:7 + n],
            "velocity": y[7 + n:10 + n], "omega": y[10 + n:13 + n], "qdot": y[13 + n:13 + 2 * n],
        }

    def set_state(self, *, t: float | None = None, **values) -> None:
        """Set any subset of ``t``, ``position``, ``velocity``, ``quaternion``, ``omega``,
        ``q``, ``qdot``; the rest keep their values.  The quaternion is normalised."""
        unknown = set(values) - set(_STATE_KEYS)
        if unknown:
            raise TypeError(f"invalid state field {sorted(unknown)[0]!r}: expected one of {list(_STATE_KEYS)} or t")
        st = self.state
        sizes = {"position": 3, "velocity": 3, "quaternion": 4, "omega": 3, "q": self._n, "qdot": self._n}
        for key, value in values.items():
            arr = np.asarray(value, dtype=float).ravel()
            if arr.shape != (sizes[key],):
                raise ValueError(f"invalid {key}: expected {sizes[key]} values, got shape {np.shape(value)}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"invalid {key}: expected finite values, got {arr.tolist()}")
            st[key] = arr
        n = self._n
        y = np.concatenate([st["position"], st["quaternion"], st["q"], st["velocity"], st["omega"], st["qdot"]])
        self._core.set_state(float(st["t"] if t is None else t), y.tolist())

    def set_controls(self, *, force=None, torque=None, modal_force=None) -> None:
        """Hold a force and a torque at O (body frame, N and N m) and modal forces (n,)."""
        self._core.set_controls(
            None if force is None else np.asarray(force, dtype=float).ravel().tolist(),
            None if torque is None else np.asarray(torque, dtype=float).ravel().tolist(),
            None if modal_force is None else np.asarray(modal_force, dtype=float).ravel().tolist(),
        )

    # -- integration -------------------------------------------------------------------
    def run(self, t_end: float, *, rtol: float = 1e-6, atol: float = 1e-9, t_eval=None,
            max_step: float | None = None, first_step: float | None = None, max_steps: int | None = None,
            method: str = "RK45") -> Result:
        """Integrate adaptively from the current state to exactly ``t_end``; output at
        ``t_eval`` (by dense output: the steps are the same with or without it) or, when
        None, at every step.  ``method``: "RK45" (Dormand-Prince 5(4), the paper's ode45) or
        "DOP853" (Dormand-Prince 8(5,3), fewer evaluations at tight tolerances).  Leaves the
        simulator at the final state.  On a numerical failure raises ``IntegrationError``
        with ``.t`` (time reached) and ``.result`` (the samples up to it); the simulator
        stays there."""
        te = None if t_eval is None else np.asarray(t_eval, dtype=float).ravel().tolist()
        raw, err = self._core.run(float(t_end), float(rtol), float(atol), te, max_step, first_step, max_steps, method)
        result = Result(raw, self._n, self._core.probe_names, self.formulation)
        if err is not None:
            err.result = result
            raise err
        return result

    def step(self, dt: float, *, force=None, torque=None, modal_force=None, substeps: int = 1) -> None:
        """Advance exactly ``dt`` with ``substeps`` fixed Dormand-Prince 5 steps (the control
        path); the given inputs are held from now on."""
        self._core.step(dt, substeps, force, torque, modal_force)

    def invariants(self) -> dict:
        """Energy (J) and linear / angular momentum (inertial) of the current state."""
        e, p, h = self._core.invariants()
        return {"energy": e, "linear_momentum": np.asarray(p), "angular_momentum": np.asarray(h)}
