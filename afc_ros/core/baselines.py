"""Model-based baselines behind the same ``update`` interface as the adaptive law (THEORY §2).

* ``ct``: computed torque [C5] with a model of the arm: the limit a model-free law aims for
  (exact when the model equals the plant; it knows nothing of disturbances).
* ``pd``: the same gains linearised at q2 = 0 with no model terms,
  ``u = Kp e + Kd e'``, ``Kp = M(0) K0 Λ``, ``Kd = M(0) (K0 + Λ)``.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from .arm import TwoLinkArm
from .reference import ReferenceSample
from .safety import saturate
from .tracking import ControlOutput, tracking_errors


class ComputedTorqueController:
    """[C5]: ``u* = M (q_d'' + (Λ+K0) e' + K0 Λ e) + C q'`` ⇒ κ' = −K0 κ on the model."""

    def __init__(self, model: TwoLinkArm, lam: Sequence[float], k0: Sequence[float],
                 effort_limit: Optional[Sequence[float]] = None) -> None:
        self.model = model
        self.effort_limit = effort_limit
        self.n_joints = model.n_joints
        self._lam = np.asarray(lam, dtype=float)
        self._k0 = np.asarray(k0, dtype=float)

    def reset(self) -> None:
        """Stateless."""

    def update(self, t: float, x: np.ndarray, ref: ReferenceSample, record: bool = True) -> ControlOutput:
        e, de, kappa, _ = (np.asarray(v) for v in tracking_errors(x, ref, self._lam))
        q, dq = np.asarray(x[0::2], dtype=float), np.asarray(x[1::2], dtype=float)
        v = np.asarray(ref.ddq) + (self._lam + self._k0) * de + self._k0 * self._lam * e
        u = self.model.mass_matrix(q) @ v + self.model.coriolis_matrix(q, dq) @ dq
        u, saturated = saturate(u.tolist(), self.effort_limit)
        return ControlOutput(u, {"kappa": tuple(kappa.tolist()), "saturated": float(saturated)})


class PdController:
    """THEORY §2 PD baseline: matched gains at q2 = 0, no model terms."""

    def __init__(self, model: TwoLinkArm, lam: Sequence[float], k0: Sequence[float],
                 effort_limit: Optional[Sequence[float]] = None) -> None:
        self.n_joints = model.n_joints
        self.effort_limit = effort_limit
        lam_m, k0_m = np.diag(np.asarray(lam, float)), np.diag(np.asarray(k0, float))
        m0 = model.mass_matrix((0.0, 0.0))
        self.kp = m0 @ k0_m @ lam_m
        self.kd = m0 @ (k0_m + lam_m)
        self._lam = np.asarray(lam, dtype=float)

    def reset(self) -> None:
        """Stateless."""

    def update(self, t: float, x: np.ndarray, ref: ReferenceSample, record: bool = True) -> ControlOutput:
        e, de, kappa, _ = tracking_errors(x, ref, self._lam)
        u = self.kp @ np.asarray(e) + self.kd @ np.asarray(de)
        u, saturated = saturate(u.tolist(), self.effort_limit)
        return ControlOutput(u, {"kappa": kappa, "saturated": float(saturated)})
