"""Disturbance models and the payload change (THEORY §7, last bullet)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from afc_ros.core.arm import TwoLinkArm
from afc_ros.core.disturbance import Friction, RandomTorqueNoise, SinusoidalTorque, SumOfDisturbances
from afc_ros.core.plant import PayloadChange, Plant


def test_case_b_torque_is_the_theory_signal():
    d = SinusoidalTorque((2.0, 1.0), (5.0, 2.5), 2.0)
    for t in (0.0, 0.3, 1.7, 12.0):
        assert d(t, (0, 0), (0, 0)) == pytest.approx((2 + 5 * math.sin(2 * t), 1 + 2.5 * math.sin(2 * t)))


def test_friction_opposes_motion_and_is_smooth_through_zero():
    f = Friction((0.5, 0.2), (0.3, 0.1), smoothing=0.01)
    assert f(0, (0, 0), (2.0, -1.0)) == pytest.approx((-(1.0 + 0.3), 0.2 + 0.1), rel=1e-6)
    assert f(0, (0, 0), (0.0, 0.0)) == (0.0, 0.0)
    # Continuous at zero velocity: a sign() model would jump by 2 * coulomb here.
    a, b = f(0, (0, 0), (1e-6, 0))[0], f(0, (0, 0), (-1e-6, 0))[0]
    assert abs(a - b) < 1e-3


def test_noise_is_seeded_and_independent_of_query_order():
    times = np.linspace(0.0, 3.0, 997)
    a = RandomTorqueNoise((1.0, 2.0), sample_period=0.01, seed=7)
    b = RandomTorqueNoise((1.0, 2.0), sample_period=0.01, seed=7)
    forward = [a(t, (0, 0), (0, 0)) for t in times]
    backward = [b(t, (0, 0), (0, 0)) for t in times[::-1]][::-1]
    assert forward == backward
    other = RandomTorqueNoise((1.0, 2.0), sample_period=0.01, seed=8)
    assert forward != [other(t, (0, 0), (0, 0)) for t in times]
    v = np.array([a(t, (0, 0), (0, 0)) for t in np.arange(0, 200, 0.01)])
    assert v.std(axis=0) == pytest.approx((1.0, 2.0), rel=0.05)


def test_noise_is_continuous_in_time():
    n = RandomTorqueNoise((1.0, 1.0), sample_period=0.01, seed=0)
    t = 0.05
    assert abs(n(t - 1e-9, (0, 0), (0, 0))[0] - n(t + 1e-9, (0, 0), (0, 0))[0]) < 1e-5


def test_sum_adds_parts():
    s = SumOfDisturbances((SinusoidalTorque((1.0, 2.0), (0.0, 0.0), 1.0), Friction((1.0, 1.0), (0.0, 0.0))))
    assert s(0.0, (0, 0), (1.0, 0.5)) == pytest.approx((0.0, 1.5))


def test_payload_change_switches_link_2_at_tc():
    plant = Plant(TwoLinkArm(), 1e-3, 10, payload=PayloadChange(time=0.5, mass=5.0, inertia=0.4))
    assert plant.arm_at(0.499).params.me == 3.0
    assert plant.arm_at(0.5).params.me == 5.0 and plant.arm_at(0.5).params.ie == 0.4
    x, u = np.array([0.1, 0.0, 0.2, 0.0]), (1.0, 1.0)
    nominal = Plant(TwoLinkArm(), 1e-3, 10)
    np.testing.assert_array_equal(plant.step(0.2, x, u), nominal.step(0.2, x, u))
    # After t_c the heavier link accelerates less under the same torque.
    assert abs(plant.step(0.6, x, u)[3]) < abs(nominal.step(0.6, x, u)[3])
