"""The reference node's protocol (afc_ros.protocol.reference) by direct calls: no DDS, the node
time and the wall time are arguments, every rule deterministic."""

from __future__ import annotations

from afc_ros.configuration.build import build_controller
from afc_ros.core.reference import SampledTrajectory
from afc_ros.core.timing import ns_to_seconds
from afc_ros.protocol.controller import ControllerLoop
from afc_ros.protocol.reference import RESEND_S, Horizon, ReferenceCounters, ReferenceLoop
from afc_ros.protocol.status import label

MS = 1_000_000


def points(scenario, horizon: Horizon) -> SampledTrajectory:
    """What reference_node publishes for ``horizon`` (a 1 ms grid)."""
    samples = [scenario.reference.shape.sample(ns_to_seconds(k * MS)) for k in range(horizon.first, horizon.last)]
    return SampledTrajectory([k * MS for k in range(horizon.first, horizon.last)], [s.q for s in samples],
                             [s.dq for s in samples], [s.ddq for s in samples])


def test_each_point_goes_out_once_and_ahead_of_time():
    loop = ReferenceLoop(MS, 20)
    assert loop.due(0, 0.0) == Horizon(0, 20)  # at start-up: the first horizon
    assert loop.due(0, 0.01) is None  # idempotent: both timers call it
    assert loop.due(10 * MS, 0.02) == Horizon(20, 30)  # /clock moved 10 ms: the 10 new points only
    assert loop.due(10 * MS + 1, 0.03) == Horizon(30, 31)  # the grid point at or after now, + 20
    assert loop.counters.messages == 3 and loop.counters.resent == 0


def test_a_clock_standing_still_re_sends_the_horizon_from_now_once_per_reader_that_joined():
    """A lockstep plant waits at t = 1.011 s for a restarted controller: /clock stops there, no
    point falls due, and when a reader joins (the publisher's matched count rises) the horizon
    it needs is re-sent once, the same points, after a resend period of standstill; not again
    for the same readers (each copy stays in the history a later reader must take), and again
    for the next that joins, also after one left."""
    loop = ReferenceLoop(MS, 20)
    loop.due(1010 * MS, 100.0, readers=2)
    assert loop.due(1011 * MS, 100.2, readers=2) == Horizon(1030, 1031)  # the plant's re-send moved /clock 1 ms
    assert loop.due(1011 * MS, 100.2 + 5 * RESEND_S, readers=2) is None  # nobody new: nothing to re-send
    assert loop.due(1011 * MS, 100.2 + 5 * RESEND_S, readers=1) is None  # the controller died
    again = loop.due(1011 * MS, 100.2 + 6 * RESEND_S, readers=2)  # and came back
    assert again == Horizon(1011, 1031, resent=True)  # from now to what was published: nothing new
    assert loop.next_index == 1031
    assert loop.due(1011 * MS, 100.2 + 6.5 * RESEND_S, readers=3) is None  # a resend period after the copy
    assert loop.due(1011 * MS, 100.2 + 7 * RESEND_S, readers=3).resent
    assert loop.due(1011 * MS, 100.2 + 10 * RESEND_S, readers=3) is None  # once for those readers
    assert loop.counters.resent == 2 and loop.counters.messages == 4
    assert loop.values()[label(ReferenceCounters, "resent")] == 2


def test_a_moving_clock_re_sends_nothing():
    """Wall time, or sim time running: however far apart in wall time the calls are (a slow
    lockstep loop), the clock moved between them, so only new points go out."""
    loop = ReferenceLoop(10 * MS, 2)  # a 10 ms grid: most clock steps bring no new point
    out = [loop.due(k * MS, 0.6 * k) for k in range(0, 100)]
    assert all(h is None or not h.resent for h in out)
    # the first horizon, then one point per grid period: when the clock passes into it
    assert sum(h is not None for h in out) == 1 + 10 and loop.counters.resent == 0


def test_restart_publishes_again_from_now():
    loop = ReferenceLoop(MS, 20)
    loop.due(300 * MS, 0.0)
    loop.restart()  # the clock went back to 0 (a plant restart), or the shape changed
    assert loop.due(0, 0.1) == Horizon(0, 20)


def test_a_restarted_controller_that_missed_the_history_answers_at_the_re_send(paper):
    """The loop the re-send keeps alive: the plant waits at 1.011 s, the controller that joined
    late has the state but no reference (the history did not reach it); the re-sent horizon
    answers the state, and then the stream goes on as for any controller."""
    scenario = paper["b"]
    ref = ReferenceLoop(MS, 20)
    for k in range(0, 1011, 10):
        ref.due(k * MS, k * 1e-3)
    ref.due(1011 * MS, 1.2, readers=1)  # the recorder
    c = scenario.controller
    late = ControllerLoop(build_controller(c), c.loop, 2)
    x = tuple(scenario.plant.x0)
    assert late.on_state(1011 * MS, x, 1.3) is None and late.counters.reference_waits == 1
    command = late.on_reference(points(scenario, ref.due(1011 * MS, 1.2 + RESEND_S, readers=2)), 1.7)
    assert command is not None and command.t_ns == 1011 * MS
    assert late.on_state(1012 * MS, x, 1.8) is not None  # the re-sent horizon reaches ahead


def test_a_re_sent_horizon_changes_nothing_for_a_controller_that_has_it(paper):
    scenario = paper["b"]
    ref = ReferenceLoop(MS, 20)
    c = scenario.controller
    loop = ControllerLoop(build_controller(c), c.loop, 2)
    x = tuple(scenario.plant.x0)
    for k in range(0, 31):
        if k % 10 == 0:
            loop.on_reference(points(scenario, ref.due(k * MS, k * 1e-3)), 0.0)
        assert loop.on_state(k * MS, x, 0.0) is not None
    expected = [loop.references.sample(k * MS) for k in range(31, 50)]
    copy = ref.due(30 * MS, 1.0, readers=1)  # the plant waits at 30 ms, another reader joined
    assert copy.resent and loop.on_reference(points(scenario, copy), 1.0) is None  # nothing pending to answer
    assert [loop.references.sample(k * MS) for k in range(31, 50)] == expected
    assert loop.on_state(30 * MS, x, 1.1) is None and loop.counters.duplicates == 1  # still answered once
