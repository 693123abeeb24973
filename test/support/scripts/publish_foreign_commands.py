"""Test helper process: a second, foreign commander on the arm's command topic.

``python publish_foreign_commands.py SECONDS``: prints ``ready`` once its node exists, waits
until /joint_states shows the loop running (t >= 0.3 s: it joins a running arm, whose plant
locked onto the controller it found alone at the start), then publishes well-formed, large
effort commands ([500, -500] N m) every 5 ms for SECONDS of wall time on
/effort_controller/commands, with the QoS a controller uses, and prints how many it sent.
"""

from __future__ import annotations

import sys
import time

import rclpy
from std_msgs.msg import Float64MultiArray

from afc_ros.nodes import qos
from running_loop import wait_for_loop

NAME = "foreign_commander"


def main() -> int:
    seconds = float(sys.argv[1])
    rclpy.init()
    node = rclpy.create_node(NAME)
    if wait_for_loop(node) is None:
        return 1
    pub = node.create_publisher(Float64MultiArray, "/effort_controller/commands", qos.COMMAND)
    sent, end = 0, time.monotonic() + seconds
    while time.monotonic() < end:
        pub.publish(Float64MultiArray(data=[500.0, -500.0]))
        sent += 1
        rclpy.spin_once(node, timeout_sec=0.005)
    pub.wait_for_all_acked(rclpy.duration.Duration(seconds=5.0))
    print(sent, flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
