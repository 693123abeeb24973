"""The controller's loop protocol: which state to answer, when, and with what.

Each update uses the state sample and the reference sample of the same instant (the state's
stamp), which is what makes a lockstep run reproduce the offline simulation: DDS does not
order messages across topics, so a state whose reference has not arrived yet waits for it.

* Lockstep (LockstepPace): one update per new state, answered by one command; a state
  already answered (a re-sent one) is ignored, one older than it refused; states not one
  control period apart are counted (the law would adapt at the wrong speed).
* Real time (RealTimePace): an update as soon as a state arrives whose stamp is at or past
  (within 1 %) the next time of the control grid (1/control_rate apart on the states' time,
  anchored at the first update), so the law runs at control_rate on average whatever the
  plant's step; grid times passed without an update are counted as skipped.  ``on_tick`` (StateWatch) commands
  zero torque once when the states stop for ``state_timeout`` (wall time).
* The first update after a start or a time jump is made as soon as state and reference are
  there: a waiting plant starts its clock with that first command.
* A trip stops commanding the arm (zero or the last torque, trip.action), keeps the learned
  parameters, and answers every state so that lockstep goes on: on divergence (trip.max_error,
  trip.max_kappa) or before a joint's limit, by a margin (trip.position_margin,
  trip.velocity_margin), ahead of the arm's own stop there.
* The analysis-only internals are computed only for the updates whose ``~/state`` is due
  (state_publish_rate on the states' time) and wanted (someone subscribes).
* A wrong set-up is named once, with what to change: a state that waits more than 2 s for
  its reference (on different clocks: a node without use_sim_time), or, in real time, a
  state re-sent by a plant that waits for its answer (a lockstep plant).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Dict, NamedTuple, Optional, Tuple

from ..core.internals import SATURATED
from ..core.reference import ReferenceBuffer, SampledTrajectory
from ..core.safety import JointLimits, trip_reason
from ..core.timing import ns_to_seconds, seconds_to_ns
from ..core.tracking import Controller, Internals
from ..errors import StaleState
from .status import ERROR, OK, WARN, Notify, counter, labelled, quiet


REFERENCE_WAIT_S = 2.0  # wall seconds a state waits for its reference before the loop says why
CLOCKS_APART_NS = 10**12  # 1000 s between a state and the references: two clocks, not a late reference


@dataclass(frozen=True)
class ControllerLoopConfig:
    """The parameters the protocol reads (built by afc_ros.configuration.schema.ControllerConfig)."""

    lockstep: bool
    control_rate: float
    lambda_gains: Tuple[float, ...]
    trip_max_error: float = 0.0  # rad, 0 = off
    trip_max_kappa: float = 0.0  # rad/s, 0 = off
    trip_action: str = "zero"  # or "hold"
    trip_position_margin: float = 0.0  # within this of a joint's position limit, 0 = off
    trip_velocity_margin: float = 0.0  # beyond (1 - this) of a joint's velocity limit, 0 = off
    state_timeout: float = 0.1  # real time: wall s without a state before the zero command, 0 = never
    state_publish_rate: float = 1000.0  # Hz of ~/state on the states' time, 0 = never

    @property
    def period_ns(self) -> int:
        return seconds_to_ns(1.0 / self.control_rate)


@dataclass
class ControllerCounters:
    """What the loop counts; each field's label is its /diagnostics key."""

    updates: int = counter("updates")
    overruns: int = counter("overruns")  # updates that took longer than the control period
    reference_waits: int = counter("reference checks without a sample")
    duplicates: int = counter("duplicate states ignored")
    saturated: int = counter("saturated ticks")
    time_jumps: int = counter("time jumps back")
    stale_episodes: int = counter("state timeouts (zero torque)")
    starved: int = counter("reference timeouts (zero torque)")  # real time: states, but no reference sample
    trips: int = counter("trips")
    off_period: int = counter("states off the control period")
    skipped: int = counter("periods skipped between updates")


class Command(NamedTuple):
    """What to publish: the effort answering the state stamped ``t_ns``, and the internals
    for ``~/state`` when they are due (else None)."""

    effort: Tuple[float, ...]
    t_ns: int
    internals: Optional[Internals] = None


class LockstepPace:
    """When a lockstep loop updates: at every new state, and at a reference that answers a state
    waiting for it.  Consecutive states must be one control period apart, since each is
    answered and the law integrates over 1/control_rate; a plant stepping at another
    step_size would make it adapt at the wrong speed: counted and warned, not refused."""

    def __init__(self, config: ControllerLoopConfig, counters: ControllerCounters, notify: Notify) -> None:
        self._period_ns, self._rate = config.period_ns, config.control_rate
        self._counters, self._notify = counters, notify
        self._last_seen_ns: Optional[int] = None  # stamp of the newest state accepted
        self.off_gap_s = 0.0  # the last spacing off the control period

    def on_state(self, t_ns: int, resent: bool) -> None:
        last, self._last_seen_ns = self._last_seen_ns, t_ns
        if last is None or t_ns == last or t_ns - last == self._period_ns:
            return
        self._counters.off_period += 1
        self.off_gap_s = ns_to_seconds(t_ns - last)
        self._notify("off_period", WARN,
                     f"joint_states {self.off_gap_s * 1e3:g} ms apart, but control_rate {self._rate:g} Hz expects "
                     f"{self._period_ns / 1e6:g} ms: give the plant step_size = 1/control_rate "
                     f"({self._counters.off_period} so far)")

    def due(self, t_ns: int, first: bool) -> bool:
        return True

    def answers_on_reference(self, first: bool) -> bool:
        return True

    def updated(self, t_ns: int, first: bool) -> None:
        pass

    def restart(self) -> None:
        self._last_seen_ns = None


class RealTimePace:
    """When a real-time loop updates: at the first state at (within 1 %) or past the next time of
    the control grid (anchor + j / control_rate on the states' time, anchored at the first
    update after a start or a time jump); grid times passed without an update count as
    skipped.  A reference answers a waiting state only before the first update.  A state
    re-sent while it waits is a lockstep plant's: named once, with what to change."""

    def __init__(self, config: ControllerLoopConfig, counters: ControllerCounters,
                 say: Callable[[str, str], None]) -> None:
        self._period_ns, self._counters, self._say = config.period_ns, counters, say
        self._tol = self._period_ns // 100
        self._grid_ns = self._grid_index = self._due_ns = 0
        self.off_gap_s = 0.0  # lockstep only

    def on_state(self, t_ns: int, resent: bool) -> None:
        if resent:
            self._say("mode", f"joint_states re-sent t = {ns_to_seconds(t_ns):.3f} s, a state this real-time "
                              "controller does not answer (it falls between two times of its control grid): the "
                              "plant waits for an answer, so it runs in lockstep; give plant_node and "
                              "controller_node the same mode (config/realtime.yaml to both, or to neither)")

    def due(self, t_ns: int, first: bool) -> bool:
        return first or t_ns >= self._due_ns - self._tol

    def answers_on_reference(self, first: bool) -> bool:
        return first

    def updated(self, t_ns: int, first: bool) -> None:
        """``_due_ns`` becomes the first grid time after this update."""
        if first:
            self._grid_ns, consumed = t_ns, 0
        else:
            consumed = (t_ns + self._tol - self._grid_ns) // self._period_ns
            self._counters.skipped += max(consumed - self._grid_index - 1, 0)
        self._grid_index = consumed
        self._due_ns = self._grid_ns + (consumed + 1) * self._period_ns

    def restart(self) -> None:
        pass  # the next update is a first one: it anchors the grid again


class StateWatch:
    """Real time: when the states stop for state_timeout (wall), or they come but the reference
    ran out, zero torque once, and nothing more until control resumes.  Once, not
    repeatedly: the plant holds it, and a restarted plant must start its clock on an answer
    to its state, not on a stream of zeros.  (In lockstep the plant waits instead, and a
    command would advance it: the watch is off.)"""

    def __init__(self, timeout: float, counters: ControllerCounters, notify: Notify, n_joints: int) -> None:
        self.timeout, self._counters, self._notify = timeout, counters, notify
        self._zero = (0.0,) * n_joints
        self.safe = False  # commanding zero torque because the states stopped
        self.starved = False  # commanding zero torque because the reference ran out
        self._last_state_wall: Optional[float] = None
        self._last_update_wall: Optional[float] = None
        self._last_answer_wall: Optional[float] = None  # a state answered (updated, or tripped)

    def state(self, now: float) -> None:
        self._last_state_wall = now
        if self.safe:
            self.safe = False
            self._notify("resume", OK, "joint_states are back: control resumes")

    def answered(self, now: float) -> None:
        self._last_answer_wall = now
        if self.starved:
            self.starved = False
            self._notify("resume", OK, "reference samples again: control resumes")

    def updated(self, now: float) -> None:
        self._last_update_wall = now

    def restart(self) -> None:
        self.starved = False

    def stalled(self, now: float) -> bool:
        """Updated once, and not for a second of wall time."""
        return self._last_update_wall is not None and now - self._last_update_wall > 1.0

    def tick(self, now: float, last_ns: Optional[int], waiting: bool) -> Optional[Command]:
        if self.timeout <= 0.0 or self.safe or self._last_state_wall is None or last_ns is None:
            return None  # before the first update nothing was commanded: a zero would only start the plant's clock
        # the newest state, or the update it made (the first one can come long after its state: the reference was late)
        fresh = max(self._last_state_wall, self._last_update_wall or 0.0)
        if now - fresh > self.timeout:
            self.safe = True
            self._counters.stale_episodes += 1
            self._notify("stale", WARN, f"no joint_states for {self.timeout:g} s: commanded zero torque; control "
                                        "resumes with the next state")
            return Command(self._zero, last_ns)
        answered = self._last_answer_wall
        if self.starved or not waiting or answered is None or now - answered <= self.timeout:
            return None
        self.starved = True
        self._counters.starved += 1
        self._notify("starved", WARN, f"no reference sample for {self.timeout:g} s while joint_states come: commanded "
                                      "zero torque; control resumes with the next reference sample")
        return Command(self._zero, last_ns)


class ControllerLoop:
    """The protocol around one control law (see the module docstring): the inputs, the trip
    and the update are here; when to update is the pace's (LockstepPace, RealTimePace), the
    real-time watch of stopped states or references the StateWatch's.

    ``internals_wanted()``: does anyone read ``~/state`` (the node asks its publisher)?
    ``notify(kind, level, text)``: what the node should log.  ``hold``: while true the loop
    takes inputs but makes no update (the node waits for a named subscriber); ``retry()``
    then answers the pending state.
    """

    def __init__(self, law: Controller, config: ControllerLoopConfig, n_joints: int, *,
                 internals_wanted: Callable[[], bool] = lambda: True, notify: Notify = quiet,
                 limits: Optional[JointLimits] = None) -> None:
        self.law, self.config, self.n_joints = law, config, n_joints
        self.limits = limits if limits is not None and limits.any else None  # the arm's, for the limit trip
        self._internals_wanted, self._notify = internals_wanted, notify
        self.counters = ControllerCounters()
        self.references = ReferenceBuffer()
        self.hold = False
        self.pending: Optional[Tuple[int, Tuple[float, ...]]] = None  # newest state not yet used
        self.last_ns: Optional[int] = None  # stamp of the state used last
        self.tripped: Optional[str] = None  # why the loop stopped commanding the arm
        self.update_s = 0.0  # wall seconds in the law's updates
        self.last_effort: Tuple[float, ...] = (0.0,) * n_joints
        self._waiting_since: Optional[float] = None  # wall time a state began to wait for its reference
        self._said: Dict[str, str] = {}  # set-up warnings given this episode (reference_missing, _wait, mode)
        self._state_due_ns: Optional[int] = None  # stamp from which the next ~/state is due
        self.pace = LockstepPace(config, self.counters, notify) if config.lockstep else \
            RealTimePace(config, self.counters, self._say)
        self.watch = StateWatch(0.0 if config.lockstep else config.state_timeout, self.counters, notify, n_joints)
        self._configure(config)

    def _configure(self, config: ControllerLoopConfig) -> None:
        self.config = config
        self._period_s = 1.0 / config.control_rate
        rate = config.state_publish_rate
        self._state_every_ns = seconds_to_ns(1.0 / rate) if rate > 0.0 else None  # None: never
        self._trips_on = config.trip_max_error > 0.0 or config.trip_max_kappa > 0.0
        self._limit_trips_on = self.limits is not None and (config.trip_position_margin > 0.0
                                                            or config.trip_velocity_margin > 0.0)

    def reconfigure(self, config: ControllerLoopConfig) -> None:
        """Runtime changes (the trip bounds): the next check uses them."""
        self._configure(config)

    @property
    def safe(self) -> bool:
        """Real time: commanding zero torque because the states stopped."""
        return self.watch.safe

    @property
    def starved(self) -> bool:
        """Real time: commanding zero torque because the reference ran out."""
        return self.watch.starved

    # ------------------------------------------------------------------ inputs
    def on_state(self, t_ns: int, x: Tuple[float, ...], now: float) -> Optional[Command]:
        """A well-formed state stamped ``t_ns`` (``now``: wall time).  Returns the command, or
        None (ignored, refused: raises StaleState, or waiting for its reference / the grid)."""
        if self.last_ns is not None and t_ns == self.last_ns:
            self.counters.duplicates += 1  # already answered (a re-sent state): answering twice would break lockstep
            return None
        if self.last_ns is not None and t_ns < self.last_ns:
            # Older than the state answered last, and the clock did not jump back (that resets
            # last_ns): a stale or foreign message, never a reason to command the arm.
            raise StaleState("stamp going backwards")
        self.pace.on_state(t_ns, resent=self.last_ns is not None and self.pending is not None
                           and self.pending[0] == t_ns)
        self.pending = (t_ns, x)
        self.watch.state(now)
        if self.pace.due(t_ns, first=self.last_ns is None):
            return self._try_update(now)
        return None

    def on_reference(self, trajectory: SampledTrajectory, now: float) -> Optional[Command]:
        """A reference trajectory (absolute sample times); may answer a state that waited for it."""
        if self.last_ns is not None and trajectory.times_ns[0] >= self.last_ns:
            # not for one that starts in the past: it may be the new horizon of a clock jump whose
            # callback has not run yet, and pruning by the old time would drop it
            self.references.prune(self.last_ns)
        self.references.add(trajectory, self.last_ns)
        if self.pace.answers_on_reference(first=self.last_ns is None):
            return self._try_update(now)
        return None

    def retry(self, now: float) -> Optional[Command]:
        """After a hold (a named subscriber, an inactive controller): answer the state that
        waited, if it can be (in lockstep the plant waits at it)."""
        self._waiting_since = None  # a hold is not a wait for the reference
        return self._try_update(now) if self.pending is not None else None

    def on_tick(self, now: float) -> Optional[Command]:
        """Real time, every few ms of wall time: the StateWatch's zero command, if one is due."""
        command = self.watch.tick(now, self.last_ns, waiting=self.pending is not None)
        if command is not None:
            self.zero_commanded()
        return command

    def zero_commanded(self) -> None:
        """The arm holds zero torque, not the law's last command (a zero command outside the law,
        a restarted plant): the law's next command starts from none (its torque-rate limit, [C16]'s
        prediction), as at a start; what it learned stays."""
        self.law.forget_command()
        self.last_effort = (0.0,) * self.n_joints

    def on_time_jump(self, delta_ns: int, now_ns: int) -> None:
        """The clock went back by ``delta_ns`` (< 0) to ``now_ns`` (plant restart, bag loop): the
        loop starts over at the new time, the learned parameters kept (it is the same arm)."""
        self.counters.time_jumps += 1
        self.zero_commanded()  # the restarted plant holds no command
        self._said.clear()
        self._waiting_since = None
        self.watch.restart()
        self.pace.restart()
        old_ns = self.last_ns
        self.last_ns, self.pending, self._state_due_ns = None, None, None
        if old_ns is not None:
            # Drop the horizons of the old future, keep the new time's (the reference node may
            # have heard the jump first: its new horizon starts at or after now_ns).  Old ones
            # start within a horizon of old_ns: the midpoint of the jump separates the two
            # when the jump is over twice a horizon (doc/decisions/0012-time-jumps-back.md).
            self.references.forget_after(now_ns + max(old_ns - now_ns, 0) // 2)
        self._notify("time_jump", WARN, f"time jumped back by {-delta_ns / 1e9:.3f} s: following the new time "
                                        "(learned parameters kept)")

    def reset_trip(self) -> str:
        """Resume control after a trip; the check runs again on the next state."""
        if self.tripped is None:
            return "not tripped"
        message = f"trip reset (was {self.tripped})"
        self._notify("reset", WARN, message)
        self.tripped = None
        return message

    # ------------------------------------------------------------------ the law
    def _try_update(self, now: float) -> Optional[Command]:
        if self.pending is None or self.hold:
            return None
        t_ns, x = self.pending
        ref = self.references.sample(t_ns)
        if ref is None:
            self.counters.reference_waits += 1  # a reference check that found no sample for the state yet
            self._waiting_since = self._waiting_since if self._waiting_since is not None else now
            if now - self._waiting_since > REFERENCE_WAIT_S:
                # two kinds: a reference node slow to be discovered is named as missing first, and
                # when its reference then comes on another clock, that is named too
                missing = self.references.end_ns() is None
                self._say("reference_missing" if missing else "reference_wait", self.why_waiting())
            return None
        self.pending, self._waiting_since = None, None
        self._said.pop("reference_missing", None)
        self._said.pop("reference_wait", None)
        self.watch.answered(now)
        self.pace.updated(t_ns, first=self.last_ns is None)
        self.last_ns = t_ns
        c = self.config
        if self.tripped is None and self._trips_on:  # off: no cost
            reason = trip_reason(x, ref, c.lambda_gains, c.trip_max_error, c.trip_max_kappa)
            if reason is not None:
                self._trip(t_ns, reason)
        if self.tripped is None and self._limit_trips_on:  # before the arm's own stop at a limit
            reason = self.limits.trip_reason(x, c.trip_position_margin, c.trip_velocity_margin)
            if reason is not None:
                self._trip(t_ns, "limit: " + reason)
        if self.tripped is not None:
            # safe state: answer the state (lockstep goes on) without updating the law
            return Command((0.0,) * self.n_joints if c.trip_action == "zero" else self.last_effort, t_ns)
        publish = (self._state_every_ns is not None and (self._state_due_ns is None or t_ns >= self._state_due_ns)
                   and self._internals_wanted())  # internals nobody reads are not computed
        start = time.perf_counter()
        out = self.law.update(ns_to_seconds(t_ns), x, ref, record=publish)
        elapsed = time.perf_counter() - start
        self.update_s += elapsed
        self.counters.overruns += elapsed > self._period_s
        self.watch.updated(now)
        self.counters.updates += 1
        self.counters.saturated += bool(out.internals.get(SATURATED))
        self.last_effort = out.effort
        if not publish:
            return Command(out.effort, t_ns)
        self._state_due_ns = t_ns + self._state_every_ns
        return Command(out.effort, t_ns, out.internals)

    def _trip(self, t_ns: int, reason: str) -> None:
        self.tripped = f"t = {ns_to_seconds(t_ns):.3f} s: {reason}"
        self.counters.trips += 1
        if self.config.trip_action == "zero":
            self.zero_commanded()
        action = "zero torque" if self.config.trip_action == "zero" else "the last torque"
        self._notify("trip", ERROR, f"trip at {self.tripped}; commanding {action}, parameters kept; "
                                    "call reset_trip to resume")

    # ------------------------------------------------------------------ status
    def stalled(self, now: float) -> bool:
        """Updated once, and not for a second of wall time."""
        return self.watch.stalled(now)

    def status(self, now: float, off_period_since: int, node_warning: Optional[str] = None) -> Tuple[int, str]:
        """(level, message) for /diagnostics, the most urgent first: tripped, commanding zero
        for missing states, ``node_warning`` (what only the node sees: a subscriber it waits
        for, a second plant), no update yet or stalled, states off the period since the last
        report (``off_period_since``: the count then), else running."""
        if self.tripped is not None:
            return ERROR, f"tripped at {self.tripped}; call ~/reset_trip"
        if self.safe:
            return WARN, f"no joint_states for {self.config.state_timeout:g} s: commanding zero torque"
        if self.starved:
            return WARN, f"no reference sample for {self.config.state_timeout:g} s: commanding zero torque"
        if node_warning:
            return WARN, node_warning
        if "mode" in self._said:
            return WARN, self._said["mode"]
        stalled = self.stalled(now)
        if self.counters.updates == 0 or stalled:
            return WARN, (("stalled: " if stalled else "")
                          + (self.why_waiting() if self.pending else "waiting for joint_states"))
        if self.counters.off_period > off_period_since:
            return WARN, (f"states {self.pace.off_gap_s * 1e3:g} ms apart, control period "
                          f"{self.config.period_ns / 1e6:g} ms: plant step_size must be 1/control_rate")
        return OK, "running"

    def why_waiting(self) -> str:
        """Why the pending state has no reference sample, and what to change."""
        t_ns, end = self.pending[0], self.references.end_ns()
        if end is None:
            return (f"no reference for the state at t = {ns_to_seconds(t_ns):.3f} s: is reference_node running, "
                    "on the same ROS_DOMAIN_ID?")
        if abs(t_ns - end) > CLOCKS_APART_NS:
            return (f"the state is at t = {ns_to_seconds(t_ns):.3f} s "
                    f"but the reference at t = {ns_to_seconds(end):.3f} s: "
                    "they are on different clocks (sim time and wall time); the plant's states are on its /clock, "
                    "so reference_node and controller_node need use_sim_time:=true "
                    "(the scenario files set it)")
        return (f"no reference sample for t = {ns_to_seconds(t_ns):.3f} s "
                f"(references reach {ns_to_seconds(end):.3f} s; "
                "is reference_node running, with the same use_sim_time?)")

    def _say(self, kind: str, text: str) -> None:
        """A set-up warning, once per episode (a later update or a restart may clear it)."""
        if kind not in self._said:
            self._said[kind] = text
            self._notify(kind, WARN, text)

    def values(self) -> dict:
        """The counters under their /diagnostics labels, and the mean update time."""
        return {**labelled(self.counters), "mean update [us]": 1e6 * self.update_s / max(self.counters.updates, 1)}
