"""Model-based baselines behind the same ``update`` interface as the adaptive law (THEORY §2).

* ``ct``: computed torque [C5] with a model of the arm: the limit a model-free law aims for
  (exact when the model equals the plant; it knows nothing of disturbances).
* ``pd``: the same gains linearised at the model's home pose q_h with no model terms but
  gravity, ``u = Kp e + Kd e' + g(q)``, ``Kp = M(q_h) K0 Λ``, ``Kd = M(q_h) (K0 + Λ)``; q_h = 0
  on the paper's arm (which has no gravity: there it is the plain PD), the middle of the joint
  limits on a URDF arm (a Panda's q = 0 is outside its elbow's limits).  ``coupled`` false
  keeps only the diagonal of M(q_h): independent-joint PD, as the servo drives of a real arm
  run it (the full M(q_h) K0 Λ, not even symmetric, couples the joints of a 7-joint arm into a
  1 rad error); the paper's arm keeps THEORY §2's coupled gains.

The model is any arm with ``mass_matrix``, ``inverse_dynamics`` and ``gravity``: the paper's
closed-form arm (core/arm.py) or an arm from its URDF (core/urdf.py).
"""

from __future__ import annotations

from typing import Optional, Protocol, Sequence

import numpy as np

from .reference import ReferenceSample
from .safety import saturate
from .tracking import ControlOutput, tracking_errors


class ArmModel(Protocol):
    """What a model-based law asks of its model of the arm."""

    n_joints: int
    home: Sequence[float]  # where pd's gains are matched

    def mass_matrix(self, q: Sequence[float]) -> np.ndarray: ...

    def inverse_dynamics(self, q: Sequence[float], dq: Sequence[float], ddq: Sequence[float]) -> np.ndarray: ...

    def gravity(self, q: Sequence[float]) -> np.ndarray: ...


class ComputedTorqueController:
    """[C5]: ``u* = M (q_d'' + (Λ+K0) e' + K0 Λ e) + C q'`` ⇒ κ' = −K0 κ on the model."""

    def __init__(self, model: ArmModel, lam: Sequence[float], k0: Sequence[float],
                 effort_limit: Optional[Sequence[float]] = None) -> None:
        self.model = model
        self.effort_limit = effort_limit
        self.n_joints = model.n_joints
        self._lam = np.asarray(lam, dtype=float)
        self._k0 = np.asarray(k0, dtype=float)

    def reset(self) -> None:
        """Stateless."""

    def forget_command(self) -> None:
        """Nothing: no command of the tick before is kept."""

    def update(self, t: float, x: np.ndarray, ref: ReferenceSample, record: bool = True) -> ControlOutput:
        e, de, kappa, _ = (np.asarray(v) for v in tracking_errors(x, ref, self._lam))
        q, dq = np.asarray(x[0::2], dtype=float), np.asarray(x[1::2], dtype=float)
        v = np.asarray(ref.ddq) + (self._lam + self._k0) * de + self._k0 * self._lam * e
        u = self.model.inverse_dynamics(q, dq, v)  # M v + C q' (+ g)
        u, saturated = saturate(u.tolist(), self.effort_limit)
        return ControlOutput(u, {"kappa": tuple(kappa.tolist()), "saturated": float(saturated)})


class PdController:
    """THEORY §2 PD baseline: gains matched at the model's home pose, no model terms but gravity."""

    def __init__(self, model: ArmModel, lam: Sequence[float], k0: Sequence[float],
                 effort_limit: Optional[Sequence[float]] = None, coupled: bool = True) -> None:
        self.model = model
        self.n_joints = model.n_joints
        self.effort_limit = effort_limit
        lam_m, k0_m = np.diag(np.asarray(lam, float)), np.diag(np.asarray(k0, float))
        m0 = model.mass_matrix(model.home)
        if not coupled:
            m0 = np.diag(np.diag(m0))
        self.kp = m0 @ k0_m @ lam_m
        self.kd = m0 @ (k0_m + lam_m)
        self._lam = np.asarray(lam, dtype=float)

    def reset(self) -> None:
        """Stateless."""

    def forget_command(self) -> None:
        """Nothing: no command of the tick before is kept."""

    def update(self, t: float, x: np.ndarray, ref: ReferenceSample, record: bool = True) -> ControlOutput:
        e, de, kappa, _ = tracking_errors(x, ref, self._lam)
        u = self.kp @ np.asarray(e) + self.kd @ np.asarray(de) + self.model.gravity(x[0::2])
        u, saturated = saturate(u.tolist(), self.effort_limit)
        return ControlOutput(u, {"kappa": kappa, "saturated": float(saturated)})
