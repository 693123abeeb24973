"""reference_node: publishes q_d(t) with exact derivatives as trajectory_msgs/JointTrajectory.

Every 1/publish_rate seconds of node time (sim time with use_sim_time) it publishes the
samples of the grid k * sample_period that are not yet published, up to ``horizon_points``
ahead of now, stamped at the first of them, so the controller holds the sample for a tick
before that tick's state arrives; the first message goes out at start-up (the topic is
latched, transient-local), or once the wait_for_node is matched.  While the node's clock
stands still (a lockstep plant waiting) the horizon from now is re-sent, after 0.5 s of wall
time, to each reader that joined since (a controller that restarted and may have missed the
history).  Which points go out when is afc_ros.protocol.reference.ReferenceLoop.  On the grid
the samples are those the offline simulation uses, bit for bit.
"""

from __future__ import annotations

import sys
import time
from typing import Callable, Optional, Sequence

from rclpy.node import Node
from trajectory_msgs.msg import JointTrajectory

from . import qos
from ..configuration.schema import ReferenceConfig
from ..core.reference import SinusoidReference
from ..core.timing import ns_to_seconds, seconds_to_ns
from ..protocol.outgoing import sampled_to_trajectory
from ..protocol.reference import ReferenceLoop
from ..protocol.status import OK, WARN, Status
from .backpressure import AckWindow
from .clocks import on_time_jump_back, steady_clock
from .graph import NamedSubscriber
from .health import Health
from .process import run_node
from .ros_params import NodeParameters

REFERENCE_MAX_WAIT_S = 10.0  # wall seconds a recorded reference waits for acknowledgements at most
CATCH_UP_S = 0.01  # wall seconds between safety-net checks for a missed publish


class ReferenceNode(Node):
    def __init__(self, *, params_files: Sequence[str] = (), **kwargs) -> None:
        super().__init__("reference_node", **kwargs)
        self.steady = steady_clock()  # wall-clock timers (diagnostics, polling)
        self.params = NodeParameters(self, ReferenceConfig, params_files)
        c = self.params.config
        self.joints = list(c.joint_names)
        self.step_ns = seconds_to_ns(c.sample_period)
        self.loop = ReferenceLoop(self.step_ns, c.horizon_points)
        self._said_clock = False
        span = c.horizon_s
        history = qos.reference_history(span, c.publish_rate)
        if history.depth < span * c.publish_rate:
            self.get_logger().warning(f"a horizon of {span:g} s at {c.publish_rate:g} Hz is more than the "
                                      f"{history.depth} messages kept for late joiners: a controller that starts "
                                      "late waits for the horizon to come round")
        self.pub = self.create_publisher(JointTrajectory, qos.REFERENCE_TOPIC, history)
        self._named = NamedSubscriber(self, c.wait_for_node, (self.pub,))
        # recorded: never more unacknowledged messages than the history keeps (the recorder lags, nothing
        # lost), in both modes (this node has none), but not for ever: after REFERENCE_MAX_WAIT_S a recorder
        # that acknowledges nothing is taken as gone (in real time the controller, short of reference,
        # has commanded zero torque by then: config/realtime.yaml's horizon is 5 s)
        self._half_history = history.depth // 2
        self._acks = AckWindow(self, (self.pub,), self._half_history if c.wait_for_node else 0,
                               max_wait_s=REFERENCE_MAX_WAIT_S)
        self.health = Health(self, Status.REFERENCE)
        self.create_timer(1.0 / c.publish_rate, self._publish)
        # rclpy 7.1's EventsExecutor can stop firing a sim-time timer: a wall-clock timer calls
        # the same idempotent publish as a safety net (doc/decisions/0024-reference-timer-safety-net.md).
        self.create_timer(CATCH_UP_S, self._publish, clock=self.steady)
        self.create_timer(1.0, self.publish_diagnostics, clock=self.steady)
        self._jump_handle = on_time_jump_back(self, self._on_time_jump_back)
        self.params.on_change(self._prepare_params)
        self._publish()

    @property
    def reference(self) -> SinusoidReference:
        """The shape being published (runtime parameters may change it)."""
        return self.params.config.shape

    def _publish(self) -> None:
        """Publish what the loop says is due: the grid points not yet published up to
        ``horizon_points`` ahead, or, while the clock stands still, the horizon from now again.

        Each point goes out once (half the traffic of overlapping horizons) and still ahead of
        time: the newest message always ends at least horizon - 1/publish_rate in the future.
        """
        if not self._named.open():  # wait_for_node: the catch-up timer retries
            return
        due = self.loop.due(self.get_clock().now().nanoseconds, time.monotonic(), self.pub.get_subscription_count())
        if due is None:
            return
        samples = [self.reference.sample(ns_to_seconds(i * self.step_ns)) for i in range(due.first, due.last)]
        self.pub.publish(sampled_to_trajectory(due.first * self.step_ns, self.step_ns, self.joints, samples))
        self._acks.tick()

    def _on_time_jump_back(self, delta_ns: int) -> None:
        """/clock went back (plant restart, bag loop): publish the horizon from the new time."""
        self.loop.restart()
        self.get_logger().warning(f"time jumped back by {-delta_ns / 1e9:.3f} s: republishing from now")
        self._publish()

    def _prepare_params(self, new: ReferenceConfig) -> Callable[[], None]:
        """The reference's shape (amplitude, omega, phase, offset), and wait_for_node until
        the first message."""
        old = self.params.config

        def commit() -> None:
            if new.wait_for_node != old.wait_for_node:
                self._named.rename(new.wait_for_node)
                self._acks.every = self._half_history if new.wait_for_node else 0
            if new.shape != old.shape:
                self.loop.restart()  # republish the horizon from now on with the new shape

        return commit

    def _clock_slip(self) -> Optional[str]:
        """On wall time while /clock is published (the plant's states are on its /clock): the
        reference would be ~1.8e9 s away from every state.  Logged once, reported while true."""
        if self.get_parameter("use_sim_time").value or not self.count_publishers(qos.CLOCK_TOPIC):
            return None
        text = ("on wall time while /clock is published: the plant's states are on its /clock, so start "
                "reference_node with use_sim_time:=true (the scenario files set it)")
        if not self._said_clock:
            self._said_clock = True
            self.get_logger().warning(text)
        return text

    def publish_diagnostics(self) -> None:
        """/diagnostics, about once a second (wall) and on demand: at once on a fault, and
        from the run tool at the end of a run, so that a bag holds the final counters."""
        slip = self._clock_slip()
        level, message = ((WARN, slip) if slip else (OK, "publishing")) if self._named.opened else \
            (WARN, self._named.waiting())
        self.health.publish(level, message, {**self.loop.values(),
                                             "node time [s]": self.get_clock().now().nanoseconds * 1e-9,
                                             **self._acks.values()})


def main(args: Optional[Sequence[str]] = None) -> None:
    sys.exit(run_node(ReferenceNode, args, schedule=lambda node: node.params.config.scheduling,
                      report=ReferenceNode.publish_diagnostics))


if __name__ == "__main__":
    main()
