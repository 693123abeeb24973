"""controller_node: the control law (afc, pd or ct) between /joint_states and the effort command.

The protocol (which state to answer and when, lockstep and real time, trips, the state
timeout, time jumps) is afc_ros.loop.controller.ControllerLoop; this node declares the
parameters, converts messages, owns the timers and publishers, and holds back what DDS
could lose: the first command until the plant's subscription is matched, the first update
until the wait_for_node (a recorder) subscribes.
"""

from __future__ import annotations

import sys
import time
from typing import Callable, Optional, Sequence

from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from ..core.timing import ns_to_seconds
from ..loop import ERROR, WARN
from ..messages import Rejected, joint_state_to_x, trajectory_to_sampled
from ..config import ControllerConfig
from ..loop.controller import Command, ControllerLoop, StaleState
from ..params import CONTROLLER, ParameterError
from ..scenario import build_controller
from . import qos
from .common import (Health, MatchGate, NamedSubscriber, log_numerics, on_time_jump_back, publisher_names,
                     run_node, steady_clock)
from .outgoing import CommandOut, LabelledArrayOut
from .ros_params import NodeParameters

TICK_S = 0.005  # wall seconds between checks for the first command/update held back and for states that stopped


class ControllerNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__("controller_node", **kwargs)
        self.steady = steady_clock()  # wall-clock timers (diagnostics, polling)
        self.params = NodeParameters(self, CONTROLLER, ControllerConfig.from_params)
        c = self.params.config
        self.joints = list(c.joint_names)
        self.law = build_controller(c)  # compiled: the kernels are ready before any message
        log_numerics(self, c.implementation)
        self.cmd_pub = self.create_publisher(Float64MultiArray, qos.COMMANDS, qos.COMMAND)
        self.state_pub = self.create_publisher(Float64MultiArray, qos.CONTROLLER_STATE, qos.STATE)
        self.loop = ControllerLoop(self.law, c.loop, len(self.joints),
                                   internals_wanted=lambda: self.state_pub.get_subscription_count() > 0,
                                   notify=self._notify)
        self.unsent: Optional[tuple] = None  # first command awaiting a matched plant
        self._plant_matched = False
        self._state_out = LabelledArrayOut()
        self._command_out = CommandOut()
        self._rate_mark = (time.monotonic(), 0, None)
        self._off_reported = 0  # off-period count at the last periodic report
        self._said_off_period = -1e9  # wall time the off-period warning was last logged
        self.state_publishers: list = []  # lockstep: the nodes publishing joint_states, when more than one

        self.state_sub = self.create_subscription(JointState, qos.JOINT_STATES, self._on_state,
                                                  qos.per_tick(qos.STATE, self.loop.config.lockstep))
        self.create_subscription(JointTrajectory, qos.REFERENCE_TOPIC, self._on_reference, qos.inbound(qos.REFERENCE))
        self.health = Health(self, "control loop")
        self._jump_handle = on_time_jump_back(self, self._on_time_jump_back)
        self.create_service(Trigger, "~/reset_trip", self._on_reset_trip)
        self._gate = MatchGate(self, self.cmd_pub)
        self._named = NamedSubscriber(self, c.wait_for_node, (self.cmd_pub, self.state_pub))
        self.loop.hold = not self._named.opened
        self._tick_timer = self.create_timer(TICK_S, self._tick, clock=self.steady)  # wall: sim time stops with the plant
        self.create_timer(1.0, self._periodic_diagnostics, clock=self.steady)
        self.params.on_change(self._prepare_params)
        self.get_logger().info(f"{c.controller_type} law, {c.mode} mode, {c.control_rate:g} Hz")

    # ------------------------------------------------------------------ inputs
    def _on_state(self, msg: JointState) -> None:
        try:
            t_ns, x = joint_state_to_x(msg, self.joints)
            self._send(self.loop.on_state(t_ns, x, time.monotonic()))
        except (Rejected, StaleState) as exc:
            self.health.reject("joint_states", str(exc))

    def _on_reference(self, msg: JointTrajectory) -> None:
        try:
            trajectory = trajectory_to_sampled(msg, self.joints)
        except Rejected as exc:
            self.health.reject("reference", str(exc))
            return
        self._send(self.loop.on_reference(trajectory, time.monotonic()))

    def _on_time_jump_back(self, delta_ns: int) -> None:
        self.loop.on_time_jump(delta_ns, self.get_clock().now().nanoseconds)

    def _on_reset_trip(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        response.success, response.message = True, self.loop.reset_trip()
        return response

    def _tick(self) -> None:
        """What the loop waits for besides messages: the named subscriber (then the held
        update), the plant's match (then the held first command), states that stopped."""
        now = time.monotonic()
        if self.loop.hold and self._named.open():
            self.loop.hold = False
            self._send(self.loop.retry(now))
        if self.unsent is not None and self._gate.open():
            effort, self.unsent = self.unsent, None
            self._publish_command(effort)
        if self.loop.config.lockstep:
            if self._plant_matched and not self.loop.hold:
                self._tick_timer.cancel()  # lockstep: nothing more to wait for (states do not time out)
            return
        self._send(self.loop.on_tick(now))

    # ------------------------------------------------------------------ outputs
    def _send(self, command: Optional[Command]) -> None:
        """Publish a command (and ~/state with it when due); the first command waits until
        the plant's subscription is matched: lost, it would stall the lockstep loop for good."""
        if command is None:
            return
        if self._plant_matched or self._gate.open():
            self._publish_command(command.effort)  # first: the plant waits for it
        else:
            self.unsent = command.effort  # a newer command supersedes a held one
        if command.internals is not None:
            self.state_pub.publish(self._state_out(command.t_ns, command.internals))

    def _publish_command(self, effort: Sequence[float]) -> None:
        self._plant_matched, self.unsent = True, None
        self.cmd_pub.publish(self._command_out(effort))

    def _notify(self, kind: str, level: int, text: str) -> None:
        """The loop's notifications in the log: a trip at once with a /diagnostics report (a
        short run may end before the next one); states off the control period at most every
        5 s (they can come at every tick); the others each time (they come once per event)."""
        if level == ERROR:
            self.get_logger().error(text.replace("call reset_trip", f"call {self.get_fully_qualified_name()}/reset_trip"))
            self.publish_diagnostics()
            return
        if kind == "off_period":
            now = time.monotonic()
            if now - self._said_off_period < 5.0:
                return
            self._said_off_period = now
        if level == WARN:  # one call site per severity: rclpy's logger refuses a site changing it
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)

    # ------------------------------------------------------------------ parameters
    def _prepare_params(self, new: ControllerConfig) -> Callable[[], None]:
        """The runtime parameters: adaptation gains afc.eta_* of the adaptive law (a pd or ct
        law has none: refused), the trip bounds trip.*, and wait_for_node until the first update."""
        old = self.params.config
        if new.afc != old.afc and new.controller_type != "afc":
            raise ParameterError(f"afc.* parameters have no effect on the {new.controller_type} law")

        def commit() -> None:
            if new.wait_for_node != old.wait_for_node:
                self._named.rename(new.wait_for_node)
            if new.afc != old.afc:
                self.law.params = new.afc
            if new.loop != old.loop:
                self.loop.reconfigure(new.loop)

        return commit

    # ------------------------------------------------------------------ diagnostics
    def _check_single_plant(self) -> None:
        """Lockstep answers every state: a second plant on the domain (a stray process, a
        replayed bag) makes the law follow two arms at once, seen as time jumps back and forth.
        Named in a warning and on /diagnostics, as the plant names a second controller."""
        names = publisher_names(self, self.state_sub.topic_name)
        self.state_publishers = names if len(names) > 1 else []
        if self.state_publishers:
            self.get_logger().warning(
                f"lockstep: {len(names)} publishers on {self.state_sub.topic_name} ({', '.join(names)}; "
                "a dead one stays listed for about 20 s); every state is answered, so exactly one plant may publish",
                throttle_duration_sec=5.0)

    def _periodic_diagnostics(self) -> None:
        """The 1 Hz report; it alone moves the windows of the rates and of the off-period WARN,
        so an extra report on demand does not shorten them."""
        if self.loop.config.lockstep:
            self._check_single_plant()
        self.publish_diagnostics()
        last = self.loop.last_ns
        self._rate_mark = (time.monotonic(), self.loop.counters.updates, ns_to_seconds(last) if last is not None else None)
        self._off_reported = self.loop.counters.off_period

    def publish_diagnostics(self) -> None:
        """/diagnostics, about once a second (wall) and on demand: at once on a fault, and
        from the run tool at the end of a run, so that a bag holds the final counters."""
        now, c = time.monotonic(), self.params.config
        mark_wall, mark_updates, mark_t = self._rate_mark
        updates = self.loop.counters.updates
        t = ns_to_seconds(self.loop.last_ns) if self.loop.last_ns is not None else None
        wall_rate = (updates - mark_updates) / max(now - mark_wall, 1e-9)
        sim_rate = (updates - mark_updates) / (t - mark_t) if (t is not None and mark_t is not None and t > mark_t) else 0.0
        node_warning = (self._named.waiting() if not self._named.opened else
                        f"{len(self.state_publishers)} joint_states publishers ({', '.join(self.state_publishers)}): "
                        "lockstep needs exactly one plant" if self.state_publishers else None)
        level, message = self.loop.status(now, self._off_reported, node_warning)
        self.health.publish(level, message, {
            "controller": c.controller_type, "mode": c.mode, "numerics": c.implementation,
            "achieved rate [Hz, state time]": sim_rate, "updates per wall second": wall_rate, **self.loop.values(),
            "joint_states publishers": len(self.state_publishers) or self.state_sub.get_publisher_count(),
        })


def main(args: Optional[Sequence[str]] = None) -> None:
    sys.exit(run_node(ControllerNode, args))


if __name__ == "__main__":
    main()
