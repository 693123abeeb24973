"""The controller's loop protocol (afc_ros.protocol.controller) by direct calls: no DDS, no wall
clock (the times are arguments), every rule deterministic."""

from __future__ import annotations

import numpy as np
import pytest

from afc_ros.configuration.build import build_controller
from afc_ros.core.reference import SampledTrajectory
from afc_ros.core.timing import ns_to_seconds
from afc_ros.errors import StaleState
from afc_ros.protocol.controller import ControllerLoop
from afc_ros.protocol.status import ERROR, OK, WARN

MS = 1_000_000


def reference_points(scenario, first_ms: int, last_ms: int) -> SampledTrajectory:
    ref = scenario.reference.shape
    samples = [ref.sample(ns_to_seconds(k * MS)) for k in range(first_ms, last_ms + 1)]  # the reference node's times
    return SampledTrajectory([k * MS for k in range(first_ms, last_ms + 1)], [s.q for s in samples],
                             [s.dq for s in samples], [s.ddq for s in samples])


def make_loop(scenario, notes=None, **config) -> ControllerLoop:
    c = scenario.with_params("controller_node", {k.replace("__", "."): v for k, v in config.items()}).controller
    return ControllerLoop(build_controller(c), c.loop, 2,
                          notify=(lambda kind, level, text: notes.append((kind, level, text))) if notes is not None
                          else (lambda *a: None))


def test_lockstep_answers_each_state_as_the_offline_loop_does(paper, paper_runs):
    offline = paper_runs("a", "afc", 0.5)
    loop = make_loop(paper["a"])
    assert loop.on_reference(reference_points(paper["a"], 0, 600), 0.0) is None  # nothing to answer yet
    efforts = [loop.on_state(k * MS, tuple(offline.x[k]), 0.0).effort for k in range(len(offline.t))]
    assert np.array_equal(np.array(efforts), offline.u)  # bit for bit
    assert loop.counters.updates == len(offline.t) and loop.counters.off_period == 0


def test_a_state_waits_for_its_reference_and_a_repeat_is_not_answered_again(paper):
    loop = make_loop(paper["b"])
    x0 = tuple(paper["b"].plant.x0)
    assert loop.on_state(0, x0, 0.0) is None and loop.counters.reference_waits == 1
    command = loop.on_reference(reference_points(paper["b"], 0, 19), 0.0)
    assert command is not None and command.t_ns == 0 and loop.counters.updates == 1
    assert loop.on_state(0, x0, 0.1) is None and loop.counters.duplicates == 1  # a re-sent state
    with pytest.raises(StaleState, match="stamp going backwards"):
        loop.on_state(-MS, x0, 0.2)


def test_lockstep_counts_states_off_the_control_period(paper):
    notes = []
    loop = make_loop(paper["b"], notes)
    loop.on_reference(reference_points(paper["b"], 0, 100), 0.0)
    x0 = tuple(paper["b"].plant.x0)
    for k in range(0, 40, 2):  # a plant stepping 2 ms
        loop.on_state(k * MS, x0, 0.0)
    assert loop.counters.off_period == 19 and loop.counters.updates == 20
    assert loop.status(0.0, 0) == (WARN, "states 2 ms apart, control period 1 ms: "
                                         "plant step_size must be 1/control_rate")
    assert loop.status(0.0, 19) == (OK, "running")  # none since the last report
    assert notes[0][0] == "off_period" and "give the plant step_size = 1/control_rate" in notes[0][2]


def test_real_time_follows_the_control_grid_whatever_the_plant_step(paper):
    loop = make_loop(paper["b"], mode="realtime")
    loop.on_reference(reference_points(paper["b"], 0, 2000), 0.0)
    x0 = tuple(paper["b"].plant.x0)
    answered = [k for k in range(0, 2000) if loop.on_state(k * 750_000, x0, 0.0) is not None]  # 0.75 ms steps
    grid_times = loop.last_ns // MS + 1
    assert loop.counters.updates == len(answered) and loop.counters.skipped == 0
    assert loop.counters.updates == grid_times  # one update per 1 ms grid time, at the first state past it
    # a state past several grid times: the ones in between are counted as skipped
    last = loop.last_ns
    assert loop.on_state(last + 5 * MS, x0, 0.0) is not None and loop.counters.skipped == 4


def test_real_time_states_that_stop_get_one_zero_command_then_control_resumes(paper):
    notes = []
    loop = make_loop(paper["b"], notes, mode="realtime", state_timeout=0.1)
    loop.on_reference(reference_points(paper["b"], 0, 100), 0.0)
    x0 = tuple(paper["b"].plant.x0)
    assert loop.on_tick(5.0) is None  # nothing commanded yet: no zero either (it would start a waiting plant)
    loop.on_state(0, x0, 10.0)
    assert loop.on_tick(10.05) is None
    zero = loop.on_tick(10.2)
    assert zero is not None and zero.effort == (0.0, 0.0) and loop.safe and loop.counters.stale_episodes == 1
    assert loop.on_tick(10.5) is None  # once
    assert loop.status(10.5, 0) == (WARN, "no joint_states for 0.1 s: commanding zero torque")
    assert loop.on_state(MS, x0, 10.6) is not None and not loop.safe
    assert [n[0] for n in notes] == ["stale", "resume"]


def test_a_trip_stops_commanding_keeps_what_was_learned_and_resets(paper):
    notes = []
    loop = make_loop(paper["b"], notes, trip__max_error=0.3)
    loop.on_reference(reference_points(paper["b"], 0, 100), 0.0)
    theta = loop.law.state.theta.copy()
    far = (0.5, 0.0, 0.0, 0.0)  # q1 - q_d1 = 0.5 rad at t = 0
    command = loop.on_state(0, far, 0.0)
    assert command.effort == (0.0, 0.0) and loop.counters.trips == 1 and loop.counters.updates == 0
    assert np.array_equal(loop.law.state.theta, theta)
    assert loop.status(0.0, 0)[0] == ERROR and "|e| = 0.5 rad > trip.max_error 0.3 rad" in loop.tripped
    assert notes[-1][:2] == ("trip", ERROR)
    assert loop.on_state(MS, far, 0.0).effort == (0.0, 0.0)  # still answering: lockstep goes on
    assert loop.reset_trip().startswith("trip reset") and loop.reset_trip() == "not tripped"
    # the next check uses it
    loop.reconfigure(paper["b"].with_params("controller_node", {"trip.max_error": 0.0}).controller.loop)
    assert loop.on_state(2 * MS, far, 0.0).effort != (0.0, 0.0) and loop.counters.updates == 1


def test_a_time_jump_back_starts_over_at_the_new_time_with_the_new_horizon(paper):
    """A plant restarted at 0.3 s: the reference node heard the jump first, so its new horizon
    (here with another shape, to tell it apart) arrives before the controller's jump callback;
    it must survive the callback, and the old future go."""
    loop = make_loop(paper["b"])
    x0 = tuple(paper["b"].plant.x0)
    for k in range(300):
        if k % 10 == 0:  # the stream: 20 points every 10 ms
            loop.on_reference(reference_points(paper["b"], k, k + 19), 0.0)
        loop.on_state(k * MS, x0, 0.0)
    new = SampledTrajectory([k * MS for k in range(20)], [(9.0, 9.0)] * 20, [(0.0, 0.0)] * 20, [(0.0, 0.0)] * 20)
    assert loop.on_reference(new, 0.0) is None  # starts in the past: it joins, nothing pruned
    loop.on_time_jump(-299 * MS, 0)
    assert loop.last_ns is None and loop.counters.time_jumps == 1
    assert loop.references.sample(10 * MS).q == (9.0, 9.0)  # the new horizon answers
    assert loop.references.sample(295 * MS) is None  # the old future is gone
    command = loop.on_state(0, x0, 0.0)
    assert command is not None and command.t_ns == 0  # the new t = 0 is answered


@pytest.mark.parametrize("implementation", ["reference", "compiled"])
@pytest.mark.parametrize("how", ["time jump", "stale states", "trip"])
def test_after_a_zero_outside_the_law_the_next_command_starts_from_none(paper, implementation, how):
    """The arm holds zero (a restarted plant after a time jump, the real-time watch's zero, a
    trip's zero): the law's next command is rate-limited from zero, as at the first tick, and its
    learned parameters stay (both numerics)."""
    rate = 2e4  # N m/s: 20 N m per 1 ms tick
    loop = make_loop(paper["b"], implementation=implementation, interface__torque_rate_limit=[rate],
                     mode="realtime", state_timeout=0.1, trip__max_error=0.6)
    x0 = tuple(paper["b"].plant.x0)
    loop.on_reference(reference_points(paper["b"], 0, 400), 0.0)
    for k in range(300):
        command = loop.on_state(k * MS, x0, 0.0)  # the arm held still: the command climbs
    assert max(abs(v) for v in command.effort) > 100.0
    learned = loop.law.state.theta.copy()
    t_ns = 300 * MS
    if how == "time jump":
        loop.on_time_jump(-299 * MS, 0)
        t_ns = 0
    elif how == "stale states":
        assert loop.on_tick(1.0).effort == (0.0, 0.0)
    else:
        far = tuple(v + 0.7 * (i % 2 == 0) for i, v in enumerate(x0))  # |e1| > 0.6 rad
        assert loop.on_state(t_ns, far, 0.0).effort == (0.0, 0.0) and loop.tripped
        loop.reset_trip()
        t_ns += MS
    np.testing.assert_array_equal(loop.law.state.theta, learned)
    first = loop.on_state(t_ns, x0, 1.0)
    assert first is not None and max(abs(v) for v in first.effort) <= rate * 1e-3 + 1e-9, first.effort


def test_hold_defers_the_first_update_until_retry(paper):
    loop = make_loop(paper["b"])
    loop.hold = True
    loop.on_reference(reference_points(paper["b"], 0, 20), 0.0)
    assert loop.on_state(0, tuple(paper["b"].plant.x0), 0.0) is None and loop.counters.updates == 0
    assert loop.retry(0.0) is None  # still held
    loop.hold = False
    command = loop.retry(0.0)
    assert command is not None and command.t_ns == 0 and loop.counters.updates == 1


def test_internals_come_at_the_state_publish_rate_and_only_when_wanted(paper):
    wanted = [True]
    c = paper["b"].with_params("controller_node", {"state_publish_rate": 100.0}).controller
    loop = ControllerLoop(build_controller(c), c.loop, 2,
                          internals_wanted=lambda: wanted[0])
    loop.on_reference(reference_points(paper["b"], 0, 100), 0.0)
    x0 = tuple(paper["b"].plant.x0)
    with_internals = [k for k in range(50) if loop.on_state(k * MS, x0, 0.0).internals is not None]
    assert with_internals == [0, 10, 20, 30, 40]
    assert "kappa" in loop.on_state(50 * MS, x0, 0.0).internals
    wanted[0] = False
    assert all(loop.on_state(k * MS, x0, 0.0).internals is None for k in range(51, 80))


def test_status_says_what_the_loop_waits_for(paper):
    loop = make_loop(paper["b"])
    assert loop.status(0.0, 0) == (WARN, "waiting for joint_states")
    loop.on_state(5 * MS, tuple(paper["b"].plant.x0), 0.0)
    level, message = loop.status(0.0, 0)
    assert level == WARN and message.startswith("no reference for the state at t = 0.005 s: is reference_node running")
    loop.on_reference(reference_points(paper["b"], 10, 20), 0.0)  # a reference that starts later
    assert loop.status(0.0, 0)[1].startswith("no reference sample for t = 0.005 s (references reach 0.020 s")
    assert loop.status(0.0, 0, "waiting for recorder_node on /clock (wait_for_node)")[1].startswith("waiting for rec")


def test_a_reference_on_another_clock_is_named_with_what_to_change(paper):
    """A reference node without use_sim_time stamps with wall time (~1.8e9 s) while the
    plant's states start at 0: after 2 s of waiting the loop says so, once."""
    notes = []
    loop = make_loop(paper["b"], notes)
    wall_ms = 1_797_000_000_000
    loop.on_reference(reference_points(paper["b"], wall_ms, wall_ms + 20), 0.0)
    x0 = tuple(paper["b"].plant.x0)
    assert loop.on_state(0, x0, 0.0) is None and notes == []
    assert loop.on_state(0, x0, 1.0) is None and notes == []  # re-sent: still within 2 s
    loop.on_state(0, x0, 2.5)
    loop.on_state(0, x0, 3.0)
    assert [(k, level) for k, level, _ in notes] == [("reference_wait", WARN)]
    assert "different clocks" in notes[0][2] and "use_sim_time:=true" in notes[0][2]
    assert loop.status(3.0, 0) == (WARN, loop.why_waiting())


def test_a_reference_on_another_clock_that_comes_late_is_named_too(paper):
    """A loaded machine: the reference node is discovered after the state waited 2 s, so the
    loop first names the reference as missing; when it comes, stamped on wall time, the other
    clock is named as well (a CI run beside a busy core saw only the first)."""
    notes = []
    loop = make_loop(paper["b"], notes)
    x0 = tuple(paper["b"].plant.x0)
    loop.on_state(0, x0, 0.0)
    loop.on_state(0, x0, 2.5)
    wall_ms = 1_797_000_000_000
    loop.on_reference(reference_points(paper["b"], wall_ms, wall_ms + 20), 3.0)
    loop.on_state(0, x0, 3.5)
    assert [k for k, _, _ in notes] == ["reference_missing", "reference_wait"]
    assert "is reference_node running" in notes[0][2] and "different clocks" in notes[1][2]


def test_a_real_time_controller_names_a_lockstep_plant(paper):
    """A plant in lockstep re-sends the state it waits at; a real-time controller at 500 Hz
    does not answer a state between its grid times, so the loop would stall: named once."""
    notes = []
    loop = make_loop(paper["b"], notes, mode="realtime", control_rate=500.0)
    loop.on_reference(reference_points(paper["b"], 0, 100), 0.0)
    x0 = tuple(paper["b"].plant.x0)
    assert loop.on_state(0, x0, 0.0) is not None  # the first update
    assert loop.on_state(MS, x0, 0.001) is None  # between two grid times (2 ms apart)
    assert loop.on_state(MS, x0, 0.5) is None  # the lockstep plant re-sends it
    assert [(k, level) for k, level, _ in notes] == [("mode", WARN)]
    assert "give plant_node and controller_node the same mode" in notes[0][2]


def test_real_time_states_without_a_reference_command_zero_once_and_resume(paper):
    """The reference runs out (a planner stopped) while the robot's states keep coming: after
    state_timeout without an update, zero torque once, and control resumes with a sample."""
    notes = []
    loop = make_loop(paper["b"], notes, mode="realtime")
    loop.on_reference(reference_points(paper["b"], 0, 10), 0.0)
    x0 = tuple(paper["b"].plant.x0)
    assert loop.on_state(0, x0, 0.0) is not None
    for k in range(11, 300):  # states past the reference's end, 1 ms apart, as wall time goes on
        loop.on_state(k * MS, x0, k * 1e-3)
        zero = loop.on_tick(k * 1e-3)
        if zero is not None:
            break
    assert zero.effort == (0.0, 0.0) and loop.starved and loop.counters.starved == 1
    assert 0.1 <= k * 1e-3 <= 0.12  # state_timeout after the last update
    later = k + 50
    loop.on_state(later * MS, x0, later * 1e-3)
    assert loop.on_tick(later * 1e-3) is None  # once
    assert loop.status(later * 1e-3, 0) == (WARN, "no reference sample for 0.1 s: commanding zero torque")
    loop.on_reference(reference_points(paper["b"], later + 1, later + 100), later * 1e-3)
    assert loop.on_state((later + 1) * MS, x0, later * 1e-3) is not None and not loop.starved
    assert [n[0] for n in notes] == ["starved", "resume"]


def test_a_hold_after_updates_answers_the_waiting_state_on_release(paper):
    """A deactivated controller holds the loop; the plant waits at its state (lockstep).  On
    activation retry() answers that state at once, without waiting for the plant to re-send."""
    loop = make_loop(paper["b"])
    loop.on_reference(reference_points(paper["b"], 0, 100), 0.0)
    x0 = tuple(paper["b"].plant.x0)
    assert loop.on_state(0, x0, 0.0) is not None
    loop.hold = True
    assert loop.on_state(MS, x0, 0.001) is None
    loop.hold = False
    command = loop.retry(0.002)
    assert command is not None and command.t_ns == MS and loop.counters.updates == 2
    assert loop.retry(0.003) is None  # nothing waits any more
