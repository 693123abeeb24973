"""controller_node: the control law (afc, pd or ct) between /joint_states and the effort command.

Each update uses the state sample and the reference sample of the same instant (the state's
stamp), which is what makes a lockstep run reproduce the offline simulation: DDS does not
order messages across topics, so a state whose reference has not arrived yet waits for it.

Lockstep: one update per new state sample, answered by one command.  Real-time: an update
as soon as a state arrives whose stamp is at or past the next time of the control grid
(1/control_rate apart on the states' time, anchored at the first update), so the law runs at
``control_rate`` of the plant's time on average whatever the plant's step, one loop delay
after the measurement; states in between are not answered, grid times passed without an
update are counted as skipped.  A steady-clock watchdog commands zero
torque once when the states stop (``state_timeout``).  The first update after a start or a
time jump is made as soon as state and reference are there: a waiting plant starts its
clock with that first command.

~/state (the law's internals) goes out at ``state_publish_rate`` on the states' time; the
analysis-only internals are computed only for the updates that publish them.
"""

from __future__ import annotations

import sys
import time
from typing import Optional, Sequence, Tuple

from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from ..core.reference import ReferenceBuffer
from ..core.safety import trip_reason
from ..core.timing import ns_to_seconds, seconds_to_ns
from ..params import CONTROLLER, ParameterError
from ..scenario import afc_params, build_controller
from . import qos
from .common import (ERROR, OK, WARN, Health, MatchGate, NamedSubscriber, log_numerics, on_time_jump_back, run_node,
                     steady_clock)
from .messages import CommandOut, LabelledArrayOut, Rejected, joint_state_to_x, trajectory_to_sampled
from .ros_params import NodeParameters

STALE_CHECK_S = 0.01  # wall seconds between realtime checks for states that stopped


class ControllerNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__("controller_node", **kwargs)
        self.steady = steady_clock()  # wall-clock timers (diagnostics, polling)
        self.params = NodeParameters(self, CONTROLLER)
        p = self.params
        self.joints = list(p["joint_names"])
        self.kind = p["controller_type"]
        self.law = build_controller(p.values)  # compiled: the kernels are ready before any message
        log_numerics(self, p["implementation"])
        self.lockstep = p["mode"] == "lockstep"
        self.references = ReferenceBuffer()
        self.pending: Optional[Tuple[int, tuple]] = None  # newest state not yet used
        self.last_ns: Optional[int] = None  # stamp of the state used last
        self.unsent: Optional[Tuple[float, ...]] = None  # first command awaiting a matched plant
        self._plant_matched = False
        self.ticks = self.reference_waits = self.duplicates = self.saturated = 0
        self.time_jumps = 0
        self.off_period = 0  # lockstep: states not one control period after the previous one
        self.skipped = 0  # realtime: control-grid times passed without an update
        self._grid_ns = self._grid_index = self._due_ns = 0  # realtime: see _advance_grid
        self._last_seen_ns: Optional[int] = None  # stamp of the newest state accepted
        self.stale_episodes = 0  # realtime: times the states stopped for state_timeout
        self.trips = 0
        self.tripped: Optional[str] = None  # why the controller stopped commanding the arm
        self._last_effort = (0.0,) * len(self.joints)
        self._last_state_wall: Optional[float] = None
        self._safe = False  # commanding zero torque because the states stopped
        self.update_s = 0.0
        self._state_out = LabelledArrayOut()
        self._command_out = CommandOut()
        rate = p["state_publish_rate"]
        self._state_every_ns = seconds_to_ns(1.0 / rate) if rate > 0.0 else None  # None: never
        self._state_due_ns: Optional[int] = None  # stamp from which the next ~/state goes out
        self._rate_mark = (time.monotonic(), 0, None)

        self.cmd_pub = self.create_publisher(Float64MultiArray, qos.COMMANDS, qos.COMMAND)
        self.state_pub = self.create_publisher(Float64MultiArray, qos.CONTROLLER_STATE, qos.STATE)
        self.state_sub = self.create_subscription(JointState, qos.JOINT_STATES, self._on_state,
                                                  qos.per_tick(qos.STATE, self.lockstep))
        self.create_subscription(JointTrajectory, qos.REFERENCE_TOPIC, self._on_reference, qos.inbound(qos.REFERENCE))
        self.health = Health(self, "control loop")
        self._jump_handle = on_time_jump_back(self, self._on_time_jump_back)
        self.create_service(Trigger, "~/reset_trip", self._on_reset_trip)
        self._gate = MatchGate(self, self.cmd_pub)
        self._named = NamedSubscriber(self, p["wait_for_node"], (self.cmd_pub, self.state_pub))
        self.state_publishers: list = []  # lockstep: the nodes publishing joint_states, when more than one
        self.overruns = 0  # updates that took longer than the control period
        self._period_s = 1.0 / p["control_rate"]
        self._period_ns = seconds_to_ns(self._period_s)
        self._off_gap_s = 0.0
        self._off_reported = 0  # off_period at the last periodic report
        self._last_update_wall: Optional[float] = None
        self._flush_timer = self.create_timer(0.005, self._flush_unsent, clock=self.steady)
        if not self.lockstep and p["state_timeout"] > 0.0:
            # wall clock: with the plant gone, /clock (and so sim time) stops too
            self.create_timer(STALE_CHECK_S, self._check_stale, clock=self.steady)
        self.create_timer(1.0, self._periodic_diagnostics, clock=self.steady)
        self.params.on_change(self._apply_params)
        self.get_logger().info(f"{self.kind} law, {p['mode']} mode, {p['control_rate']:g} Hz")

    # ------------------------------------------------------------------ inputs
    def _on_state(self, msg: JointState) -> None:
        try:
            t_ns, x = joint_state_to_x(msg, self.joints)
        except Rejected as exc:
            self.health.reject("joint_states", str(exc))
            return
        if self.last_ns is not None and t_ns == self.last_ns:
            self.duplicates += 1  # already answered (a re-sent state): answering twice would break lockstep
            return
        if self.last_ns is not None and t_ns < self.last_ns:
            # Older than the state answered last, and the clock did not jump back (that resets
            # last_ns): a stale or foreign message, never a reason to command the arm.
            self.health.reject("joint_states", "stamp going backwards")
            return
        if self.lockstep:
            self._check_period(t_ns)
        self.pending = (t_ns, x)
        self._last_state_wall = time.monotonic()
        if self._safe:
            self._safe = False
            self.get_logger().info("joint_states are back: control resumes")
        if self.lockstep or self.last_ns is None or t_ns >= self._due_ns - self._period_ns // 100:
            self._try_update()  # real time: the first state at (within 1 %) or past the next grid time

    def _check_period(self, t_ns: int) -> None:
        """Lockstep: consecutive states must be one control period apart, since each is
        answered and the law integrates over 1/control_rate; a plant stepping at another
        step_size (another process, another file) would make it adapt at the wrong speed.
        Counted and warned, not refused.  (In real time the controller answers the first state
        at or past each control-grid time, whatever the plant's step; grid times without an
        update are counted as skipped.)"""
        last, self._last_seen_ns = self._last_seen_ns, t_ns
        if last is None or t_ns == last or t_ns - last == self._period_ns:
            return
        self.off_period += 1
        self._off_gap_s = ns_to_seconds(t_ns - last)
        self.get_logger().warning(
            f"joint_states {self._off_gap_s * 1e3:g} ms apart, but control_rate {self.params['control_rate']:g} Hz "
            f"expects {self._period_ns / 1e6:g} ms: give the plant step_size = 1/control_rate "
            f"({self.off_period} so far)", throttle_duration_sec=5.0)

    def _trip(self, t_ns: int, reason: str) -> None:
        self.tripped = f"t = {ns_to_seconds(t_ns):.3f} s: {reason}"
        self.trips += 1
        self.get_logger().error(f"divergence trip at {self.tripped}; commanding "
                                + ("zero torque" if self.params["trip.action"] == "zero" else "the last torque")
                                + f", parameters kept; call {self.get_fully_qualified_name()}/reset_trip to resume")
        self.publish_diagnostics()  # now, not at the next 1 s report: a short run may end before it

    def _on_reset_trip(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """Resume control after a trip; the check runs again on the next state."""
        response.success = True
        if self.tripped is None:
            response.message = "not tripped"
        else:
            response.message = f"trip reset (was {self.tripped})"
            self.get_logger().warning(response.message)
            self.tripped = None
        return response

    def _check_stale(self) -> None:
        """realtime: no new state for state_timeout (wall) -> command zero torque once, and
        nothing more until a state comes; the plant would otherwise hold the last torque on an
        arm nobody watches.  Once, not repeatedly: the plant holds it, and a restarted plant
        must start its clock on an answer to its state, not on a stream of zeros.  (In
        lockstep the plant waits instead, and a command would advance it.)"""
        if self._safe or self._last_state_wall is None or self.last_ns is None:
            return  # before the first update nothing was commanded: a zero would only start the plant's clock
        # the newest state, or the update it made (the first one can come long after its state: the reference was late)
        fresh = max(self._last_state_wall, self._last_update_wall or 0.0)
        if time.monotonic() - fresh <= self.params["state_timeout"]:
            return
        self._safe = True
        self.stale_episodes += 1
        self.get_logger().warning(f"no joint_states for {self.params['state_timeout']:g} s: commanded zero "
                                  "torque; control resumes with the next state")
        self._send((0.0,) * len(self.joints))

    def _on_time_jump_back(self, delta_ns: int) -> None:
        """/clock went back (plant restart, bag loop): the loop starts over at the new time.
        The learned parameters are kept: it is the same arm (doc/decisions.md, "Time jumps")."""
        self.time_jumps += 1
        old_ns = self.last_ns
        self.last_ns, self.pending, self._last_seen_ns, self._state_due_ns = None, None, None, None
        if old_ns is not None:
            # Drop the horizons of the old future, keep the new time's: the reference node may
            # have heard the jump first, and its new horizon be here already (ReferenceBuffer).
            now_ns = self.get_clock().now().nanoseconds
            self.references.forget_after(now_ns + max(old_ns - now_ns, 0) // 2)
        self.get_logger().warning(f"time jumped back by {-delta_ns / 1e9:.3f} s: following the new time "
                                  "(learned parameters kept)")

    def _on_reference(self, msg: JointTrajectory) -> None:
        try:
            trajectory = trajectory_to_sampled(msg, self.joints)
        except Rejected as exc:
            self.health.reject("reference", str(exc))
            return
        if self.last_ns is not None and trajectory.times_ns[0] >= self.last_ns:
            # not for one that starts in the past: it may be the new horizon of a clock jump whose
            # callback has not run yet, and pruning by the old time would drop it
            self.references.prune(self.last_ns)
        self.references.add(trajectory, self.last_ns)
        if self.lockstep or self.last_ns is None:
            self._try_update()

    # ------------------------------------------------------------------ the law
    def _try_update(self) -> None:
        if self.pending is None or not self._named.open():  # wait_for_node: retried by _flush_unsent
            return
        t_ns, x = self.pending
        ref = self.references.sample(t_ns)
        if ref is None:
            self.reference_waits += 1  # a reference check that found no sample for the state yet
            return
        self.pending = None
        if not self.lockstep:
            self._advance_grid(t_ns)
        self.last_ns = t_ns
        p = self.params
        if self.tripped is None and (p["trip.max_error"] > 0.0 or p["trip.max_kappa"] > 0.0):  # off: no cost
            reason = trip_reason(x, ref, p["lambda_gains"], p["trip.max_error"], p["trip.max_kappa"])
            if reason is not None:
                self._trip(t_ns, reason)
        if self.tripped is not None:
            # safe state: answer the state (lockstep goes on) without updating the law
            self._send((0.0,) * len(self.joints) if p["trip.action"] == "zero" else self._last_effort)
            return
        publish = (self._state_every_ns is not None and (self._state_due_ns is None or t_ns >= self._state_due_ns)
                   and self.state_pub.get_subscription_count() > 0)  # internals nobody reads are not computed
        start = time.perf_counter()
        out = self.law.update(ns_to_seconds(t_ns), x, ref, record=publish)
        elapsed = time.perf_counter() - start
        self.update_s += elapsed
        self.overruns += elapsed > self._period_s
        self._last_update_wall = time.monotonic()
        self.ticks += 1
        self.saturated += bool(out.internals.get("saturated"))
        self._last_effort = out.effort
        self._send(out.effort)
        if publish:
            self.state_pub.publish(self._state_out(t_ns, out.internals))
            self._state_due_ns = t_ns + self._state_every_ns

    def _advance_grid(self, t_ns: int) -> None:
        """Real time: the control grid (anchor + j / control_rate, anchored at the first update
        after a start or a time jump) whose times the updates follow, so the law runs at
        control_rate on average whatever the plant's step; ``_due_ns`` becomes the first grid
        time after this update, and grid times passed without an update count as skipped."""
        tol = self._period_ns // 100
        if self.last_ns is None:
            self._grid_ns, consumed = t_ns, 0
        else:
            consumed = (t_ns + tol - self._grid_ns) // self._period_ns
            self.skipped += max(consumed - self._grid_index - 1, 0)
        self._grid_index = consumed
        self._due_ns = self._grid_ns + (consumed + 1) * self._period_ns

    def _send(self, effort: Sequence[float]) -> None:
        """Publish a command; the first one waits until the plant's subscription is matched."""
        if self._plant_matched:
            self.cmd_pub.publish(self._command_out(effort))
        elif self._gate.open():
            self._flush_timer.cancel()  # matched once: the retry timer has done its job
            self._plant_matched, self.unsent = True, None  # a newer command supersedes a held one
            self.cmd_pub.publish(self._command_out(effort))
        else:
            self.unsent = tuple(effort)  # a lost first command would stall the lockstep loop for good

    def _flush_unsent(self) -> None:
        """Until the first command is out: the first update, once the wait_for_node is matched,
        and the first command, once the plant is."""
        if self.last_ns is None and self.pending is not None:
            self._try_update()
        if self.unsent is not None and self._gate.open():
            effort, self.unsent = self.unsent, None
            self._send(effort)

    # ------------------------------------------------------------------ parameters
    def _apply_params(self, values: dict, changed: dict) -> None:
        """The runtime parameters: adaptation gains afc.eta_* of the adaptive law, the trip
        bounds trip.* (read from the table at every check, nothing to rebuild), and
        wait_for_node until the first update."""
        if "wait_for_node" in changed:
            self._named.rename(values["wait_for_node"])
        if not any(name.startswith("afc.") for name in changed):
            return
        if self.kind != "afc":
            raise ParameterError(f"afc.* parameters have no effect on the {self.kind} law")
        self.law.params = afc_params(values)

    def _periodic_diagnostics(self) -> None:
        """The 1 Hz report; it alone moves the windows of the rates and of the off-period WARN,
        so an extra report on demand does not shorten them."""
        if self.lockstep:
            self._check_single_plant()
        self.publish_diagnostics()
        self._rate_mark = (time.monotonic(), self.ticks, ns_to_seconds(self.last_ns) if self.last_ns is not None else None)
        self._off_reported = self.off_period

    def _check_single_plant(self) -> None:
        """Lockstep answers every state: a second plant on the domain (a stray process, a
        replayed bag) makes the law follow two arms at once, seen as time jumps back and forth.
        Named in a warning and on /diagnostics, as the plant names a second controller."""
        infos = self.get_publishers_info_by_topic(self.state_sub.topic_name)
        self.state_publishers = sorted(f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in infos) \
            if len(infos) > 1 else []
        if self.state_publishers:
            self.get_logger().warning(
                f"lockstep: {len(infos)} publishers on {self.state_sub.topic_name} ({', '.join(self.state_publishers)}; "
                "a dead one stays listed for about 20 s); every state is answered, so exactly one plant may publish",
                throttle_duration_sec=5.0)

    def publish_diagnostics(self) -> None:
        """/diagnostics, about once a second (wall) and on demand: at once on a fault, and
        from the run tool at the end of a run, so that a bag holds the final counters."""
        now = time.monotonic()
        mark_wall, mark_ticks, mark_t = self._rate_mark
        t = ns_to_seconds(self.last_ns) if self.last_ns is not None else None
        wall_rate = (self.ticks - mark_ticks) / max(now - mark_wall, 1e-9)
        sim_rate = ((self.ticks - mark_ticks) / (t - mark_t)) if (t is not None and mark_t is not None and t > mark_t) else 0.0
        stalled = self._last_update_wall is not None and now - self._last_update_wall > 1.0
        if self.tripped is not None:
            level, message = ERROR, f"tripped at {self.tripped}; call ~/reset_trip"
        elif self._safe:
            level, message = WARN, f"no joint_states for {self.params['state_timeout']:g} s: commanding zero torque"
        elif not self._named.opened:
            level, message = WARN, self._named.waiting()
        elif self.state_publishers:
            level, message = WARN, (f"{len(self.state_publishers)} joint_states publishers "
                                    f"({', '.join(self.state_publishers)}): lockstep needs exactly one plant")
        elif self.ticks == 0 or stalled:
            end = self.references.end_ns()
            waiting = (f"no reference sample for t = {ns_to_seconds(self.pending[0]):.3f} s (references reach "
                       f"{'nothing' if end is None else f'{ns_to_seconds(end):.3f} s'}; is reference_node running, "
                       "with the same use_sim_time?)") if self.pending else "waiting for joint_states"
            level, message = WARN, ("stalled: " if stalled else "") + waiting
        elif self.off_period > self._off_reported:  # since the last report
            level, message = WARN, (f"states {self._off_gap_s * 1e3:g} ms apart, control period "
                                    f"{self._period_ns / 1e6:g} ms: plant step_size must be 1/control_rate")
        else:
            level, message = OK, "running"
        self.health.publish(level, message, {
            "controller": self.kind, "mode": self.params["mode"], "numerics": self.params["implementation"],
            "updates": self.ticks,
            "achieved rate [Hz, state time]": sim_rate, "updates per wall second": wall_rate,
            "mean update [us]": 1e6 * self.update_s / max(self.ticks, 1), "overruns": self.overruns,
            "reference checks without a sample": self.reference_waits,
            "duplicate states ignored": self.duplicates, "saturated ticks": self.saturated,
            "time jumps back": self.time_jumps, "state timeouts (zero torque)": self.stale_episodes,
            "trips": self.trips, "states off the control period": self.off_period,
            "periods skipped between updates": self.skipped,
            "joint_states publishers": len(self.state_publishers) or self.state_sub.get_publisher_count(),
        })


def main(args: Optional[Sequence[str]] = None) -> None:
    sys.exit(run_node(ControllerNode, args))


if __name__ == "__main__":
    main()
