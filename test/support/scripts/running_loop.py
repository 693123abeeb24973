"""For the test helper processes: wait until the pipeline under test is running.

``wait_for_loop(node)`` subscribes to /joint_states, prints ``ready`` (the test starts the
pipeline then, whatever this process's start-up took) and spins until a state stamped at or
after ``t_ns`` came; returns a callable giving the latest state's stamp, or None if the loop
never ran within ``timeout`` wall seconds (said on stderr).
"""

from __future__ import annotations

import sys
import time
from typing import Callable, Optional

import rclpy
from sensor_msgs.msg import JointState

from afc_ros.nodes import qos


def wait_for_loop(node, t_ns: int = 300_000_000, timeout: float = 60.0) -> Optional[Callable[[], int]]:
    latest = [-1]
    node.create_subscription(JointState, "/joint_states",
                             lambda m: latest.__setitem__(0, max(latest[0], m.header.stamp.sec * 10**9
                                                                 + m.header.stamp.nanosec)), qos.STATE)
    print("ready", flush=True)
    deadline = time.monotonic() + timeout
    while latest[0] < t_ns and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.01)
    if latest[0] < t_ns:
        print("the loop never ran", file=sys.stderr)
        return None
    return lambda: latest[0]
