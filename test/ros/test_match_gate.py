"""nodes.graph.MatchGate, the rule that holds a volatile sample back until its subscribers can
receive it (the controller's first command: lost, it stalls a lockstep loop for good), with
real rclpy and DDS in one process: "every subscriber the graph knows is matched" is not enough
while the one that matters is not known yet; a required subscriber that never comes opens the
gate after the grace period, with a warning naming it."""

from __future__ import annotations

import time

import pytest
import rclpy
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray

from afc_ros.nodes import qos
from afc_ros.nodes.graph import MatchGate
from afc_ros.nodes.upstream import events_executor

from support import PROGRESS_TIMEOUT


@pytest.fixture
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def _until(executor, condition, what: str, timeout: float = PROGRESS_TIMEOUT) -> float:
    start = time.monotonic()
    while not condition():
        assert time.monotonic() - start < timeout, f"not within {timeout:g} s: {what}"
        executor.spin_once(timeout_sec=0.02)
    return time.monotonic() - start


def test_the_gate_waits_for_the_required_subscriber_and_gives_up_on_one_that_never_comes(context):
    sender = Node("gate_sender", context=context)
    recorder = Node("gate_recorder", context=context)
    pub = sender.create_publisher(Float64MultiArray, "gate_commands", qos.COMMAND)
    executor = events_executor(context=context)
    nodes = [sender, recorder]
    for n in nodes:
        executor.add_node(n)
    try:
        recorder.create_subscription(Float64MultiArray, "gate_commands", lambda m: None, qos.COMMAND)
        everyone = MatchGate(sender, pub)
        _until(executor, everyone.open, "the recorder's subscription matched")
        waits = MatchGate(sender, pub, grace_s=30.0, required=lambda: ["/gate_plant"])
        assert not waits.open()  # every known subscriber is matched, but not the plant's: none yet
        plant = Node("gate_plant", context=context)
        nodes.append(plant)
        executor.add_node(plant)
        plant.create_subscription(Float64MultiArray, "gate_commands", lambda m: None, qos.COMMAND)
        _until(executor, waits.open, "the plant's subscription listed and matched")
        assert pub.get_subscription_count() == 2
        never = MatchGate(sender, pub, grace_s=0.5, required=lambda: ["/gate_nobody"])
        waited = _until(executor, never.open, "the grace period over")
        assert waited >= 0.5
    finally:
        executor.shutdown()
        for n in nodes:
            n.destroy_node()
