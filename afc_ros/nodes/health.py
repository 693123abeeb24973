"""What a node says about itself: its log lines, once per kind and throttled, and its
/diagnostics status with the counters and the rejected inputs (names from protocol.status)."""

from __future__ import annotations

import collections
import math
import time
from typing import Dict, Mapping, Optional, Sequence

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from . import qos
from ..protocol.status import WARN, Status


def log_numerics(node: Node, implementation: str) -> None:
    """Say which numerics the node runs and, compiled, how long the kernels took to be ready
    (compiled now, or loaded from numba's cache)."""
    if implementation == "compiled":
        from ..core import compiled

        node.get_logger().info(compiled.ready().describe())
    else:
        node.get_logger().info("numerics: the reference implementation (numpy)")


class LoopLog:
    """A loop's notifications (``notify(kind, level, text)``) in a node's log: each kind of
    ``throttled`` (None: every kind) at most every ``period_s`` wall seconds, for what can come
    at every tick; the others each time.  Warnings and information only: an ERROR is the
    node's to act on (it stops the clock, reports at once)."""

    def __init__(self, node: Node, throttled: Optional[Sequence[str]] = None, period_s: float = 5.0) -> None:
        self._logger = node.get_logger()
        self._throttled = None if throttled is None else frozenset(throttled)
        self._period_s = period_s
        self._said: Dict[str, float] = {}  # kind -> wall time it was last logged

    def __call__(self, kind: str, level: int, text: str) -> None:
        if self._throttled is None or kind in self._throttled:
            now = time.monotonic()
            if now - self._said.get(kind, -math.inf) < self._period_s:
                return
            self._said[kind] = now
        if level == WARN:  # one call site per severity: rclpy's logger refuses a site changing it
            self._logger.warning(text)
        else:
            self._logger.info(text)


class Health:
    """Counters and a status line of one node, published on /diagnostics at about 1 Hz (wall)."""

    def __init__(self, node: Node, status: Status) -> None:
        self._node = node
        self._name = status.of(node.get_fully_qualified_name())
        self.rejected: Dict[str, int] = collections.Counter()
        self._pub = node.create_publisher(DiagnosticArray, qos.DIAGNOSTICS_TOPIC, qos.DIAGNOSTICS)
        self._throttle: Dict[str, float] = {}

    def reject(self, what: str, reason: str) -> None:
        """Count a rejected input and log it, at most once per second per reason."""
        key = f"{what}: {reason}"
        self.rejected[key] += 1
        now = time.monotonic()
        if now - self._throttle.get(key, -1e9) >= 1.0:
            self._throttle[key] = now
            self._node.get_logger().warning(f"rejected {key} ({self.rejected[key]} so far)")

    def publish(self, level: int, message: str, values: Mapping[str, object]) -> None:
        """``level``: OK, WARN or ERROR (afc_ros.protocol.status's ints; the message field is a byte)."""
        status = DiagnosticStatus(level=bytes([level]), name=self._name, message=message,
                                  hardware_id=self._node.get_name())
        items = dict(values)
        items.update({f"rejected {k}": v for k, v in self.rejected.items()})
        status.values = [KeyValue(key=k, value=_fmt(v)) for k, v in items.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self._node.get_clock().now().to_msg()
        self._pub.publish(msg)


def _fmt(v: object) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)
