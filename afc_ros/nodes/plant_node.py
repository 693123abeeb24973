"""plant_node: integrates the two-link arm and publishes /joint_states and /clock.

Lockstep (default): the plant publishes the state of tick k (and /clock = t_k on every tick
that clock_publish_rate asks for), then advances exactly one step when the command for tick k
arrives, so a run is deterministic and equal
to the offline simulation.  Commands carry no stamp (the ros2_control interface), so the
protocol relies on strict alternation: one state out, one command in.  The plant starts
once a command publisher exists and every subscriber of its states is matched; while it
waits for a command it re-sends the current state every 0.5 s (a controller that started
late, or restarted, needs it; the controller answers each stamp exactly once, so a copy
never produces a second command).

Real-time: a steady-clock timer ticks every step_size / real_time_factor wall seconds; at a
tick the plant advances one step under the command that answered its latest state.  If that
command has not arrived, the plant waits for it up to command_grace of a period (the states'
stamps stay on the grid; only the wall instant of the step moves) and then steps with the
previous command (zero-order hold), counted as a held command.  With wait_for_controller the clock starts with the controller's first
command, answering the state at t = 0 (re-sent every 0.5 s until then): a controller that is
up but has no reference yet (discovery can take seconds) would otherwise leave the arm to
fall under gravity while the clock runs.
"""

from __future__ import annotations

import sys
import time
from typing import Optional, Sequence

from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from ..core.timing import ns_to_seconds, seconds_to_ns
from ..params import PLANT
from ..core.plant import SimulationDiverged
from ..scenario import build_plant, initial_state
from . import qos
from .common import ERROR, OK, WARN, Health, MatchGate, NamedSubscriber, log_numerics, run_node, steady_clock
from .messages import JointStateOut, Rejected, command_to_effort, ns_to_stamp
from .ros_params import NodeParameters

_POLL_S = 0.02
_RESEND_S = 0.5  # lockstep: re-send the current state after this long without a command


class PlantNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__("plant_node", **kwargs)
        self.steady = steady_clock()  # wall-clock timers (diagnostics, polling)
        self.params = NodeParameters(self, PLANT)
        p = self.params
        self.joints = list(p["joint_names"])
        self.plant = build_plant(p.values)  # compiled: the kernels are ready before any message
        log_numerics(self, p["implementation"])
        self.x = initial_state(p.values)
        self.step_ns = seconds_to_ns(p["step_size"])
        self.clock_every = max(1, round(1.0 / (p["clock_publish_rate"] * p["step_size"])))  # steps per /clock
        self.k = 0  # tick index: the state published last is at t = k * step_ns
        self.applied = (0.0,) * len(self.joints)  # torque over the step that ended at t_k
        self.lockstep = p["mode"] == "lockstep"
        self.started = False
        self.command: Optional[tuple] = None  # realtime: latest command
        self.fresh = False
        self.held = 0
        self.waited = 0  # realtime steps that waited (within command_grace) for their command
        self._awaiting = False  # realtime: a tick is waiting for the command of the latest state
        self.saturated = 0  # steps whose command exceeded effort_limit (the torque was clamped)
        self.timeout_steps = 0  # realtime steps at zero torque because commands had stopped
        self.unexpected = 0
        self._last_progress = time.monotonic()
        self._last_publish = 0.0
        self._last_command_wall = 0.0
        self.resent = 0
        self._step_timer = None
        self.diverged: Optional[str] = None  # why the simulation stopped for good
        self.command_publishers = 0  # lockstep: publishers of the command topic in the graph

        self.state_pub = self.create_publisher(JointState, qos.JOINT_STATES, qos.STATE)
        self._state_out = JointStateOut(self.joints)
        self.clock_pub = self.create_publisher(Clock, qos.CLOCK_TOPIC, qos.CLOCK)
        self.cmd_sub = self.create_subscription(Float64MultiArray, qos.COMMANDS, self._on_command,
                                                qos.per_tick(qos.COMMAND, self.lockstep))
        self.health = Health(self, "plant")
        self._gate = MatchGate(self, self.state_pub)
        self._clock_gate = MatchGate(self, self.clock_pub, optional=True)  # the sim-time nodes hear t = 0
        self._named = NamedSubscriber(self, p["wait_for_node"], (self.state_pub, self.clock_pub))
        self.late_steps = 0  # realtime: steps that started more than one period late
        self._last_step_wall: Optional[float] = None
        self._grace_timer = None  # realtime: one-shot, armed by a tick that waits for its command
        self.create_timer(_POLL_S, self._poll, clock=self.steady)
        self.create_timer(1.0, self.publish_diagnostics, clock=self.steady)
        self.params.on_change(self._apply_params)
        self.get_logger().info(
            f"{p['mode']} mode, step {p['step_size'] * 1e3:g} ms x {p['substeps']} RK4 sub-steps; "
            + ("waiting for a controller on " + self.cmd_sub.topic_name if p["wait_for_controller"] else "starting"))

    # ------------------------------------------------------------------ start-up
    def _ready(self) -> bool:
        """The wait_for_node subscribes to our states and /clock; a controller publishes
        commands to us, and every subscriber the graph knows of our states and of /clock is
        matched (a sim-time node that misses the clock's start lags)."""
        if not self._named.open():
            return False
        if not self.params["wait_for_controller"]:
            return True
        return self.cmd_sub.get_publisher_count() >= 1 and self._gate.open() and self._clock_gate.open()

    def _start(self) -> None:
        self.started = True
        self._last_progress = self._last_command_wall = time.monotonic()
        waits = self.params["wait_for_controller"]
        self.get_logger().info(("controller connected; " if waits else "")
                               + ("the clock starts with its first command" if waits and not self.lockstep
                                  else "clock running"))
        self._publish()
        if not self.lockstep and not waits:
            self._start_step_timer(self.params["real_time_factor"])

    def _running_realtime(self) -> bool:
        return not self.lockstep and self._step_timer is not None

    def _poll(self) -> None:
        if self.diverged is not None:
            return
        if not self.started:
            if self._ready():
                self._start()
            return
        if self._running_realtime():
            if self._commands_timed_out():
                zero = self.params["on_command_timeout"] == "zero" or self.command is None
                self.get_logger().warning("realtime: no command received for the last "
                                          f"{self.params['command_timeout']:g} s; applying "
                                          + ("zero torque" if zero else "the last command"),
                                          throttle_duration_sec=5.0)
            return
        if self.lockstep:
            self._check_single_controller()
        # lockstep, or real time before the first command: the state at t_k awaits its command
        waited = time.monotonic() - self._last_progress
        if waited > self.params["command_timeout"]:
            self.get_logger().warning(
                f"no command for the state at t = {ns_to_seconds(self.k * self.step_ns):.3f} s "
                f"after {waited:.1f} s; is the controller running?", throttle_duration_sec=5.0)
        if time.monotonic() - self._last_publish > _RESEND_S:
            # A controller that (re)started after this state went out never saw it.  A controller
            # that did see it ignores the copy (it answers every stamp once), so this is safe.
            self.resent += 1
            self._publish(resend=True)

    def _check_single_controller(self) -> None:
        """Lockstep is one state out, one command in: every command advances the plant a step,
        so a second command publisher (a second controller, a teleop, a replayed bag) breaks
        the protocol.  Warned and counted on /diagnostics; the plant does not pause, because a
        killed controller stays in the DDS graph for its lease (about 20 s here) and pausing
        would stall the restart it is waiting for."""
        self.command_publishers = self.count_publishers(self.cmd_sub.topic_name)
        if self.command_publishers > 1:
            self.get_logger().warning(
                f"lockstep: {self.command_publishers} publishers on {self.cmd_sub.topic_name} (a dead one stays "
                "listed for about 20 s); each command advances the plant one step, so exactly one controller "
                "may publish", throttle_duration_sec=5.0)

    # ------------------------------------------------------------------ stepping
    def _on_command(self, msg: Float64MultiArray) -> None:
        try:
            u = command_to_effort(msg, len(self.joints))
        except Rejected as exc:
            self.health.reject("command", str(exc))
            return
        if not self.started or self.diverged is not None:
            self.unexpected += 1
            return
        if self.lockstep:
            self._advance(u)
            return
        self.command, self.fresh = u, True
        self._last_command_wall = time.monotonic()
        if self._awaiting:  # the tick waiting for this command: step now (the grace timer is armed)
            self._grace_timer.cancel()
            self._awaiting = False
            self.waited += 1
            self._realtime_advance()
        elif self._step_timer is None:
            self.get_logger().info("first command: clock running")
            self._start_step_timer(self.params["real_time_factor"])

    def _advance(self, u: Sequence[float]) -> None:
        """One plant step from t_k under u, then publish tick k+1."""
        self.applied, clamped = self.plant.actuate(u)
        self.saturated += clamped
        try:
            self.x = self.plant.step(ns_to_seconds(self.k * self.step_ns), self.x, u)
        except SimulationDiverged as exc:
            self._stop_diverged(str(exc))
            return
        self.k += 1
        self._last_progress = time.monotonic()
        self._publish()

    def _stop_diverged(self, reason: str) -> None:
        """The simulated arm has no finite state any more: stop the clock and the states for
        good (the last published state stays the last one), and say so, instead of a traceback
        or a NaN state.  A real-time controller sees its states stop (state_timeout) and goes
        safe; a lockstep one waits, as for any plant that stops answering."""
        self.diverged = reason
        self._awaiting = False
        if self._step_timer is not None:
            self._step_timer.cancel()
        self.get_logger().error(f"simulation diverged, stopped at the last finite state: {reason}; "
                                "restart plant_node (an effort_limit prevents this)")
        self.publish_diagnostics()  # now, not at the next 1 s report

    def _publish(self, resend: bool = False) -> None:
        """The state at t_k, after /clock = t_k on every clock_every-th step (and on a re-send)."""
        self._last_publish = time.monotonic()
        t_ns = self.k * self.step_ns
        if resend or self.k % self.clock_every == 0:
            self.clock_pub.publish(Clock(clock=ns_to_stamp(t_ns)))
        self.state_pub.publish(self._state_out(t_ns, self.x, self.applied))

    def _start_step_timer(self, rtf: float) -> None:
        if rtf > 1.0 or rtf == 0.0:
            self.get_logger().warning(
                f"real_time_factor {rtf:g}: faster than real time, the controller has less wall time per "
                "state; what it cannot answer in time is held here and skipped there (both counted); "
                "use lockstep to run faster than real time")
        if self._step_timer is not None:
            self.destroy_timer(self._step_timer)
        period = self.params["step_size"] / rtf if rtf > 0.0 else 0.0
        self._step_timer = self.create_timer(period, self._realtime_step, clock=self.steady)
        if self._grace_timer is not None:
            self.destroy_timer(self._grace_timer)
            self._grace_timer = None
        grace = self.params["command_grace"] * period
        if grace > 0.0:
            self._grace_timer = self.create_timer(grace, self._grace_over, clock=self.steady)
            self._grace_timer.cancel()

    def _realtime_step(self) -> None:
        """A tick: step now if the latest state's command is in (or commands stopped), else
        wait for it up to command_grace of a period."""
        if self.diverged is not None:
            return
        now = time.monotonic()
        rtf = self.params["real_time_factor"]
        if self._last_step_wall is not None and rtf > 0.0 and now - self._last_step_wall > 2.0 * self.params["step_size"] / rtf:
            self.late_steps += 1  # an overrun: the loop could not keep the pace
        self._last_step_wall = now
        if self._awaiting:  # the previous tick's wait outlasted a period (an overrun): give it up
            self._grace_over()
        if self.fresh or self._grace_timer is None or self._commands_timed_out():
            self._realtime_advance()
        else:
            self._awaiting = True
            self._grace_timer.reset()

    def _grace_over(self) -> None:
        """command_grace passed without the command: step with the previous one (held)."""
        if self._grace_timer is not None:
            self._grace_timer.cancel()
        if self._awaiting:
            self._awaiting = False
            self._realtime_advance()

    def _realtime_advance(self) -> None:
        if self.diverged is not None:
            return
        if not self.fresh:
            self.held += 1
        self.fresh = False
        zero = (0.0,) * len(self.joints)
        if self._commands_timed_out() and self.params["on_command_timeout"] == "zero":
            self.timeout_steps += 1
            self._advance(zero)  # the controller is gone or silent: the actuators let go
        else:
            self._advance(self.command or zero)

    def _commands_timed_out(self) -> bool:
        return time.monotonic() - self._last_command_wall > self.params["command_timeout"]

    # ------------------------------------------------------------------ parameters
    def _apply_params(self, values: dict, changed: dict) -> None:
        """The runtime parameters: real_time_factor re-paces a running real-time plant;
        wait_for_node applies until the plant started."""
        if "wait_for_node" in changed:
            self._named.rename(values["wait_for_node"])
        if "real_time_factor" in changed and self._running_realtime():
            self._start_step_timer(values["real_time_factor"])

    def publish_diagnostics(self) -> None:
        """/diagnostics, about once a second (wall) and on demand: at once on a fault, and
        from the run tool at the end of a run, so that a bag holds the final counters."""
        t = ns_to_seconds(self.k * self.step_ns)
        waiting = (self.started and not self._running_realtime()
                   and time.monotonic() - self._last_progress > self.params["command_timeout"])
        silent = self._running_realtime() and self._commands_timed_out()
        several = self.lockstep and self.command_publishers > 1
        message = (f"simulation diverged: {self.diverged}" if self.diverged is not None else
                   self._named.waiting() if not self._named.opened else
                   "waiting for a controller" if not self.started else
                   f"{self.command_publishers} command publishers: lockstep needs exactly one" if several else
                   "waiting for a command" if waiting else
                   f"no command for {self.params['command_timeout']:g} s: "
                   + ("zero torque" if self.params["on_command_timeout"] == "zero" else "holding the last command")
                   if silent else "running")
        level = ERROR if self.diverged is not None else WARN if (waiting or silent or several or not self.started) else OK
        self.health.publish(level, message, {
            "mode": self.params["mode"], "numerics": self.params["implementation"], "sim time [s]": t, "steps": self.k,
            "held commands": self.held, "steps that waited for their command": self.waited,
            "late steps (overruns)": self.late_steps,
            "commands before start or after divergence": self.unexpected, "states re-sent": self.resent,
            "saturated steps": self.saturated, "command timeout steps": self.timeout_steps,
            "command publishers": self.command_publishers,
        })


def main(args: Optional[Sequence[str]] = None) -> None:
    sys.exit(run_node(PlantNode, args))


if __name__ == "__main__":
    main()
