"""The reference as the controller receives it: sampled trajectories and the buffer of them."""

from __future__ import annotations

import pytest

from afc_ros.core.reference import ReferenceBuffer, SampledTrajectory

MS = 1_000_000


def horizon(start_ms: int, points: int, value: float = 0.0) -> SampledTrajectory:
    """Points every 1 ms from ``start_ms``; q = value + t [s] on both joints."""
    times = [(start_ms + i) * MS for i in range(points)]
    q = [(value + t / 1e9,) * 2 for t in times]
    return SampledTrajectory(times, q, [(1.0, 1.0)] * points, [(0.0, 0.0)] * points)


def test_samples_are_exact_on_the_grid_interpolated_between_and_none_outside():
    traj = horizon(10, 3)
    assert traj.sample(11 * MS).q == (0.011, 0.011)
    assert traj.sample(11 * MS + MS // 2).q == pytest.approx((0.0115, 0.0115))
    assert traj.sample(9 * MS) is None and traj.sample(13 * MS) is None
    with pytest.raises(ValueError, match="increase strictly"):
        SampledTrajectory([2, 1], [(0.0,)] * 2, [(0.0,)] * 2, [(0.0,)] * 2)


def test_buffer_answers_from_the_horizon_covering_the_stamp_and_prunes_by_time():
    buf = ReferenceBuffer()
    for k in range(500):  # a 5 s horizon published 10 points at a time
        buf.add(horizon(10 * k, 10))
    assert buf.sample(0).q == (0.0, 0.0) and buf.sample(4_999 * MS).q == (4.999, 4.999)
    assert buf.sample(5_000 * MS) is None and buf.end_ns() == 4_999 * MS
    buf.prune(2_000 * MS)
    assert buf.sample(1_999 * MS) is None and buf.sample(2_000 * MS) is not None


def test_pruning_keeps_an_early_trajectory_that_still_reaches_past_now():
    """Ends need not grow with starts: a long trajectory from 0 outlives short ones after it."""
    buf = ReferenceBuffer()
    buf.add(horizon(0, 3_000))  # 0-2.999 s
    for k in range(100, 110):
        buf.add(horizon(10 * k, 10, value=7.0))  # 1.00-1.099 s, answering there
    buf.prune(2_000 * MS)
    assert buf.sample(1_050 * MS).q == (1.05, 1.05)  # the long one answers again: the short ones went
    assert buf.sample(2_500 * MS).q == (2.5, 2.5)


def test_a_republished_reference_supersedes_the_later_horizons():
    """The reference changed shape and was republished from now: from there on it answers,
    not the chunks published earlier for the same future."""
    buf = ReferenceBuffer()
    for k in range(10):
        buf.add(horizon(10 * k, 10), now_ns=0)
    buf.add(horizon(30, 20, value=1.0), now_ns=30 * MS)
    assert buf.sample(29 * MS).q == (0.029, 0.029)
    assert buf.sample(45 * MS).q == (1.045, 1.045) and buf.sample(60 * MS) is None


def test_a_clock_jump_keeps_the_new_horizon_whichever_callback_runs_first():
    """The plant restarted: /clock went from 1.1 s back to 0, the reference node republished
    from 0.  If its horizon arrives before the controller's jump callback, it starts in the
    controller's past and only joins; the callback then forgets the old future.  Arriving
    after the callback, it supersedes.  Either way the new time is served by the new horizon."""
    for horizon_first in (True, False):
        buf = ReferenceBuffer()
        for k in range(100, 111):  # the old run, 1.00-1.11 s
            buf.add(horizon(10 * k, 10, value=5.0), now_ns=10 * k * MS)
        if horizon_first:
            buf.add(horizon(0, 20), now_ns=1_100 * MS)
            assert buf.sample(1_050 * MS) is not None  # not yet told of the jump: nothing dropped
            buf.forget_after(0 + (1_100 * MS - 0) // 2)  # the controller's jump callback
        else:
            buf.forget_after(550 * MS)
            buf.add(horizon(0, 20), now_ns=None)
        assert buf.sample(0).q == (0.0, 0.0) and buf.sample(19 * MS).q == (0.019, 0.019)
        assert buf.sample(1_050 * MS) is None and buf.end_ns() == 19 * MS


def test_a_restarted_reference_node_does_not_wipe_the_valid_horizon():
    """A new reference node publishes from its time 0 before it hears /clock; at 10 s the
    controller keeps the horizon its predecessor published."""
    buf = ReferenceBuffer()
    for k in range(1000, 1010):
        buf.add(horizon(10 * k, 10), now_ns=10 * k * MS)
    buf.add(horizon(0, 20, value=3.0), now_ns=10_050 * MS)
    assert buf.sample(10_060 * MS).q == (10.06, 10.06)


def test_buffer_memory_is_bounded_against_a_flood():
    buf = ReferenceBuffer(limit=50)
    for k in range(200):
        buf.add(horizon(k, 1))
    assert buf.sample(149 * MS) is None and buf.sample(150 * MS) is not None


def test_a_held_trajectory_survives_pruning_while_it_is_the_latest():
    buffer = ReferenceBuffer()
    buffer.add(SampledTrajectory([0, 10], [(1.0,), (2.0,)], [(0.0,)] * 2, [(0.0,)] * 2, hold_end=True))
    buffer.prune(1_000)
    assert buffer.sample(5_000) == ((2.0,), (0.0,), (0.0,))
    buffer.add(SampledTrajectory([2_000, 3_000], [(5.0,), (6.0,)], [(0.0,)] * 2, [(0.0,)] * 2, hold_end=True), 2_000)
    buffer.prune(2_500)
    assert buffer.sample(9_000) == ((6.0,), (0.0,), (0.0,))  # the newer one holds now
