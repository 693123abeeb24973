"""Test helper process: publish N numbered messages per topic at a fixed rate, then exit.

``python publish_numbered.py N RATE [DEPTH [SUBSCRIBERS]]``: on /joint_states (JointState, position [i]),
effort_controller/commands (Float64MultiArray [i]) and /clock (Clock i ms), in that order per
tick, with the QoS this package's nodes offer (or that reliability and durability with a
history of DEPTH (0: as the nodes), to provoke losses).  Starts only once every topic's
publisher has SUBSCRIBERS (default 1) matched readers (as the plant waits for its
subscribers), so every message has every reader.  Prints ``publishing`` when it starts, ``sent K``
after every 500th tick (a test can act on the publisher's progress rather than on a time), and a
summary line when done.
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from afc_ros.nodes import qos
from afc_ros.protocol.outgoing import ns_to_stamp


def main() -> int:
    n, rate = int(sys.argv[1]), float(sys.argv[2])
    profiles = [qos.STATE, qos.COMMAND, qos.CLOCK]
    wanted = int(sys.argv[4]) if len(sys.argv) > 4 else 1
    if len(sys.argv) > 3 and int(sys.argv[3]) > 0:
        profiles = [QoSProfile(depth=int(sys.argv[3]), reliability=p.reliability, durability=p.durability)
                    for p in profiles]
    rclpy.init()
    node = rclpy.create_node("publish_numbered")
    pubs = [node.create_publisher(JointState, "/joint_states", profiles[0]),
            node.create_publisher(Float64MultiArray, "/effort_controller/commands", profiles[1]),
            node.create_publisher(Clock, "/clock", profiles[2])]
    deadline = time.monotonic() + 60.0  # a limit for discovery that never happens, not a pace
    while any(p.get_subscription_count() < wanted for p in pubs):
        if time.monotonic() > deadline:
            print("no subscriber matched", file=sys.stderr)
            return 1
        time.sleep(0.01)
    time.sleep(0.2)
    print("publishing", flush=True)
    start = time.monotonic()
    for i in range(n):
        js = JointState(name=["joint1"], position=[float(i)], velocity=[0.0], effort=[0.0])
        js.header.stamp = ns_to_stamp(i * 1_000_000)
        pubs[0].publish(js)
        pubs[1].publish(Float64MultiArray(data=[float(i)]))
        pubs[2].publish(Clock(clock=ns_to_stamp(i * 1_000_000)))
        if (i + 1) % 500 == 0:
            print(f"sent {i + 1}", flush=True)
        delay = start + (i + 1) / rate - time.monotonic()
        if delay > 0:
            time.sleep(delay)
    print(f"published {n} per topic in {time.monotonic() - start:.2f} s", flush=True)
    # reliable: the last samples acknowledged before the writers go (a bound, not a pace)
    acked = all(p.wait_for_all_acked(Duration(seconds=10)) for p in pubs)
    print("acknowledged" if acked else "not all acknowledged within 10 s", flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
