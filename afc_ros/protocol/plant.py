"""The plant's loop protocol: when to step the arm, under which torque, and what to publish.

* Lockstep: the plant publishes the state of tick k, then advances exactly one step when a
  command arrives (commands carry no stamp, the ros2_control interface, so the protocol is
  strict alternation: one state out, one command in).  While it waits it re-sends the
  current state every 0.5 s: a controller that started late, or restarted, needs it, and the
  controller answers each stamp once, so a copy never produces a second command.
* Real time: a tick every step_size / real_time_factor of wall time steps the arm under the
  command that answered the latest state.  If that command is not in yet, the tick waits
  for it up to command_grace of a period (``on_grace_over`` ends the wait), then steps with
  the previous command (zero-order hold), counted as held.  With wait_for_controller the
  clock starts with the first command.  Commands that stopped for command_timeout give zero
  torque (on_command_timeout: zero) or hold the last one.
* A step whose integration fails stops the plant for good at its last finite state.
* Behind a robot's interface (core.interface.RobotInterface) the published state is what the
  robot measures (``seen``; the simulated truth is ``x``), a real-time cycle without a fresh
  command counts towards the robot's watchdog, and a watchdog stop ends the loop as the robot
  reports it (``stopped``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, NamedTuple, Optional, Tuple

import numpy as np

from ..core.plant import Plant
from ..core.timing import ns_to_seconds, seconds_to_ns
from ..errors import SimulationDiverged
from .status import ERROR, OK, WARN, Notify, counter, labelled, quiet

RESEND_S = 0.5  # lockstep, and real time before the first command: re-send the state after this long


@dataclass(frozen=True)
class PlantLoopConfig:
    """The parameters the protocol reads (built by afc_ros.configuration.schema.PlantConfig)."""

    lockstep: bool
    step_size: float
    clock_publish_rate: float = 100.0
    real_time_factor: float = 1.0
    wait_for_controller: bool = True
    command_timeout: float = 1.0  # wall s
    on_command_timeout: str = "zero"  # or "hold"
    command_grace: float = 0.5  # fraction of a real-time period

    def period_s(self) -> float:
        """Wall seconds between real-time ticks (0: as fast as possible)."""
        return self.step_size / self.real_time_factor if self.real_time_factor > 0.0 else 0.0


@dataclass
class PlantCounters:
    """What the loop counts; each field's label is its /diagnostics key."""

    held: int = counter("held commands")
    waited: int = counter("steps that waited for their command")
    late: int = counter("late steps (overruns)")  # real-time ticks more than two periods apart
    unexpected: int = counter("commands before start or after divergence")
    resent: int = counter("states re-sent")
    saturated: int = counter("saturated steps")  # the command exceeded effort_limit: the torque was clamped
    timeout_steps: int = counter("command timeout steps")  # real-time steps at zero torque: commands stopped


class State(NamedTuple):
    """What to publish: the state at ``t_ns`` as the robot reports it, with the torque applied
    over the step that ended there, after /clock = t_ns if ``clock``; ``truth``: the simulated
    state where a robot interface measured ``x`` (None: ``x`` is the truth)."""

    t_ns: int
    x: Tuple[float, ...]
    applied: Tuple[float, ...]
    clock: bool
    truth: Optional[Tuple[float, ...]] = None


class PlantLoop:
    """The protocol around one simulated plant (see the module docstring).  Wall times are
    arguments (``now``, monotonic seconds), so that every rule is a direct call in a test."""

    def __init__(self, plant: Plant, x0: np.ndarray, config: PlantLoopConfig, n_joints: int, *,
                 notify: Notify = quiet) -> None:
        self.plant, self.x, self.config, self.n_joints = plant, x0, config, n_joints
        self.seen = plant.sense(0.0, x0)  # the state the robot reports of tick k (x itself: ideal)
        self._notify = notify
        self.counters = PlantCounters()
        self.step_ns = seconds_to_ns(config.step_size)
        self.clock_every = max(1, round(1.0 / (config.clock_publish_rate * config.step_size)))  # steps per /clock
        self.k = 0  # tick index: the state published last is at t = k * step_ns
        self.applied: Tuple[float, ...] = (0.0,) * n_joints  # torque over the step that ended at t_k
        self.started = False
        self.running = False  # real time: the clock runs (the node's step timer)
        self.diverged: Optional[str] = None  # why the simulation stopped for good
        self.stopped: Optional[str] = None  # why the robot's watchdog stopped the arm, for good
        self.command: Optional[Tuple[float, ...]] = None  # real time: the latest command
        self.fresh = False  # real time: a command came since the last step
        self.awaiting = False  # real time: a tick waits for the command of the latest state
        self._last_progress = self._last_publish = self._last_command = 0.0
        self._last_tick: Optional[float] = None

    def reconfigure(self, config: PlantLoopConfig) -> None:
        """Runtime changes (real_time_factor): the next tick uses them."""
        self.config = config

    @property
    def t_ns(self) -> int:
        return self.k * self.step_ns

    @property
    def ended(self) -> Optional[str]:
        """Why the loop ended for good (the simulation diverged, the robot stopped), or None."""
        if self.diverged is not None:
            return f"simulation diverged: {self.diverged}"
        return f"robot stopped: {self.stopped}" if self.stopped is not None else None

    def _state(self, now: float, clock: bool = False) -> State:
        self._last_publish = now
        truth = None if self.seen is self.x else tuple(self.x)
        return State(self.t_ns, tuple(self.seen), self.applied, clock or self.k % self.clock_every == 0, truth)

    # ------------------------------------------------------------------ start
    def start(self, now: float) -> State:
        """The node found the loop ready (a controller, matched subscribers): publish t = 0.
        In real time without wait_for_controller the clock runs at once (``running``)."""
        self.started = True
        self._last_progress = self._last_command = now
        self.running = not self.config.lockstep and not self.config.wait_for_controller
        return self._state(now)

    # ------------------------------------------------------------------ commands
    def on_command(self, u: Tuple[float, ...], now: float) -> Optional[State]:
        """A well-formed command.  Lockstep: one step, the next state.  Real time: stored for
        the next tick (or the tick waiting for it: a step now); the first one with
        wait_for_controller starts the clock (``running`` becomes true: the node starts its
        step timer)."""
        if not self.started or self.ended is not None:
            self.counters.unexpected += 1
            return None
        if self.config.lockstep:
            return self._advance(u, now)
        self.command, self.fresh = u, True
        self._last_command = now
        if self.awaiting:
            self.awaiting = False
            self.counters.waited += 1
            return self._realtime_step(now)
        if not self.running:
            self.running = True
            self._notify("first_command", OK, "first command: clock running")
        return None

    def _advance(self, u: Tuple[float, ...], now: float, fresh: bool = True) -> Optional[State]:
        """One plant step from t_k under u (``fresh``: u came for this cycle, else it is held),
        then the state of tick k+1."""
        self.applied, clamped = self.plant.actuate(u)
        self.counters.saturated += clamped
        try:
            self.x = self.plant.step(ns_to_seconds(self.t_ns), self.x, u, fresh)
        except SimulationDiverged as exc:
            self.diverged = str(exc)
            self.awaiting = self.running = False
            self._notify("diverged", ERROR, f"simulation diverged, stopped at the last finite state: {exc}; "
                                            "restart plant_node (an effort_limit prevents this)")
            return None
        self.k += 1
        self._last_progress = now
        self.seen = self.plant.sense(ns_to_seconds(self.t_ns), self.x)
        stopped = getattr(self.plant, "stopped", None)
        if stopped is not None:  # the robot's watchdog: the arm stands braked, the loop ends
            self.stopped = stopped
            self.awaiting = self.running = False
            self._notify("robot_stopped", ERROR, f"robot stopped: {stopped}; restart plant_node")
        return self._state(now)

    # ------------------------------------------------------------------ real-time ticks
    def on_tick(self, now: float) -> List[State]:
        """A real-time tick: step now if the latest state's command is in (or commands
        stopped), else start waiting for it (``awaiting``: the node arms the grace timer, and
        ``on_grace_over`` ends the wait).  A wait still open at this tick (an overrun) ends
        first, held; this tick then waits anew for the command of that state (two states go
        out only if commands have stopped).  Nothing before the clock runs."""
        if self.ended is not None or not self.running:
            return []
        period = self.config.period_s()
        if self._last_tick is not None and period > 0.0 and now - self._last_tick > 2.0 * period:
            self.counters.late += 1  # an overrun: the loop could not keep the pace
        self._last_tick = now
        out = [s for s in (self.on_grace_over(now),) if s is not None]
        if self.fresh or self.config.command_grace == 0.0 or period == 0.0 or self.commands_timed_out(now):
            out += [s for s in (self._realtime_step(now),) if s is not None]
        else:
            self.awaiting = True
        return out

    def on_grace_over(self, now: float) -> Optional[State]:
        """command_grace passed without the command: step with the previous one (held)."""
        if not self.awaiting:
            return None
        self.awaiting = False
        return self._realtime_step(now)

    def _realtime_step(self, now: float) -> Optional[State]:
        if self.ended is not None:
            return None
        fresh = self.fresh
        if not fresh:
            self.counters.held += 1
        self.fresh = False
        zero = (0.0,) * self.n_joints
        if self.commands_timed_out(now) and self.config.on_command_timeout == "zero":
            self.counters.timeout_steps += 1
            # the controller is gone or silent: the actuators let go (behind a robot interface its watchdog,
            # if it has one shorter than command_timeout, has stopped the arm before this)
            return self._advance(zero, now)
        return self._advance(self.command or zero, now, fresh)

    def commands_timed_out(self, now: float) -> bool:
        return now - self._last_command > self.config.command_timeout

    # ------------------------------------------------------------------ polling
    def on_poll(self, now: float) -> Optional[State]:
        """Every few ms of wall time once started: warn about silence; re-send the state that
        waits for its command (lockstep, or real time before the clock runs)."""
        if self.ended is not None or not self.started:
            return None
        if self.running:
            if self.commands_timed_out(now):
                zero = self.config.on_command_timeout == "zero" or self.command is None
                self._notify("command_timeout", WARN,
                             f"realtime: no command received for the last {self.config.command_timeout:g} s; "
                             "applying " + ("zero torque" if zero else "the last command"))
            return None
        waited = now - self._last_progress
        if waited > self.config.command_timeout:
            self._notify("waiting", WARN, f"no command for the state at t = {ns_to_seconds(self.t_ns):.3f} s "
                                          f"after {waited:.1f} s; is the controller running?")
        if now - self._last_publish > RESEND_S:
            # A controller that (re)started after this state went out never saw it.  A controller
            # that did see it ignores the copy (it answers every stamp once), so this is safe.
            self.counters.resent += 1
            return self._state(now, clock=True)
        return None

    # ------------------------------------------------------------------ status
    def status(self, now: float, node_warning: Optional[str] = None) -> Tuple[int, str]:
        """(level, message) for /diagnostics, the most urgent first: diverged, ``node_warning``
        (what only the node sees: a subscriber it waits for, two command publishers), not
        started, waiting for a command, commands stopped, else running."""
        if self.ended is not None:
            return ERROR, self.ended
        if node_warning:
            return WARN, node_warning
        if not self.started:
            return WARN, "waiting for a controller"
        if not self.running and now - self._last_progress > self.config.command_timeout:
            return WARN, "waiting for a command"
        if self.running and self.commands_timed_out(now):
            what = "zero torque" if self.config.on_command_timeout == "zero" else "holding the last command"
            return WARN, f"no command for {self.config.command_timeout:g} s: {what}"
        return OK, "running"

    def values(self) -> dict:
        """Sim time, steps and the counters under their /diagnostics labels."""
        interface = self.plant.values() if hasattr(self.plant, "values") else {}
        return {"sim time [s]": ns_to_seconds(self.t_ns), "steps": self.k, **labelled(self.counters), **interface}
