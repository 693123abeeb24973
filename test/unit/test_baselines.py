"""Computed torque [C5] and the matched PD of THEORY §2."""

from __future__ import annotations

import math

import numpy as np
import pytest

from afc_ros.core.arm import TwoLinkArm
from afc_ros.core.baselines import ComputedTorqueController, PdController
from afc_ros.core.plant import Plant
from afc_ros.core.reference import SinusoidReference
from afc_ros.core.simulate import simulate
from afc_ros.core.tracking import tracking_errors

LAM, K0 = (30.0, 30.0), (5.0, 5.0)


def test_computed_torque_on_the_exact_model_gives_exponential_kappa():
    """[C5] ⇒ κ' = −K0 κ, so κ(t) = κ(0) e^{−K0 t} (eq. 17 without its spurious minus)."""
    arm = TwoLinkArm()
    ref = SinusoidReference((1.0, 1.0), (1.0, 1.0), (0.0, 0.0), (0.0, 0.0))
    r = simulate(Plant(TwoLinkArm(), 1e-3, 10), ComputedTorqueController(arm, LAM, K0), ref,
                 np.array([0.5, 0.0, 0.25, 0.0]), 1.0, 1e-3)
    kappa = np.array(r.internals["kappa"])
    predicted = kappa[0] * np.exp(-5.0 * r.t)[:, None]
    # The zero-order hold over 1 ms delays the law by about half a period: 0.3 % of κ(0).
    assert np.abs(kappa - predicted).max() < 5e-3 * np.abs(kappa[0]).max()
    assert kappa[0] == pytest.approx((1.0 - 30 * 0.5, 1.0 - 30 * 0.25))  # κ(0) = e'(0) + Λ e(0)


def test_pd_gains_are_the_linearised_computed_torque_gains():
    """Kp = M(0) K0 Λ, Kd = M(0)(K0 + Λ), checked with unequal gains so the product order matters."""
    arm = TwoLinkArm()
    lam, k0 = (30.0, 20.0), (5.0, 3.0)
    pd = PdController(arm, lam, k0)
    m0 = arm.mass_matrix((0.0, 0.0))
    np.testing.assert_allclose(pd.kp, m0 @ np.diag(k0) @ np.diag(lam))
    np.testing.assert_allclose(pd.kd, m0 @ (np.diag(k0) + np.diag(lam)))
    assert not np.allclose(pd.kp, np.diag(k0) @ np.diag(lam) @ m0)
    ref = SinusoidReference((1.0, 1.0), (1.0, 1.0), (0.0, 0.0), (0.0, 0.0)).sample(0.4)
    x = (0.1, 0.2, -0.3, 0.4)
    e, de, _, _ = tracking_errors(x, ref, lam)
    np.testing.assert_allclose(pd.update(0.4, x, ref).effort, pd.kp @ e + pd.kd @ de)


def test_computed_torque_at_q2_zero_at_rest_equals_pd():
    """With q2 = 0, q' = 0 and no reference acceleration the model terms vanish: CT = PD."""
    arm = TwoLinkArm()
    ref = SinusoidReference((0.0, 0.0), (1.0, 1.0), (0.0, 0.0), (0.3, 0.0)).sample(0.0)
    x = (0.0, 0.0, 0.0, 0.0)
    ct = ComputedTorqueController(arm, LAM, K0).update(0.0, x, ref).effort
    pd = PdController(arm, LAM, K0).update(0.0, x, ref).effort
    np.testing.assert_allclose(ct, pd, rtol=1e-12)
    assert math.isfinite(ct[0])
