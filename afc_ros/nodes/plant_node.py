"""plant_node: integrates the arm (the paper's two-link arm, or a URDF's) and publishes
/joint_states, /clock and, once, latched, the arm's URDF on robot_description, as
robot_state_publisher does (a viewer draws the arm from it and /joint_states).

The protocol (lockstep alternation, real-time ticks with the command grace and the
zero-order hold, re-sends, command timeout, divergence) is afc_ros.protocol.plant.PlantLoop;
this node declares the parameters, converts messages, owns the timers and publishers, and
decides when the loop may start: the wait_for_node (a recorder) subscribes to its states and
/clock, a controller publishes commands to it, and every subscriber the graph knows of its
states and /clock is matched (a sim-time node that misses the clock's start lags).
"""

from __future__ import annotations

import sys
import time
from typing import Callable, Iterable, Optional, Sequence

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from . import qos
from ..configuration.build import build_plant, robot_description
from ..configuration.schema import PlantConfig
from ..errors import Rejected
from ..protocol.messages import command_to_effort
from ..protocol.outgoing import JointStateOut, ns_to_stamp
from ..protocol.plant import PlantLoop, State
from ..protocol.source import SingleSource
from ..protocol.status import ERROR, Status
from ..system.scheduling import Scheduling
from .backpressure import AckWindow, loop_ack_every
from .clocks import steady_clock
from .graph import MatchGate, NamedSubscriber, publisher_endpoints, publisher_names
from .health import Health, LoopLog, log_numerics
from .process import loop_scheduling, run_node
from .ros_params import NodeParameters
from .upstream import events_executor

POLL_S = 0.02


class PlantNode(Node):
    def __init__(self, *, params_files: Sequence[str] = (), **kwargs) -> None:
        super().__init__("plant_node", **kwargs)
        self.steady = steady_clock()  # wall-clock timers (diagnostics, polling)
        self.params = NodeParameters(self, PlantConfig, params_files)
        c = self.params.config
        self.joints = list(c.joint_names)
        plant = build_plant(c)  # compiled: the kernels are ready before any message
        if c.robot.urdf:
            self.get_logger().info(f"arm from {c.robot.urdf_file or 'robot_description'}: {len(self.joints)} joints "
                                   f"({', '.join(self.joints)}), dynamics by Pinocchio")
        else:
            log_numerics(self, c.implementation)
        self.loop = PlantLoop(plant, c.x0, c.loop, len(self.joints), notify=self._notify)
        self.command_publishers = 0  # lockstep: publishers of the command topic in the graph
        # command_source: first: the one publisher whose commands are applied (protocol.source).
        # Its stream's numbers may skip only what a reader drops: in real time up to the writer's
        # history; in lockstep nothing (reliable, a deep queue, one command per state), so there
        # the next number only: a foreign writer whose count ran a few hundred ahead fell inside
        # the wider window beside a busy core, and its command was applied at t = 0.591 s
        window = 1 if c.loop.lockstep else qos.PER_TICK_HISTORY
        self.source = SingleSource(window) if c.command_source == "first" else None
        self._log = LoopLog(self)  # every kind at most every 5 s

        self.state_pub = self.create_publisher(JointState, qos.JOINT_STATES, qos.STATE)
        self._state_out = JointStateOut(self.joints)
        # behind a robot's interface /joint_states is what the robot measures; the simulated truth
        # goes to ~/ground_truth, for the analysis (a real robot has none)
        self.truth_pub = (self.create_publisher(JointState, qos.GROUND_TRUTH, qos.STATE)
                          if c.interface is not None else None)
        self._truth_out = JointStateOut(self.joints)
        self.clock_pub = self.create_publisher(Clock, qos.CLOCK_TOPIC, qos.CLOCK)
        self.description_pub = self.create_publisher(String, qos.ROBOT_DESCRIPTION_TOPIC, qos.ROBOT_DESCRIPTION)
        self.description_pub.publish(String(data=robot_description(c.robot, c.arm, c.NODE)))
        # the message info (the writer's sequence number) only where the source lock reads it:
        # rclpy 7.1's EventsExecutor cannot deliver it (executor_class(), below)
        self.cmd_sub = self.create_subscription(
            Float64MultiArray, qos.COMMANDS, self._on_command if self.source is None else self._on_sourced_command,
            qos.per_tick(qos.COMMAND, self.loop.config.lockstep))
        self.health = Health(self, Status.PLANT)
        self._gate = MatchGate(self, self.state_pub)
        self._clock_gate = MatchGate(self, self.clock_pub, optional=True)  # the sim-time nodes hear t = 0
        self._named = NamedSubscriber(self, c.wait_for_node, (self.state_pub, self.clock_pub))
        # lockstep, recorded: the recorder holds the loop back instead of losing what it lags behind
        self._acks = AckWindow(self, (self.state_pub, self.clock_pub), loop_ack_every(c.loop.lockstep, c.wait_for_node))
        self._step_timer = None  # real time, once the clock runs
        self._grace_timer = None  # real time: one-shot, armed by a tick that waits for its command
        self.create_timer(POLL_S, self._poll, clock=self.steady)
        self.create_timer(1.0, self.publish_diagnostics, clock=self.steady)
        self.params.on_change(self._prepare_params)
        self.get_logger().info(
            f"{c.mode} mode, step {c.step_size * 1e3:g} ms x {c.substeps} RK4 sub-steps; "
            + ("waiting for a controller on " + self.cmd_sub.topic_name if c.loop.wait_for_controller else "starting"))

    # ------------------------------------------------------------------ start-up and polling
    def _ready(self) -> bool:
        if not self._named.open():
            return False
        if self.source is not None and (self.source.locked is None or self.source.others):
            return False  # command_source: first starts with exactly one command publisher
        if not self.loop.config.wait_for_controller:
            return True
        return self.cmd_sub.get_publisher_count() >= 1 and self._gate.open() and self._clock_gate.open()

    def _poll(self) -> None:
        now = time.monotonic()
        if self.loop.ended is not None:
            return
        if self.source is not None:
            note = self.source.on_graph(publisher_endpoints(self, self.cmd_sub.topic_name))
            if note:
                self.get_logger().info(note)
        if not self.loop.started:
            if self._ready():
                waits = self.loop.config.wait_for_controller
                self.get_logger().info(("controller connected; " if waits else "")
                                       + ("the clock starts with its first command"
                                          if waits and not self.loop.config.lockstep else "clock running"))
                self._publish([self.loop.start(now)])
                if self.loop.running:  # real time without wait_for_controller: the clock runs now
                    self._start_step_timer()
            return
        if self.loop.config.lockstep and self.source is None:  # with a source lock the others are refused
            self._check_single_controller()
        self._publish([self.loop.on_poll(now)])

    def _check_single_controller(self) -> None:
        """Lockstep is one state out, one command in: every command advances the plant a step,
        so a second command publisher (a second controller, a teleop, a replayed bag) breaks
        the protocol.  Warned and counted on /diagnostics; the plant does not pause, because a
        killed controller stays in the DDS graph for its lease (about 20 s here) and pausing
        would stall the restart it is waiting for."""
        names = publisher_names(self, self.cmd_sub.topic_name)
        self.command_publishers = len(names)
        if self.command_publishers > 1:
            self.get_logger().warning(
                f"lockstep: {self.command_publishers} publishers on {self.cmd_sub.topic_name} ({', '.join(names)}; "
                "a dead one stays listed for about 20 s); each command advances the plant one step, so exactly one "
                "controller may publish", throttle_duration_sec=5.0)

    # ------------------------------------------------------------------ stepping
    def _on_sourced_command(self, msg: Float64MultiArray, info: dict) -> None:
        """command_source: first: only the locked publisher's commands (protocol.source)."""
        if self.source.accept(info.get("publication_sequence_number")):
            self._on_command(msg)

    def _on_command(self, msg: Float64MultiArray) -> None:
        try:
            u = command_to_effort(msg, len(self.joints))
        except Rejected as exc:
            self.health.reject("command", str(exc))
            return
        was_running, was_awaiting = self.loop.running, self.loop.awaiting
        self._publish([self.loop.on_command(u, time.monotonic())])
        if was_awaiting and not self.loop.awaiting:
            self._grace_timer.cancel()  # the tick waiting for this command has stepped
        if self.loop.running and not was_running:
            self._start_step_timer()

    def _tick(self) -> None:
        was_awaiting = self.loop.awaiting
        self._publish(self.loop.on_tick(time.monotonic()))
        if self.loop.awaiting:
            self._grace_timer.reset()  # (re)armed: a full grace from this tick
        elif was_awaiting:
            self._grace_timer.cancel()  # an overrun wait ended at this tick: nothing left to wait for

    def _grace_over(self) -> None:
        self._grace_timer.cancel()
        self._publish([self.loop.on_grace_over(time.monotonic())])

    def _publish(self, states: Iterable[Optional[State]]) -> None:
        """Each state, after /clock = its time when the loop asks for it."""
        for s in states:
            if s is None:
                continue
            if s.clock:
                self.clock_pub.publish(Clock(clock=ns_to_stamp(s.t_ns)))
            self.state_pub.publish(self._state_out(s.t_ns, s.x, s.applied))
            if s.truth is not None and self.truth_pub is not None:
                self.truth_pub.publish(self._truth_out(s.t_ns, s.truth, s.applied))
            self._acks.tick()

    def _start_step_timer(self) -> None:
        """The real-time clock: a tick every period, and the one-shot grace timer its waits arm."""
        c = self.loop.config
        if c.real_time_factor > 1.0 or c.real_time_factor == 0.0:
            self.get_logger().warning(
                f"real_time_factor {c.real_time_factor:g}: faster than real time, the controller has less wall time "
                "per state; what it cannot answer in time is held here and skipped there (both counted); "
                "use lockstep to run faster than real time")
        for timer in (self._step_timer, self._grace_timer):
            if timer is not None:
                self.destroy_timer(timer)
        period = c.period_s()
        self._step_timer = self.create_timer(period, self._tick, clock=self.steady)
        grace = c.command_grace * period
        self._grace_timer = self.create_timer(grace if grace > 0.0 else 1.0, self._grace_over, clock=self.steady)
        self._grace_timer.cancel()

    def _notify(self, kind: str, level: int, text: str) -> None:
        """The loop's notifications in the log: a divergence at once, with the clock stopped and
        a /diagnostics report; the others at most every 5 s per kind."""
        if level == ERROR:
            for timer in (self._step_timer, self._grace_timer):
                if timer is not None:
                    timer.cancel()
            self.get_logger().error(text)
            self.publish_diagnostics()
            return
        self._log(kind, level, text)

    # ------------------------------------------------------------------ parameters
    def _prepare_params(self, new: PlantConfig) -> Callable[[], None]:
        """The runtime parameters (validated by their specs; nothing more to check):
        real_time_factor re-paces a running real-time plant; wait_for_node applies until the
        plant started."""
        old = self.params.config

        def commit() -> None:
            if new.wait_for_node != old.wait_for_node:
                self._named.rename(new.wait_for_node)
                self._acks.every = loop_ack_every(new.loop.lockstep, new.wait_for_node)
            if new.loop != old.loop:
                self.loop.reconfigure(new.loop)
                if self._step_timer is not None and self.loop.running:
                    self._start_step_timer()

        return commit

    def publish_diagnostics(self) -> None:
        """/diagnostics, about once a second (wall) and on demand: at once on a fault, and
        from the run tool at the end of a run, so that a bag holds the final counters."""
        several = self.loop.config.lockstep and self.command_publishers > 1
        refusing = self.source is not None and self.source.others
        node_warning = (self._named.waiting() if not self._named.opened else
                        f"commands refused from {', '.join(self.source.others)} (command_source: first)"
                        if refusing else
                        f"{self.command_publishers} command publishers: lockstep needs exactly one"
                        if several else None)
        source = {} if self.source is None else {
            "command source": self.source.locked[0] if self.source.locked else "none yet",
            "commands refused (other publishers)": self.source.refused,
            "other command publishers": ", ".join(self.source.others) or "none"}
        level, message = self.loop.status(time.monotonic(), node_warning)
        self.health.publish(level, message, {
            "mode": self.params.config.mode, "numerics": self.params.config.implementation, **self.loop.values(),
            "command publishers": self.command_publishers, **source, **self._acks.values(),
        })

    def executor_class(self) -> Callable[[], object]:
        """The executor to spin this node: rclpy's EventsExecutor (about 6x faster), except with
        command_source: first, whose sequence numbers only the SingleThreadedExecutor delivers."""
        return events_executor if self.source is None else SingleThreadedExecutor

    def scheduling(self) -> Scheduling:
        """thread_priority & co. for the process (run_node applies it): real time only."""
        c = self.params.config
        return loop_scheduling(self, c.scheduling, c.loop.lockstep)


def main(args: Optional[Sequence[str]] = None) -> None:
    sys.exit(run_node(PlantNode, args, schedule=PlantNode.scheduling, report=PlantNode.publish_diagnostics,
                      executor_for=PlantNode.executor_class))


if __name__ == "__main__":
    main()
