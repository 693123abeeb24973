"""The plant's loop protocol (afc_ros.protocol.plant) by direct calls: no DDS, the wall times are
arguments, every rule deterministic."""

from __future__ import annotations

import numpy as np
import pytest

from afc_ros.configuration.build import build_plant
from afc_ros.protocol.plant import PlantCounters, PlantLoop
from afc_ros.protocol.status import ERROR, OK, WARN, label

MS = 1_000_000


def make_loop(scenario, notes=None, **changes) -> PlantLoop:
    c = scenario.with_params("plant_node", changes).plant
    return PlantLoop(build_plant(c), c.x0, c.loop, 2,
                     notify=(lambda kind, level, text: notes.append((kind, level, text))) if notes is not None
                     else (lambda *a: None))


def test_lockstep_one_state_out_one_command_in_as_offline(paper, paper_runs):
    offline = paper_runs("b", "afc", 0.3)
    loop = make_loop(paper["b"])
    assert loop.on_command((1.0, 1.0), 0.0) is None and loop.counters.unexpected == 1  # before the start
    first = loop.start(0.0)
    assert first.t_ns == 0 and first.clock and first.x == tuple(offline.x[0])
    states = [loop.on_command(tuple(u), 0.0) for u in offline.u[:-1]]
    assert np.array_equal(np.array([s.x for s in states]), offline.x[1:])  # bit for bit
    assert [s.t_ns for s in states[:3]] == [MS, 2 * MS, 3 * MS] and loop.k == len(offline.t) - 1
    assert [s.clock for s in states[:10]] == [False] * 9 + [True]  # /clock at 100 Hz
    assert states[0].applied == tuple(offline.u[0])  # the torque over the step that ended there


def test_lockstep_resends_the_waiting_state_and_asks_for_the_controller(paper):
    notes = []
    loop = make_loop(paper["b"], notes, command_timeout=1.0)
    loop.start(10.0)
    assert loop.on_poll(10.3) is None
    again = loop.on_poll(10.6)
    assert again.t_ns == 0 and again.clock and loop.counters.resent == 1
    assert loop.on_poll(10.8) is None  # 0.5 s after the copy
    loop.on_poll(11.2)
    assert notes[-1][0] == "waiting" and "no command for the state at t = 0.000 s after 1.2 s" in notes[-1][2]
    assert loop.status(11.2) == (WARN, "waiting for a command")
    loop.on_command((0.0, 0.0), 11.3)
    assert loop.status(11.3) == (OK, "running")


def test_real_time_steps_on_ticks_waits_a_grace_then_holds(paper):
    loop = make_loop(paper["b"], mode="realtime", command_grace=0.5)
    loop.start(0.0)
    assert not loop.running and loop.on_tick(0.001) == []  # the clock starts with the first command
    assert loop.on_command((1.0, 2.0), 0.002) is None and loop.running
    stepped = loop.on_tick(0.003)
    assert [s.t_ns for s in stepped] == [MS] and stepped[0].applied == (1.0, 2.0) and loop.counters.held == 0
    assert loop.on_tick(0.004) == [] and loop.awaiting  # no answer to state 1 yet: wait
    late = loop.on_command((3.0, 4.0), 0.0043)  # it comes within the grace: step now
    assert late.t_ns == 2 * MS and late.applied == (3.0, 4.0) and loop.counters.waited == 1 and not loop.awaiting
    assert loop.on_tick(0.005) == [] and loop.awaiting
    held = loop.on_grace_over(0.0055)  # none within the grace: the previous command, counted
    assert held.applied == (3.0, 4.0) and loop.counters.held == 1
    assert loop.on_tick(0.006) == [] and loop.awaiting
    two = loop.on_tick(0.007)  # the wait outlasted a period (an overrun): held, then this tick's wait
    assert [s.t_ns for s in two] == [4 * MS] and loop.counters.held == 2 and loop.awaiting
    assert loop.on_tick(0.0101) and loop.counters.late == 1  # more than two periods since the last tick


def test_real_time_without_grace_holds_at_the_tick(paper):
    loop = make_loop(paper["b"], mode="realtime", command_grace=0.0, wait_for_controller=False)
    loop.start(0.0)
    assert loop.running
    assert [s.applied for s in loop.on_tick(0.001)] == [(0.0, 0.0)] and loop.counters.held == 1


def test_real_time_commands_that_stop_give_zero_torque_or_hold(paper):
    for policy, expected in (("zero", (0.0, 0.0)), ("hold", (5.0, -3.0))):
        notes = []
        loop = make_loop(paper["b"], notes, mode="realtime", command_timeout=0.2, on_command_timeout=policy)
        loop.start(0.0)
        loop.on_command((5.0, -3.0), 0.0)
        assert loop.on_tick(0.1)[0].applied == (5.0, -3.0)
        after = loop.on_tick(0.5)  # 0.5 s without a command
        assert after[0].applied == expected and loop.counters.timeout_steps == (policy == "zero")
        loop.on_poll(0.5)
        assert notes[-1][0] == "command_timeout"
        assert loop.status(0.5) == (WARN, "no command for 0.2 s: " + ("zero torque" if policy == "zero"
                                                                      else "holding the last command"))


def test_a_diverged_integration_stops_the_plant_at_its_last_finite_state(paper):
    notes = []
    loop = make_loop(paper["a"], notes)
    loop.start(0.0)
    for _ in range(20):
        loop.on_command((0.0, 0.0), 0.0)
    x = loop.x
    assert loop.on_command((1e300, 1e300), 0.0) is None
    assert loop.diverged and "under torque [1e+300, 1e+300] N m" in loop.diverged
    assert loop.k == 20 and loop.x is x and notes[-1][:2] == ("diverged", ERROR)
    assert loop.on_command((0.0, 0.0), 0.0) is None and loop.counters.unexpected == 1
    assert loop.on_poll(5.0) is None and loop.status(5.0)[0] == ERROR


def test_status_puts_the_node_warning_after_a_divergence_only(paper):
    loop = make_loop(paper["b"])
    assert loop.status(0.0) == (WARN, "waiting for a controller")
    assert loop.status(0.0, "waiting for recorder_node on /clock (wait_for_node)")[1].startswith("waiting for rec")
    assert loop.values()["steps"] == 0 and label(PlantCounters, "held") in loop.values()
    with pytest.raises(KeyError, match="no counter 'hold'"):
        label(PlantCounters, "hold")
