"""The compiled dynamics of a URDF arm's tree (afc_ros.core.tree, kernels/tree.py) against
Pinocchio, the reference: inverse dynamics (RNEA), the per-joint law's model terms
M a + C(q, v) w + g with Pinocchio's Coriolis matrix (the factorisation whose Ṁ − 2C is skew),
the mass matrix (CRBA), gravity and forward dynamics, to 1e-10 relative at random states, for
the arms the project ships or names.

The arms cover what the tree must take: revolute joints about every axis (UR, Panda, SO-101,
xArm7, Z1), continuous joints as their angle (Kinova, [P7]), prismatic joints (the Panda's
fingers when they move), held joints (the Panda's fingers held: a reduced model), fixed links
merged by the parser (every arm's flanges and tools), a payload at a frame, the planar arms of
config/urdf/ and gravity in any direction.
"""

from __future__ import annotations

import numpy as np
import pytest

from afc_ros.core.tree import KinematicTree
from afc_ros.core.urdf import UrdfArm

from support import CONFIG
from support.urdfs import robots, turntable

FINGERS = {"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.03}

ARMS = {
    "ur3": ("ur_description/urdf/ur3_robot.urdf", None),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", None),
    "panda, fingers held": ("panda_description/urdf/panda.urdf", FINGERS),
    "panda, fingers moving (prismatic)": ("panda_description/urdf/panda.urdf", None),
    "so101": ("so_arm_description/urdf/so101.urdf", None),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", None),
    "z1": ("z1_description/urdf/z1.urdf", None),
    "kinova (continuous joints)": ("kinova_description/robots/kinova.urdf", None),
    "double pendulum (continuous)": ("double_pendulum_description/urdf/double_pendulum_continuous.urdf", None),
}


def arm_of(name: str) -> UrdfArm:
    path, held = ARMS[name]
    return UrdfArm.from_file(robots() / path, held=held)


def agree(arm: UrdfArm, samples: int = 200, seed: int = 7) -> None:
    """RNEA, CRBA, g and forward dynamics equal at ``samples`` random states: positions over
    ±3 (rad or m, inside a prismatic joint's few centimetres), velocities and accelerations
    over ±3 /s, /s²; relative to the largest entry of Pinocchio's result."""
    tree = KinematicTree(arm.model)
    rng = np.random.default_rng(seed)
    low, high = (np.asarray(v) for v in arm.position_limits)
    short = np.isfinite(low) & np.isfinite(high) & (high - low < 1.0)  # a prismatic joint's range
    low, high = np.where(short, low, -3.0), np.where(short, high, 3.0)
    for _ in range(samples):
        q = rng.uniform(low, high)
        dq, ddq, dq_r = rng.uniform(-3.0, 3.0, (3, arm.n_joints))
        tau = arm.inverse_dynamics(q, dq, ddq)
        model_terms = arm.mass_matrix(q) @ ddq + arm.coriolis_matrix(q, dq) @ dq_r + arm.gravity(q)
        checks = [("rnea", tau, tree.inverse_dynamics(q, dq, ddq)),
                  ("M a + C(q, v) w + g", model_terms, tree.reference_dynamics(q, dq, dq_r, ddq)),
                  ("crba", arm.mass_matrix(q), tree.mass_matrix(q)),
                  ("gravity", arm.gravity(q), tree.gravity_torque(q)),
                  ("aba", arm.forward_dynamics(q, dq, tau), tree.forward_dynamics(q, dq, tau))]
        for what, theirs, ours in checks:
            scale = max(float(np.max(np.abs(theirs))), 1e-12)
            assert float(np.max(np.abs(ours - theirs))) <= 1e-10 * scale, (what, q, dq)


@pytest.mark.parametrize("name", list(ARMS))
def test_the_compiled_tree_is_pinocchio_on_every_arm(name):
    agree(arm_of(name))


def test_a_payload_gravity_sideways_and_the_planar_arms():
    """UR5 holding 3 kg at tool0, with gravity along +x (a wall-mounted base); the paper's
    two-link and the three-link planar arm of config/urdf/."""
    ur5 = UrdfArm.from_file(robots() / ARMS["ur5"][0], gravity=(9.81, 0.0, 0.0)).with_payload("tool0", 3.0, 0.01)
    agree(ur5, samples=100)
    for urdf in ("paper_two_link.urdf", "planar3.urdf"):
        agree(UrdfArm.from_file(CONFIG / "urdf" / urdf), samples=100)


def test_one_joint_and_a_body_without_inertia():
    """A one-joint arm (the smallest tree: every scratch array 1 × 1) agrees; a joint whose body
    has no inertia about its axis is refused by the solve (ValueError), not turned into a
    number."""
    agree(turntable(0.02), samples=50)
    with pytest.raises(ValueError, match="not positive definite"):
        KinematicTree(turntable(0.0).model).forward_dynamics([0.0], [0.0], [1.0])


def test_the_tree_reads_the_joints_pinocchio_has():
    """One entry per movable joint, in Pinocchio's order, parents before children; a held
    joint is not in it; the fingers are prismatic along y."""
    held, free = arm_of("panda, fingers held"), arm_of("panda, fingers moving (prismatic)")
    assert KinematicTree(held.model).n_joints == 7
    tree = KinematicTree(free.model)
    assert tree.n_joints == 9 and list(tree.parent[:7]) == [-1, 0, 1, 2, 3, 4, 5]
    assert list(tree.kind) == [0] * 7 + [1, 1]
    assert np.all(tree.parent < np.arange(9))
