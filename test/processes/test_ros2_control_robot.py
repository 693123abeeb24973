"""controller_node in front of a ros2_control-like robot: joint states of a larger robot by
name, and a reference from an ordinary (volatile) publisher that sends positions only.

The controller runs as the colcon-built executable in real time on wall time, as it would
beside a real robot.  The test's node plays the robot's joint_state_broadcaster (six joints,
ours in the middle, the arm at rest at q = 0) and a planner that publishes a set point as
joint_trajectory_controller accepts it: volatile QoS, header stamp 0 ("start now"), points
with positions only.  With the arm at rest and a constant set point, the law's filtered
error is κ = e' + Λ e = Λ q_d [C2], whenever the trajectory started: the test reads κ from
the controller's ~/state.
"""

from __future__ import annotations

import math

import pytest
from builtin_interfaces.msg import Duration
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from afc_ros.nodes import qos
from afc_ros.protocol.messages import LabelledArray

from support import RosProbe

ROBOT_JOINTS = ["base", "shoulder", "joint1", "joint2", "wrist", "gripper"]
SET_POINT = (0.2, -0.1)  # joint1, joint2 [rad]
LAMBDA = 30.0  # paper_b.yaml's lambda_gains


class Robot(RosProbe):
    """joint_state_broadcaster of a six-joint robot at rest, and a volatile planner."""

    def __init__(self, domain_id: int) -> None:
        super().__init__(domain_id, "robot")
        self.commands: list = []
        self.kappa: list = []
        self.states = self.node.create_publisher(JointState, "/joint_states", qos.STATE)
        self.planner = self.node.create_publisher(JointTrajectory, "/reference", QoSProfile(depth=10))  # volatile
        self.node.create_subscription(Float64MultiArray, "/effort_controller/commands",
                                      lambda m: self.commands.append(tuple(m.data)), qos.inbound(qos.COMMAND))
        self.node.create_subscription(Float64MultiArray, "/controller_node/state", self._on_internals,
                                      qos.inbound(qos.STATE))
        self.node.create_timer(0.005, self._publish_state)
        self.node.create_timer(0.5, self._publish_set_point)

    def _publish_state(self) -> None:
        msg = JointState(name=ROBOT_JOINTS, position=[0.0] * 6, velocity=[0.0, 0.0, 0.0, 0.0, 0.0, math.nan],
                         effort=[0.0] * 6)
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self.states.publish(msg)

    def _publish_set_point(self) -> None:
        """Stamp 0: from now on, 2 s of the set point, as positions only (JTC's convention)."""
        msg = JointTrajectory(joint_names=["joint2", "joint1"])  # any order
        msg.points = [JointTrajectoryPoint(positions=[SET_POINT[1], SET_POINT[0]],
                                           time_from_start=Duration(sec=0, nanosec=k * 100_000_000))
                      for k in range(20)]
        self.planner.publish(msg)

    def _on_internals(self, msg: Float64MultiArray) -> None:
        values = LabelledArray.parse(msg)
        self.kappa.append((values["kappa.0"], values["kappa.1"]))


@pytest.fixture
def robot(domain):
    probe = Robot(int(domain["ROS_DOMAIN_ID"]))
    yield probe
    probe.close()


@pytest.mark.parametrize("law", ["afc", "pd"])
def test_the_controller_drives_a_larger_robot_from_a_volatile_positions_only_reference(domain, processes, robot,
                                                                                       law):
    processes.start(domain, "controller_node", "-p", "mode:=realtime",
                    "-p", "use_sim_time:=false",  # a robot's wall time
                    "-p", f"controller_type:={law}", "-p", "state_publish_rate:=100.0")
    robot.wait(lambda: len(robot.kappa) >= 50,
               lambda: "50 updates from the planner's set point\n" + processes.output("controller_node"))
    for kappa in robot.kappa[-20:]:  # κ = Λ (q_d − q) with the arm at rest
        assert kappa == pytest.approx((LAMBDA * SET_POINT[0], LAMBDA * SET_POINT[1]), abs=1e-9)
    assert all(len(u) == 2 and all(math.isfinite(v) for v in u) for u in robot.commands)
    assert any(u != (0.0, 0.0) for u in robot.commands)
    log = processes.output("controller_node")
    assert "also subscribed reliable/volatile" in log and "rejected" not in log
