"""controller_node: the control law (afc, pd or ct) between /joint_states and the effort command.

A managed (lifecycle) node, as ros2_control's controllers are: *configure* builds the law and
the loop and opens the topics; *activate* starts commanding; *deactivate* commands zero torque
once, then nothing (what was learned is kept for the next activation); *cleanup* drops the
law; *shutdown*, and SIGINT/SIGTERM, command zero once if active.  With ``autostart`` (the
default) the node configures and activates itself, so ``ros2 run`` alone runs the loop; with
``autostart:=false`` it waits, unconfigured, for the lifecycle services (``ros2 lifecycle
set``, a launch file's lifecycle events, a manager).

The protocol (which state to answer and when, lockstep and real time, trips, the state
timeout, time jumps) is afc_ros.protocol.controller.ControllerLoop; this node declares the
parameters, converts messages, owns the timers and publishers, and holds back what DDS
could lose: the first command until the plant's subscription is matched, the first update
until the wait_for_node (a recorder) subscribes.
"""

from __future__ import annotations

import sys
import time
from typing import Callable, Dict, Optional, Sequence

from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from . import qos, upstream
from ..configuration.build import build_controller, controller_limits
from ..configuration.schema import ControllerConfig
from ..core.timing import ns_to_seconds
from ..core.tracking import Controller
from ..errors import ParameterError, Rejected, StaleState
from ..protocol.controller import Command, ControllerLoop
from ..protocol.messages import joint_state_to_x, trajectory_to_sampled
from ..protocol.outgoing import CommandOut, LabelledArrayOut
from ..protocol.status import ERROR, OK, Status
from ..system.scheduling import Scheduling
from .any_publisher import AnyPublisherSubscription
from .backpressure import AckWindow, loop_ack_every
from .clocks import on_time_jump_back, steady_clock
from .graph import MatchGate, NamedSubscriber, publisher_endpoints, publisher_names
from .health import Health, LoopLog, log_numerics
from .process import loop_scheduling, run_node
from .ros_params import NodeParameters

SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE
TICK_S = 0.005  # wall seconds between checks for the first command/update held back and for states that stopped


class Configured:
    """What configure makes, as one object that cleanup (or an error) destroys whole: the law,
    its loop, the topics, the gates that hold back what DDS could lose, and the tick timer.
    An unconfigured node has none, so no callback of these can run without them."""

    def __init__(self, node: "ControllerNode", c: ControllerConfig, law: Controller) -> None:
        self._node, self.law = node, law
        self.cmd_pub = node.create_lifecycle_publisher(Float64MultiArray, qos.COMMANDS, qos.COMMAND)
        self.state_pub = node.create_lifecycle_publisher(Float64MultiArray, qos.CONTROLLER_STATE, qos.STATE)
        self.loop = ControllerLoop(law, c.loop, len(c.joint_names),
                                   internals_wanted=lambda: self.state_pub.get_subscription_count() > 0,
                                   notify=node.notify, limits=controller_limits(c))
        self.loop.hold = True  # until activate (and the named subscriber)
        self.unsent: Optional[Sequence[float]] = None  # first command awaiting a matched plant
        self.plant_matched = False
        self.state_out, self.command_out = LabelledArrayOut(), CommandOut()
        self.state_sub = node.create_subscription(JointState, qos.JOINT_STATES, node.on_state,
                                                  qos.per_tick(qos.STATE, c.loop.lockstep))
        self.reference_sub = AnyPublisherSubscription(node, JointTrajectory, qos.REFERENCE_TOPIC, node.on_reference,
                                                      qos.inbound(qos.REFERENCE))
        self.jump_handle = on_time_jump_back(node, lambda delta_ns: self.loop.on_time_jump(
            delta_ns, node.get_clock().now().nanoseconds))
        # the first command: to the plant whose states it answers, once that plant's subscription is matched
        self.gate = MatchGate(node, self.cmd_pub, required=lambda: [
            name for name, _ in publisher_endpoints(node, self.state_sub.topic_name)])
        self.named = NamedSubscriber(node, c.wait_for_node, (self.cmd_pub, self.state_pub))
        # lockstep, recorded: the recorder holds the loop back instead of losing what it lags behind
        self.acks = AckWindow(node, (self.cmd_pub, self.state_pub), loop_ack_every(c.loop.lockstep, c.wait_for_node))
        self.tick_timer = node.create_timer(TICK_S, node.tick, clock=node.steady)  # wall: sim time stops with the plant

    def close(self) -> None:
        node = self._node
        node.destroy_subscription(self.state_sub)
        self.reference_sub.destroy()
        node.destroy_timer(self.tick_timer)
        node.destroy_lifecycle_publisher(self.cmd_pub)
        node.destroy_lifecycle_publisher(self.state_pub)
        self.jump_handle.unregister()

    def publish_command(self, effort: Sequence[float]) -> None:
        self.plant_matched, self.unsent = True, None
        self.cmd_pub.publish(self.command_out(effort))


@upstream.refuse_unoffered_transitions
class ControllerNode(LifecycleNode):
    def __init__(self, *, params_files: Sequence[str] = (), **kwargs) -> None:
        super().__init__("controller_node", **kwargs)
        self.steady = steady_clock()  # wall-clock timers (diagnostics, polling)
        self.params = NodeParameters(self, ControllerConfig, params_files)
        self.joints = self.params.config.joint_names  # a tuple: the key of the joint-order lookup
        self.commanding = False  # active: the one fact of the lifecycle state the loop reads, per tick
        self.configured: Optional[Configured] = None  # made by on_configure, dropped by on_cleanup
        self._rate_mark = (time.monotonic(), 0, None)
        self._off_reported = 0  # off-period count at the last periodic report
        self._log = LoopLog(self, throttled=("off_period",))  # states off the period can come at every tick
        self.state_publishers: list = []  # lockstep: the nodes publishing joint_states, when more than one
        self._why_not_configured = ""
        self.health = Health(self, Status.CONTROL_LOOP)  # in every lifecycle state: says which one
        self.create_service(Trigger, "~/reset_trip", self._on_reset_trip)
        self.create_timer(1.0, self._periodic_diagnostics, clock=self.steady)
        self.params.on_change(self._prepare_params)
        if self.params.config.autostart:
            if self.trigger_configure() != SUCCESS:
                raise ParameterError(self._why_not_configured)
            self.trigger_activate()

    # ------------------------------------------------------------------ lifecycle
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """The law (compiled: the kernels are ready before any message), the loop, the topics;
        inputs are taken from now on, commands wait for activate."""
        c = self.params.config
        try:
            law = build_controller(c)
            log_numerics(self, c.implementation)
        except Exception as exc:  # a ParameterError, or kernels that fail: rclpy would swallow it silently
            self._why_not_configured = str(exc) if isinstance(exc, ParameterError) else f"{type(exc).__name__}: {exc}"
            if not c.autostart:  # with autostart the start is refused, with this message
                self.get_logger().error(f"configure failed: {self._why_not_configured}")
            return FAILURE
        self.configured = Configured(self, c, law)
        self.get_logger().info(f"{c.controller_type} law, {c.mode} mode, {c.control_rate:g} Hz"
                               + ("" if c.autostart else "; configured, inactive until activated"))
        return SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Commands from now on: the held state (if any) is answered at the next tick."""
        self.commanding = True
        result = super().on_activate(state)  # enables the lifecycle publishers
        self.configured.tick_timer.reset()  # lockstep cancels it once running
        if not self.params.config.autostart:
            self.get_logger().info("activated: commanding")
        return result

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Zero torque once, then no command (the arm is not left with the last torque); the
        law keeps what it learned."""
        self._command_zero("deactivated (the law keeps what it learned)")
        self.commanding = False
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Back to unconfigured: the law, what it learned, the loop and the topics go."""
        self._close()
        self.get_logger().info("cleaned up: unconfigured")
        return SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Zero torque once if active; the publishers stay until the node is destroyed, so that
        the command can still be delivered (run_node waits for it)."""
        if state.label == "active":  # the state it shuts down from
            self._command_zero("shutting down")
        self.commanding = False
        return SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.get_logger().error(f"lifecycle error in state {state.label}: back to unconfigured")
        self._close()
        self.commanding = False
        return SUCCESS

    def transition_refused(self, wanted: str, offered: Dict[int, str]) -> None:
        """A change_state request the current state does not offer (upstream.refuse_unoffered_transitions)."""
        self.get_logger().error(f"transition {wanted!r} refused: from {upstream.lifecycle_state(self)} only "
                                + ", ".join(offered.values()))

    def stop(self) -> None:
        """SIGINT/SIGTERM (run_node's on_stop): the shutdown transition, whatever the state."""
        if upstream.lifecycle_state(self) == "finalized":
            return
        try:
            self.trigger_shutdown()
        except Exception as exc:  # rcl's error: not a state it shuts down from; the arm still gets its zero
            self.get_logger().error(f"shutdown transition refused ({exc}); commanding zero torque")
            self._command_zero("stopping")

    def _command_zero(self, why: str) -> None:
        k = self.configured
        if k is None:
            return
        k.loop.hold, k.unsent = True, None
        k.loop.zero_commanded()
        k.cmd_pub.publish(k.command_out((0.0,) * len(self.joints)))
        self.get_logger().info(f"{why}: zero torque commanded once")

    def _close(self) -> None:
        """Destroy what configure made."""
        if self.configured is not None:
            self.configured.close()
            self.configured = None

    @property
    def loop(self) -> Optional[ControllerLoop]:
        """The loop protocol while configured (tests and the run tool read its counters)."""
        return self.configured.loop if self.configured is not None else None

    @property
    def law(self) -> Optional[Controller]:
        return self.configured.law if self.configured is not None else None

    # ------------------------------------------------------------------ inputs
    # A callback can still run after cleanup destroyed its subscription or timer (the
    # EventsExecutor had already taken the event): it finds nothing configured and does nothing.
    def on_state(self, msg: JointState) -> None:
        k = self.configured
        if k is None:
            return
        try:
            t_ns, x = joint_state_to_x(msg, self.joints)
            self._send(k.loop.on_state(t_ns, x, time.monotonic()))
        except (Rejected, StaleState) as exc:
            self.health.reject("joint_states", str(exc))

    def on_reference(self, msg: JointTrajectory, latched: bool) -> None:
        """Latched (the reference node's convention): absolute stamps.  From a volatile
        publisher: joint_trajectory_controller's, a zero stamp starts the trajectory now."""
        k = self.configured
        if k is None:
            return
        try:
            trajectory = trajectory_to_sampled(msg, self.joints,
                                               None if latched else self.get_clock().now().nanoseconds)
        except Rejected as exc:
            self.health.reject("reference", str(exc))
            return
        self._send(k.loop.on_reference(trajectory, time.monotonic()))

    def _on_reset_trip(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if self.loop is None:
            response.success, response.message = False, f"not configured ({upstream.lifecycle_state(self)})"
        else:
            response.success, response.message = True, self.loop.reset_trip()
        return response

    def tick(self) -> None:
        """What the loop waits for besides messages: the named subscriber (then the held
        update), the plant's match (then the held first command), states that stopped."""
        now, k = time.monotonic(), self.configured
        if k is None:
            return
        if k.loop.hold and self.commanding and k.named.open():
            k.loop.hold = False
            self._send(k.loop.retry(now))
        if k.unsent is not None and k.gate.open():
            k.publish_command(k.unsent)
        if k.loop.config.lockstep:
            if k.plant_matched and not k.loop.hold:
                k.tick_timer.cancel()  # lockstep: nothing more to wait for (states do not time out)
            return
        if not self.commanding:
            return
        self._send(k.loop.on_tick(now))

    # ------------------------------------------------------------------ outputs
    def _send(self, command: Optional[Command]) -> None:
        """Publish a command (and ~/state with it when due); the first command waits until
        the plant's subscription is matched: lost, it would stall the lockstep loop for good."""
        if command is None:
            return
        k = self.configured
        if k.plant_matched or k.gate.open():
            k.publish_command(command.effort)  # first: the plant waits for it
        else:
            k.unsent = command.effort  # a newer command supersedes a held one
        if command.internals is not None:
            k.state_pub.publish(k.state_out(command.t_ns, command.internals))
        k.acks.tick()

    def notify(self, kind: str, level: int, text: str) -> None:
        """The loop's notifications in the log: a trip at once with a /diagnostics report (a
        short run may end before the next one); states off the control period at most every
        5 s (they can come at every tick); the others each time (they come once per event)."""
        if level == ERROR:
            self.get_logger().error(text.replace("call reset_trip",
                                                 f"call {self.get_fully_qualified_name()}/reset_trip"))
            self.publish_diagnostics()
            return
        self._log(kind, level, text)

    # ------------------------------------------------------------------ parameters
    def _prepare_params(self, new: ControllerConfig) -> Callable[[], None]:
        """The runtime parameters: adaptation gains afc.eta_* of the adaptive law (a pd or ct
        law has none: refused), the trip bounds trip.*, and wait_for_node until the first update."""
        old = self.params.config
        if new.afc != old.afc and (new.controller_type != "afc" or new.residual is not None):
            raise ParameterError("afc.* parameters have no effect on the " + (
                f"{new.controller_type} law" if new.controller_type != "afc" else "per-joint rule base (residual.*)"))

        def commit() -> None:
            k = self.configured
            if k is None:
                return  # not configured: configure reads the new values
            if new.wait_for_node != old.wait_for_node:
                k.named.rename(new.wait_for_node)
                k.acks.every = loop_ack_every(new.loop.lockstep, new.wait_for_node)
            if new.afc != old.afc:
                k.law.params = new.afc
            if new.loop != old.loop:
                k.loop.reconfigure(new.loop)

        return commit

    # ------------------------------------------------------------------ diagnostics
    def _check_single_plant(self) -> None:
        """Lockstep answers every state: a second plant on the domain (a stray process, a
        replayed bag) makes the law follow two arms at once, seen as time jumps back and forth.
        Named in a warning and on /diagnostics, as the plant names a second controller."""
        topic = self.configured.state_sub.topic_name
        names = publisher_names(self, topic)
        self.state_publishers = names if len(names) > 1 else []
        if self.state_publishers:
            self.get_logger().warning(
                f"lockstep: {len(names)} publishers on {topic} ({', '.join(names)}; "
                "a dead one stays listed for about 20 s); every state is answered, so exactly one plant may publish",
                throttle_duration_sec=5.0)

    def _periodic_diagnostics(self) -> None:
        """The 1 Hz report; it alone moves the windows of the rates and of the off-period WARN,
        so an extra report on demand does not shorten them."""
        if self.loop is None:
            self.publish_diagnostics()
            return
        if self.loop.config.lockstep:
            self._check_single_plant()
        self.publish_diagnostics()
        last = self.loop.last_ns
        self._rate_mark = (time.monotonic(), self.loop.counters.updates,
                           ns_to_seconds(last) if last is not None else None)
        self._off_reported = self.loop.counters.off_period

    def publish_diagnostics(self) -> None:
        """/diagnostics, about once a second (wall) and on demand: at once on a fault, and
        from the run tool at the end of a run, so that a bag holds the final counters."""
        now, c, state = time.monotonic(), self.params.config, upstream.lifecycle_state(self)
        facts = {"controller": c.controller_type, "mode": c.mode, "numerics": c.implementation,
                 "lifecycle state": state}
        if self.loop is None or not self.commanding:
            self.health.publish(OK, f"{state}: commanding nothing", {
                **facts, **(self.loop.values() if self.loop is not None else {})})
            return
        mark_wall, mark_updates, mark_t = self._rate_mark
        updates = self.loop.counters.updates
        t = ns_to_seconds(self.loop.last_ns) if self.loop.last_ns is not None else None
        wall_rate = (updates - mark_updates) / max(now - mark_wall, 1e-9)
        sim_rate = ((updates - mark_updates) / (t - mark_t)
                    if (t is not None and mark_t is not None and t > mark_t) else 0.0)
        k = self.configured
        node_warning = (k.named.waiting() if not k.named.opened else
                        f"{len(self.state_publishers)} joint_states publishers ({', '.join(self.state_publishers)}): "
                        "lockstep needs exactly one plant" if self.state_publishers else None)
        level, message = self.loop.status(now, self._off_reported, node_warning)
        self.health.publish(level, message, {
            **facts, "achieved rate [Hz, state time]": sim_rate, "updates per wall second": wall_rate,
            **self.loop.values(),
            "joint_states publishers": len(self.state_publishers) or k.state_sub.get_publisher_count(),
            **k.acks.values(),
        })

    def scheduling(self) -> Scheduling:
        """thread_priority & co. for the process (run_node applies it): real time only."""
        c = self.params.config
        return loop_scheduling(self, c.scheduling, c.loop.lockstep)


def main(args: Optional[Sequence[str]] = None) -> None:
    sys.exit(run_node(ControllerNode, args, on_stop=lambda node, executor: node.stop(),
                      report=ControllerNode.publish_diagnostics,
                      schedule=ControllerNode.scheduling))


if __name__ == "__main__":
    main()
