"""sailcore in Basilisk: ``SailcoreDynamics(simulator)``, a Basilisk module that advances a
sailcore ``Simulator`` each task step (``pip install 'sailcore[basilisk]'``, Basilisk 2.12 or
newer; docs/integration.md).

Messages (Basilisk's own types, so its flight software connects unchanged):

- ``cmdTorqueInMsg`` (``CmdTorqueBodyMsg``, read): the torque at O, body frame, N m, held over
  the step to the next task time (zero-order hold, as ``Simulator.step``), clipped to
  ``torque_limit`` per axis when one is given; ``cmdForceInMsg`` (``CmdForceBodyMsg``, read
  when linked): a force at O, body frame, N; ``vaneForceInMsgs[name]`` (``CmdForceBodyMsg``,
  one per probe, read when linked): the force of a tip vane at that probe's node, body frame,
  N (``Simulator.set_probe_forces``: a point force that does not follow the nodal rotation),
  held over the step like the torque.
- ``attNavOutMsg`` (``NavAttMsg``): ``sigma_BN`` (MRP of the body frame, |σ| ≤ 1) and
  ``omega_BN_B`` at the task time.
- ``scStateOutMsg`` (``SCStatesMsg``): ``r_BN_N``/``v_BN_N`` of O, ``sigma_BN``,
  ``omega_BN_B``, ``omegaDot_BN_B`` (over the last step), ``r_CN_N``/``v_CN_N`` of the
  undeformed centre of mass.
- ``probeOutMsgs[name]`` (``PrescribedTranslationMsg``, one per probe): ``r_PM_M``, the elastic
  displacement u_f of the probe node in the body frame (m), and ``rPrime_PM_M`` its rate.

Basilisk's time 0 is the simulator's time when the simulation is initialised (``Reset``).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ["SailcoreDynamics", "mrp"]

try:
    from Basilisk.architecture import messaging, sysModel
except ImportError as exc:  # pragma: no cover - exercised only without Basilisk
    raise ImportError("sailcore.basilisk needs Basilisk: pip install 'sailcore[basilisk]'") from exc


def mrp(quaternion) -> np.ndarray:
    """Modified Rodrigues parameters σ (3,) or (T, 3) of Euler parameters (λ0, λ1, λ2, λ3)
    (body → inertial): Basilisk's ``sigma_BN``, the short set (|σ| ≤ 1)."""
    return Rotation.from_quat(np.asarray(quaternion, dtype=float), scalar_first=True).as_mrp()


class SailcoreDynamics(sysModel.SysModel):
    """A Basilisk module that advances ``simulator`` (a ``sailcore.Simulator`` of free motion)
    by each task step with the commanded torque held.

    ``torque_limit``: N m per axis (actuator saturation), ``None`` for none; ``substeps``:
    fixed Dormand-Prince 5 steps per task step (``Simulator.step``'s).
    """

    def __init__(self, simulator, *, torque_limit: float | None = None, substeps: int = 1):
        super().__init__()
        from .simulator import Simulator

        if not isinstance(simulator, Simulator):
            raise TypeError(f"invalid simulator: expected a sailcore.Simulator, got {type(simulator).__name__}")
        if torque_limit is not None and not (np.isfinite(torque_limit) and torque_limit > 0):
            raise ValueError(f"invalid torque_limit: expected a finite torque > 0 N m or None, got {torque_limit!r}")
        if int(substeps) != substeps or substeps < 1:
            raise ValueError(f"invalid substeps: expected an integer >= 1, got {substeps!r}")
        self.ModelTag = "sailcore"
        self.simulator = simulator
        self.torque_limit = torque_limit
        self.substeps = int(substeps)
        self.cmdTorqueInMsg = messaging.CmdTorqueBodyMsgReader()
        self.cmdForceInMsg = messaging.CmdForceBodyMsgReader()
        self.vaneForceInMsgs = {name: messaging.CmdForceBodyMsgReader() for name in simulator.model.probe_names}
        self.attNavOutMsg = messaging.NavAttMsg()
        self.scStateOutMsg = messaging.SCStatesMsg()
        self.probeOutMsgs = {name: messaging.PrescribedTranslationMsg() for name in simulator.body.probes}
        body = simulator.body
        self._probe_rates = _probe_rate_terms(simulator.model, [body.probe_index(name) for name in self.probeOutMsgs])
        self._com = np.asarray(body.center_of_mass, dtype=float)
        self._t0 = 0.0
        self._omega_before = None
        #: The torque (3,) applied over the last step, after the limit (N m, body frame).
        self.applied_torque = np.zeros(3)

    def Reset(self, CurrentSimNanos):  # noqa: N802 - Basilisk's names
        self._t0 = self.simulator.t - CurrentSimNanos * 1e-9
        self._omega_before = None
        self.applied_torque = np.zeros(3)
        self._write(CurrentSimNanos, 0.0)

    def UpdateState(self, CurrentSimNanos):  # noqa: N802
        sim = self.simulator
        dt = self._t0 + CurrentSimNanos * 1e-9 - sim.t
        if dt > 1e-12:
            torque = np.zeros(3)
            if self.cmdTorqueInMsg.isLinked():
                torque = np.asarray(self.cmdTorqueInMsg().torqueRequestBody, dtype=float)
            if self.torque_limit is not None:
                torque = np.clip(torque, -self.torque_limit, self.torque_limit)
            force = None
            if self.cmdForceInMsg.isLinked():
                force = np.asarray(self.cmdForceInMsg().forceRequestBody, dtype=float)
            vanes = {name: msg().forceRequestBody for name, msg in self.vaneForceInMsgs.items() if msg.isLinked()}
            if vanes or sim.probe_forces:
                sim.set_probe_forces(vanes)
            self._omega_before = sim.omega
            sim.step(dt, torque=torque, force=force, substeps=self.substeps)
            self.applied_torque = torque
        self._write(CurrentSimNanos, dt)

    def _write(self, nanos, dt):
        sim = self.simulator
        lam, omega = sim.quaternion, sim.omega
        sigma = mrp(lam)
        nav = messaging.NavAttMsgPayload()
        nav.timeTag = nanos * 1e-9
        nav.sigma_BN = sigma.tolist()
        nav.omega_BN_B = omega.tolist()
        self.attNavOutMsg.write(nav, nanos, self.moduleID)

        a = Rotation.from_quat(lam, scalar_first=True).as_matrix()  # body -> inertial
        st = messaging.SCStatesMsgPayload()
        st.r_BN_N = sim.position.tolist()
        st.v_BN_N = sim.velocity.tolist()
        st.r_CN_N = (sim.position + a @ self._com).tolist()
        st.v_CN_N = (sim.velocity + a @ np.cross(omega, self._com)).tolist()
        st.sigma_BN = sigma.tolist()
        st.omega_BN_B = omega.tolist()
        if self._omega_before is not None and dt > 0:
            st.omegaDot_BN_B = ((omega - self._omega_before) / dt).tolist()
        self.scStateOutMsg.write(st, nanos, self.moduleID)

        # u_f = Φ q − ½ [qᵀ H^a q]_a (Eq. 10): its rate is Φ q̇ − [qᵀ H^a q̇]_a.
        q, qdot = sim.q, sim.qdot
        for (name, msg), (phi, h) in zip(self.probeOutMsgs.items(), self._probe_rates):
            p = messaging.PrescribedTranslationMsgPayload()
            p.r_PM_M = sim.probe(name).tolist()
            p.rPrime_PM_M = (phi @ qdot - np.einsum("k,akl,l->a", q, h, qdot)).tolist()
            msg.write(p, nanos, self.moduleID)


def _probe_rate_terms(model, nodes):
    """Φ (3, n) and the symmetric H^a (3, n, n) of u_f = Φ q − ½ [qᵀ H^a q]_a at each node,
    read off the model's own u_f at q = ±e_k and e_k + e_l (exact: u_f is quadratic in q)."""
    n = model.n_modes
    eye = np.eye(n)
    u = lambda q: model.nodal_displacements(q)[nodes]  # noqa: E731 - (P, 3)
    plus = [u(eye[k]) for k in range(n)]
    minus = [u(-eye[k]) for k in range(n)]
    phi = np.zeros((len(nodes), 3, n))
    h = np.zeros((len(nodes), 3, n, n))
    for k in range(n):
        phi[:, :, k] = 0.5 * (plus[k] - minus[k])
        h[:, :, k, k] = -(plus[k] + minus[k])
    for k in range(n):
        for l in range(k + 1, n):
            both = u(eye[k] + eye[l])
            h[:, :, k, l] = h[:, :, l, k] = -(both - phi[:, :, k] - phi[:, :, l]) - 0.5 * (h[:, :, k, k] + h[:, :, l, l])
    return list(zip(phi, h))
