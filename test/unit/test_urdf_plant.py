"""The plant from a URDF: its configuration, its held joints, its payload at a
frame, its limits and joint friction from the URDF, and the paper's arm described both ways."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from afc_ros.configuration.build import build_arm, build_controller, build_plant, robot_description
from afc_ros.configuration.checks import make_config, validate
from afc_ros.core.arm import ArmParams, TwoLinkArm
from afc_ros.core.disturbance import Friction, SumOfDisturbances
from afc_ros.core.simulate import simulate
from afc_ros.core.urdf import UrdfArm
from afc_ros.errors import ParameterError

from support import CONFIG
from support.urdfs import assert_same_dynamics, inertial_only, robots

PAPER = "package://afc_ros/config/urdf/paper_two_link.urdf"
UR5 = "package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
PANDA = "package://example-robot-data/robots/panda_description/urdf/panda.urdf"
PANDA_ARM = tuple(f"panda_joint{i}" for i in range(1, 8))
UR5_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
              "wrist_3_joint")
FINGERS = "panda_finger_joint1=0.03, panda_finger_joint2=0.03"


def description(config) -> str:
    return robot_description(config.robot, config.arm, config.NODE)


def plant_config(**values):
    """plant_node's configuration from ``values``; the per-joint arrays not given are zeros."""
    m = len(values.get("joint_names", "ab"))
    sized = {name: [0.0] * m for name in ("initial_positions", "initial_velocities", "effort_limit")}
    return make_config("plant_node", validate("plant_node", {**sized, **values}, "test"))


def six(value: float) -> list:
    return [value] * 6


def test_the_two_link_arm_describes_itself_as_a_urdf_with_its_own_dynamics():
    """TwoLinkArm.to_urdf (what plant_node publishes on robot_description) for arms other than
    the paper's: Pinocchio on that URDF has the closed form's M(q) and q''."""
    rng = np.random.default_rng(11)
    for _ in range(5):
        params = ArmParams(*rng.uniform(0.2, 3.0, 7), de=float(rng.uniform(-1.0, 1.0)))
        closed, urdf = TwoLinkArm(params), UrdfArm(TwoLinkArm(params).to_urdf())
        assert_same_dynamics(urdf, closed, rng, 50, rtol=1e-10)


@pytest.mark.slow
def test_the_paper_urdf_plant_from_its_parameters_follows_the_closed_form_run(paper):
    """The plant built from urdf_file (package://, the shipped URDF) with case (b)'s torque
    disturbance, fed the applied torques of a whole closed-form closed-loop run: the same
    state at every tick of the 20 s (1e-9)."""
    scenario = paper["b"]
    closed_config = replace(scenario.plant, implementation="reference")
    closed = build_plant(closed_config)
    result = simulate(closed, build_controller(scenario.controller), scenario.reference.shape, closed_config.x0,
                      20.0, scenario.control_period)
    urdf_config = replace(closed_config, robot=replace(closed_config.robot, urdf_file=PAPER))
    plant = build_plant(urdf_config)
    assert isinstance(plant.nominal_arm, UrdfArm) and not result.diverged
    x, worst = urdf_config.x0, 0.0
    for k in range(len(result.t) - 1):
        x = plant.step(result.t[k], x, result.u[k])
        worst = max(worst, float(np.max(np.abs(x - result.x[k + 1]))))
    assert worst < 1e-9, worst


def test_a_panda_with_its_fingers_held_is_the_seven_joint_arm_of_the_full_model():
    """held_joints locks the fingers (Pinocchio's reduced model): the arm's joints are the
    seven, and M(q) and g(q) are the full model's seven-joint block at the held positions."""
    config = plant_config(urdf_file=PANDA, joint_names=list(PANDA_ARM), held_joints=FINGERS)
    arm = build_arm(config.robot, config.arm, config.joint_names, config.NODE)
    assert arm.joint_names == PANDA_ARM and arm.n_joints == 7 and arm.held == {"panda_finger_joint1": 0.03,
                                                                               "panda_finger_joint2": 0.03}
    full = UrdfArm(inertial_only((robots() / "panda_description/urdf/panda.urdf").read_text()))
    rng = np.random.default_rng(5)
    low, high = arm.position_limits
    for _ in range(50):
        q = rng.uniform(low, high)
        q_full = np.concatenate((q, [0.03, 0.03]))
        np.testing.assert_allclose(arm.mass_matrix(q), full.mass_matrix(q_full)[:7, :7], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(arm.gravity(q), full.gravity(q_full)[:7], rtol=1e-12, atol=1e-12)


def test_a_payload_at_a_frame_weighs_as_a_point_mass_there():
    """The UR5 with 2 kg at tool0: the extra gravity torque is J(q)ᵀ m g of a point mass at
    that frame's origin (its Jacobian from the unloaded model), and nothing changes before the
    payload's time."""
    config = plant_config(urdf_file=UR5, joint_names=list(UR5_JOINTS), **{
                              "disturbance.payload.enabled": True, "disturbance.payload.time": 1.0,
                              "disturbance.payload.mass": 2.0, "disturbance.payload.inertia": 1e-3,
                              "disturbance.payload.frame": "tool0"})
    plant = build_plant(config)
    empty, loaded = plant.arm_at(0.999), plant.arm_at(1.0)
    assert empty is plant.nominal_arm and loaded is plant.loaded_arm
    model, data = empty.model, empty.model.createData()
    frame = model.getFrameId("tool0")
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = rng.uniform(-3.0, 3.0, 6)
        jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        expected = -jacobian.T @ (2.0 * np.asarray(config.robot.gravity))
        np.testing.assert_allclose(loaded.gravity(q) - empty.gravity(q), expected, rtol=1e-10, atol=1e-10)


def test_limits_and_joint_friction_come_from_the_urdf_unless_given():
    """effort_limit 0 takes the URDF's <limit effort>; a value given wins. The Panda's
    <dynamics damping> becomes a viscous Friction of the plant's arm, integrated implicitly
    there ([P6]; ABA leaves it out), not one of the disturbances RK4 evaluates."""
    base = dict(urdf_file=UR5, joint_names=list(UR5_JOINTS))
    assert build_plant(plant_config(**base)).effort_limit == (150.0,) * 3 + (28.0,) * 3
    assert build_plant(plant_config(**base, effort_limit=[10.0] + six(0.0)[1:])).effort_limit[:2] == (10.0, 150.0)
    ur5 = build_plant(plant_config(**base))
    assert ur5.disturbance is None and ur5.nominal_arm.friction == ()  # the UR5's URDF has no joint friction

    torque = {"disturbance.torque.enabled": True, "disturbance.torque.bias": [1.0] * 7,
              "disturbance.torque.amplitude": [0.0] * 7}
    panda = build_plant(plant_config(urdf_file=PANDA, joint_names=list(PANDA_ARM), held_joints=FINGERS, **torque,
                                     initial_positions=[0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0]))  # inside its limits
    assert not isinstance(panda.disturbance, (SumOfDisturbances, Friction))  # the torque alone
    assert panda.disturbance(0.0, (0.0,) * 7, (2.0,) * 7) == pytest.approx((1.0,) * 7)
    (friction,) = panda.nominal_arm.friction
    assert isinstance(friction, Friction) and friction.viscous == (0.003,) * 7
    assert friction.torque(np.full(7, 2.0)) == pytest.approx(np.full(7, -0.006))


def test_the_description_a_plant_publishes():
    """robot_description: the text given, the file's, or the two-link arm's own URDF."""
    assert description(plant_config(robot_description="<robot name='x'/>")) == "<robot name='x'/>"
    assert "ur5" in description(plant_config(urdf_file=UR5, joint_names=list(UR5_JOINTS)))
    own = description(plant_config(**{"arm.me": 4.5}))
    assert UrdfArm(own).mass_matrix((0.0, 0.3)) == pytest.approx(TwoLinkArm(ArmParams(me=4.5)).mass_matrix((0.0, 0.3)))


@pytest.mark.parametrize("values, message", [
    (dict(urdf_file=UR5, joint_names=["shoulder_pan_joint", "elbow_joint"], initial_positions=[0.0, 0.0]),
     r"plant_node\.joint_names: must be the URDF's movable joints that are not held, in its order: "
     r"\['shoulder_pan_joint', 'shoulder_lift_joint'"),
    (dict(urdf_file="package://afc_ros/config/urdf/missing.urdf"),
     r"plant_node\.urdf_file: package://afc_ros/config/urdf/missing\.urdf: not found"),
    (dict(robot_description="<robot", urdf_file=UR5), r"robot_description: give the URDF as text or as urdf_file"),
    (dict(robot_description="<robot name='x'><link name='a'/></robot>"),
     r"plant_node\.robot_description: robot_description: no movable joint"),
    (dict(joint_names=["a", "b", "c"]), r"joint_names: the two-link arm .* has 2 joints, got 3"),
    (dict(urdf_file=PANDA, joint_names=list(PANDA_ARM), held_joints="panda_finger_joint1:0.03"),
     r"held_joints: 'panda_finger_joint1:0\.03' is not 'name=position'"),
    (dict(urdf_file=PANDA, joint_names=list(PANDA_ARM), held_joints="panda_thumb=0.0"),
     r"no movable joint panda_thumb to hold; its movable joints are panda_joint1, .* panda_finger_joint2"),
    (dict(held_joints="joint2=0.0"), r"held_joints: only a URDF arm holds joints"),
    (dict(urdf_file=UR5, joint_names=list(UR5_JOINTS), **{"disturbance.payload.enabled": True}),
     r"disturbance\.payload\.frame: a URDF arm carries its payload at a frame: name one"),
    (dict(urdf_file=UR5, joint_names=list(UR5_JOINTS), **{"disturbance.payload.enabled": True,
                                                          "disturbance.payload.frame": "hand"}),
     r"plant_node\.disturbance\.payload\.frame: .*no frame 'hand' to carry the payload \(its links: .*tool0"),
])
def test_an_arm_it_cannot_build_is_refused_naming_the_parameter(values, message):
    with pytest.raises(ParameterError, match=message):
        build_plant(plant_config(**values))


def test_per_joint_arrays_of_a_switched_off_group_are_not_sized():
    """A six-joint plant keeps the torque disturbance's two-entry defaults while it is off;
    switched on, they must have six."""
    base = dict(urdf_file=UR5, joint_names=list(UR5_JOINTS))
    assert plant_config(**base).torque is None
    with pytest.raises(ParameterError, match=r"plant_node\.disturbance\.torque\.bias: needs 6 entries"):
        plant_config(**base, **{"disturbance.torque.enabled": True})


def test_the_shipped_paper_urdf_is_the_two_link_arms_own():
    """config/urdf/paper_two_link.urdf below its comment is TwoLinkArm().to_urdf(): the file a
    user reads is what plant_node publishes for the paper's arm."""
    text = (CONFIG / "urdf" / "paper_two_link.urdf").read_text()
    own = TwoLinkArm().to_urdf()
    assert text[text.index("<robot"):] == own[own.index("<robot"):]
