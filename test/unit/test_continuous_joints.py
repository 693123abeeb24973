"""[P7]: continuous joints, as Kinova's descriptions have them, run as they are.

The state carries a continuous joint's unwrapped angle; Pinocchio gets its (cos, sin).  The
Kinova Jaco 2 of example-robot-data (continuous joints 1, 4 and 6) must have the dynamics of
the same description with those joints made revolute, at angles past a turn, track a
reference that winds past ±π, and draw the same frames.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from afc_ros.bag.frames import Kinematics
from afc_ros.core.baselines import ComputedTorqueController
from afc_ros.core.reference import SinusoidReference
from afc_ros.core.residual import ResidualFuzzyController, ResidualParams
from afc_ros.core.urdf import UrdfArm

from support.urdfs import assert_same_dynamics, robots

KINOVA = "kinova_description/robots/kinova.urdf"
CONTINUOUS = ("j2s6s200_joint_1", "j2s6s200_joint_4", "j2s6s200_joint_6")


@pytest.fixture(scope="module")
def urdfs() -> tuple:
    """The Jaco's description as shipped, and with its continuous joints made revolute (their
    <limit> widened past any angle the tests use)."""
    text = (robots() / KINOVA).read_text()
    revolute = re.sub(r'type="continuous"', 'type="revolute"', text)
    revolute = revolute.replace('lower="-6.28318530718" upper="6.28318530718"', 'lower="-50" upper="50"')
    return text, revolute


def test_continuous_joints_are_the_revolute_dynamics_at_any_angle(urdfs):
    """M(q) and q'' at random states up to ±10 rad (past a turn either way), to 1e-10."""
    arm, revolute = UrdfArm(urdfs[0], source="kinova"), UrdfArm(urdfs[1], source="kinova, revolute")
    assert arm.continuous == CONTINUOUS and arm.n_joints == 6 and arm.model.nq == 9
    assert_same_dynamics(arm, revolute, np.random.default_rng(11), 200, rtol=1e-10, reach=10.0)
    q = np.linspace(-10.0, 10.0, 6)
    np.testing.assert_allclose(arm.gravity(q), revolute.gravity(q), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(arm.inverse_dynamics(q, q, q), revolute.inverse_dynamics(q, q, q), rtol=1e-10,
                               atol=1e-10)


def test_a_continuous_joint_has_no_position_limits_and_a_turn_of_memberships(urdfs):
    """Its limits are ∓inf, its home 0; the rule base's memberships span ±π about 0 where
    position_span is 0, the URDF's range elsewhere."""
    arm = UrdfArm(urdfs[0], source="kinova")
    low, high = arm.position_limits
    for j, name in enumerate(arm.joint_names):
        assert (low[j] == -np.inf and high[j] == np.inf) == (name in CONTINUOUS), name
    assert arm.home[0] == 0.0 and arm.home[1] == pytest.approx(0.5 * (0.820304748437 + 5.46288055874))
    law = ResidualFuzzyController(arm, [10.0] * 6, [5.0] * 6, ResidualParams(
        position_center=(0.0,) * 6, position_span=(0.0,) * 6, velocity_span=(0.0,) * 6), [-1.25, 0.0, 1.25], 0.5,
        1e-3)
    assert law.center[0] == 0.0 and law.span[0] == pytest.approx(np.pi)
    assert law.span[1] == pytest.approx(0.5 * (5.46288055874 - 0.820304748437))


def test_computed_torque_winds_a_continuous_joint_past_a_turn(urdfs):
    """Joint 1 swings ±4 rad (past ±π) while the others hold: the state carries the unwrapped
    angle (it reaches 4 rad, not 4 − 2π), tracks to 1e-4 rad at 1 kHz (the torque held over a
    period), and the closed loop is the revolute description's to 1e-9 rad."""
    offset = np.array([0.0, 3.0, 3.0, 0.0, 3.0, 0.0])
    reference = SinusoidReference(amplitude=(4.0,) + (0.0,) * 5, omega=(1.0,) * 6, phase=(0.0,) * 6,
                                  offset=tuple(offset))

    def run(urdf: str) -> np.ndarray:
        arm = UrdfArm(urdf, source="kinova")
        law = ComputedTorqueController(arm, [20.0] * 6, [10.0] * 6)
        x = np.empty(12)
        x[0::2], x[1::2] = reference.sample(0.0).q, reference.sample(0.0).dq
        states = []
        for k in range(2000):
            t = k * 1e-3
            states.append(x)
            x = arm.step(t, x, law.update(t, x, reference.sample(t)).effort, 1e-3, 2)
        return np.array(states)

    continuous, revolute = run(urdfs[0]), run(urdfs[1])
    wanted = np.array([reference.sample(k * 1e-3).q for k in range(2000)])
    assert np.max(np.abs(continuous[:, 0::2] - wanted)) < 1e-4 and np.max(continuous[:, 0]) > 3.9
    np.testing.assert_allclose(continuous, revolute, rtol=0.0, atol=1e-9)


def test_the_frames_of_a_continuous_joint_are_the_revolute_ones(urdfs):
    """/tf of the Jaco at angles past π: the continuous and the revolute descriptions give the
    same transforms (1e-12)."""
    positions = {name: 1.3 * i + 2.0 for i, name in enumerate(UrdfArm(urdfs[0]).joint_names)}
    ours, theirs = (Kinematics(text).transforms(positions, fixed=False) for text in urdfs)
    assert len(ours) == len(theirs) >= 6
    for (joint, a), (_, b) in zip(ours, theirs):
        np.testing.assert_allclose(a.homogeneous, b.homogeneous, atol=1e-12, err_msg=joint.name)
