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


def test_an_earlier_start_restarts_the_stream_and_overlaps_go_to_the_later():
    """A reference node that heard /clock go back republishes from the new time: what the
    buffer held from the old future is dropped, whichever callback ran first.  An overlapping
    horizon that starts later (a publisher of full horizons) answers where it covers."""
    buf = ReferenceBuffer()
    for k in range(100, 110):  # the old run, at 1.0-1.1 s
        buf.add(horizon(10 * k, 10, value=5.0))
    buf.add(horizon(0, 20))  # the clock went back to 0: a new horizon
    assert buf.sample(0).q == (0.0, 0.0)
    assert buf.sample(1_050 * MS) is None and buf.end_ns() == 19 * MS  # the old future is gone
    buf.add(horizon(5, 20, value=1.0))  # overlaps [5, 19] ms, starts later
    assert buf.sample(4 * MS).q == (0.004, 0.004) and buf.sample(5 * MS).q == (1.005, 1.005)


def test_buffer_memory_is_bounded_against_a_flood():
    buf = ReferenceBuffer(limit=50)
    for k in range(200):
        buf.add(horizon(k, 1))
    assert buf.sample(149 * MS) is None and buf.sample(150 * MS) is not None
