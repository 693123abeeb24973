"""The clocks a node's timers run on besides its ROS clock, and the jump of that clock back."""

from __future__ import annotations

from typing import Any, Callable

from rclpy.clock import Clock, ClockType, JumpThreshold
from rclpy.duration import Duration
from rclpy.node import Node


def steady_clock() -> Clock:
    """A steady (wall) clock for one node's timers.  One per node, not one per process: the
    EventsExecutor manages timers per clock object and warns from 8 timers on one, which the
    in-process pipeline reached with a shared clock."""
    return Clock(clock_type=ClockType.STEADY_TIME)


def on_time_jump_back(node: Node, callback: Callable[[int], None]) -> Any:
    """Call ``callback(delta_ns)`` (delta < 0) whenever the node's clock jumps back: with
    use_sim_time, a restarted plant or a looping replay starts /clock over.  Keep the returned
    handle as long as the node lives (rclpy drops the callback with it)."""
    threshold = JumpThreshold(min_forward=None, min_backward=Duration(nanoseconds=-1), on_clock_change=False)
    return node.get_clock().create_jump_callback(threshold, post_callback=lambda jump: callback(jump.delta.nanoseconds))
