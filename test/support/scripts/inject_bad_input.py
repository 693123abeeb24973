"""Test helper process: throw malformed messages at a running pipeline, then report what was sent.

``python inject_bad_input.py ROUNDS``: waits until /joint_states shows the loop running
(t >= 0.3 s), then sends ROUNDS rounds, 20 ms apart, of every malformed kind on
/joint_states, /reference and /effort_controller/commands (with the QoS the nodes use), and a
well-formed state stamped t = 0 (a stamp going backwards).  Prints ``ready`` once its node
exists (the test starts the pipeline then, whatever this process's start-up took), and the
counts as JSON at the end.
"""

from __future__ import annotations

import json
import math
import sys
import time

import rclpy
from builtin_interfaces.msg import Duration
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from afc_ros.nodes import qos
from afc_ros.protocol.outgoing import ns_to_stamp
from running_loop import wait_for_loop

J = ["joint1", "joint2"]


def states(t_ns: int) -> dict:
    def js(name=J, position=(0.1, 0.2), velocity=(0.0, 0.0)):
        m = JointState(name=list(name), position=list(position), velocity=list(velocity), effort=[0.0] * len(name))
        m.header.stamp = ns_to_stamp(t_ns)
        return m
    return {
        "non-finite state": js(position=(math.nan, 0.0)),
        "non-finite velocity": js(velocity=(math.inf, 0.0)),
        "array lengths differ from the names": js(position=(0.1,)),
        "missing velocity": js(velocity=()),
        "missing joint joint2": js(name=("joint1", "elbow")),
        "duplicate joint names": js(name=("joint1", "joint1")),
    }


def references() -> dict:
    def traj(names=J, positions=(0.0, 0.0), velocities=(0.0, 0.0), accelerations=(0.0, 0.0)):
        m = JointTrajectory(joint_names=list(names))
        m.points = [JointTrajectoryPoint(positions=list(positions), velocities=list(velocities),
                                         accelerations=list(accelerations), time_from_start=Duration())]
        return m
    return {
        "non-finite reference": traj(positions=(math.nan, 0.0)),
        "wrong number of joints": traj(names=("joint1",), positions=(0.0,), velocities=(0.0,), accelerations=(0.0,)),
        "accelerations without velocities": traj(velocities=()),
        "no points": JointTrajectory(joint_names=list(J)),
    }


def main() -> int:
    rounds = int(sys.argv[1])
    rclpy.init()
    node = rclpy.create_node("injector")
    js_pub = node.create_publisher(JointState, "/joint_states", qos.STATE)
    ref_pub = node.create_publisher(JointTrajectory, "/reference", qos.REFERENCE)
    cmd_pub = node.create_publisher(Float64MultiArray, "/effort_controller/commands", qos.COMMAND)
    latest = wait_for_loop(node)
    if latest is None:
        return 1
    sent = {"joint_states": 0, "reference": 0, "command": 0, "backwards": 0, "oversized": 0}
    for r in range(rounds):
        for msg in states(latest() + 10**12).values():  # stamps far ahead: only the shape is wrong
            js_pub.publish(msg)
            sent["joint_states"] += 1
        for msg in references().values():
            ref_pub.publish(msg)
            sent["reference"] += 1
        for data in ([math.nan, 0.0], [0.0, math.inf], [1.0], [1.0, 2.0, 3.0]):
            cmd_pub.publish(Float64MultiArray(data=data))
            sent["command"] += 1
        back = JointState(name=list(J), position=[9.0, 9.0], velocity=[9.0, 9.0], effort=[0.0, 0.0])
        back.header.stamp = ns_to_stamp(0)  # well-formed, but from the past: must not be answered
        js_pub.publish(back)
        sent["backwards"] += 1
        if r % 10 == 0:
            big = JointState(name=list(J), position=[0.0] * 1_000_000, velocity=[0.0, 0.0])
            js_pub.publish(big)
            cmd_pub.publish(Float64MultiArray(data=[0.0] * 1_000_000))
            sent["oversized"] += 2
        rclpy.spin_once(node, timeout_sec=0.0)
        time.sleep(0.02)
    time.sleep(0.5)
    print(json.dumps(sent), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
