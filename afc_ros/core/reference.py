"""Desired joint trajectories q_d(t) with exact derivatives (THEORY §7: q_d = [sin t, sin t]).

The controller needs q_d, q_d' and q_d'' ([C1]-[C3]); differentiating analytically keeps
χ free of the noise a numerical derivative of a sampled reference would inject.
Small per-joint vectors are tuples of floats throughout the control loop: at m = 2,
numpy's per-call overhead costs more than the arithmetic.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Iterator, List, NamedTuple, Optional, Sequence, Tuple


Vector = Tuple[float, ...]


class ReferenceSample(NamedTuple):
    """Desired positions, velocities and accelerations of every joint at one instant."""

    q: Vector
    dq: Vector
    ddq: Vector


@dataclass(frozen=True)
class SinusoidReference:
    """Per joint ``q_d,i(t) = A_i sin(ω_i t + φ_i) + offset_i``."""

    amplitude: Vector
    omega: Vector
    phase: Vector
    offset: Vector

    def __post_init__(self) -> None:
        n = len(self.amplitude)
        if n == 0 or not (len(self.omega) == len(self.phase) == len(self.offset) == n):
            raise ValueError("amplitude, omega, phase and offset need one entry per joint")
        for name in ("amplitude", "omega", "phase", "offset"):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))

    @property
    def n_joints(self) -> int:
        return len(self.amplitude)

    def sample(self, t: float) -> ReferenceSample:
        """Exact q_d, q_d', q_d'' at time t [s]."""
        q, dq, ddq = [], [], []
        for a, w, p, o in zip(self.amplitude, self.omega, self.phase, self.offset):
            s, c = math.sin(w * t + p), math.cos(w * t + p)
            q.append(a * s + o)
            dq.append(a * w * c)
            ddq.append(-a * w * w * s)
        return ReferenceSample(tuple(q), tuple(dq), tuple(ddq))


class SampledTrajectory:
    """A reference received as samples (q, q', q'') at increasing integer-ns times.

    Sampling at a stored time returns that sample exactly (the lockstep case, where the
    reference node publishes on the control grid); between samples each quantity is
    interpolated linearly (the real-time case, where a measurement may fall between grid
    points).  Before the first sample it returns None, and after the last too (the caller
    waits: the reference node's next horizon is on its way), unless ``hold_end``: then the
    last position is held at rest (q' = q'' = 0) for ever after, as joint_trajectory_controller
    holds a trajectory's last point (a planner's finite trajectory, a set point).
    """

    def __init__(self, times_ns: Sequence[int], q: Sequence[Vector], dq: Sequence[Vector], ddq: Sequence[Vector],
                 hold_end: bool = False) -> None:
        if not times_ns or not (len(times_ns) == len(q) == len(dq) == len(ddq)):
            raise ValueError("a sampled trajectory needs at least one point and q, dq, ddq for every point")
        if any(b <= a for a, b in zip(times_ns, times_ns[1:])):
            raise ValueError("sample times must increase strictly")
        self.times_ns = list(times_ns)
        self._q, self._dq, self._ddq = list(q), list(dq), list(ddq)
        self.hold_end = hold_end

    def points(self) -> Iterator[Tuple[int, ReferenceSample]]:
        """(time, sample) of every stored point, in time order."""
        for t, q, dq, ddq in zip(self.times_ns, self._q, self._dq, self._ddq):
            yield t, ReferenceSample(tuple(q), tuple(dq), tuple(ddq))

    def covers(self, t_ns: int) -> bool:
        return self.times_ns[0] <= t_ns and (self.hold_end or t_ns <= self.times_ns[-1])

    def sample(self, t_ns: int) -> Optional[ReferenceSample]:
        if not self.covers(t_ns):
            return None
        if t_ns > self.times_ns[-1]:  # held
            rest = (0.0,) * len(self._q[-1])
            return ReferenceSample(tuple(self._q[-1]), rest, rest)
        i = bisect.bisect_left(self.times_ns, t_ns)
        if self.times_ns[i] == t_ns:
            return ReferenceSample(tuple(self._q[i]), tuple(self._dq[i]), tuple(self._ddq[i]))
        t0, t1 = self.times_ns[i - 1], self.times_ns[i]
        a = (t_ns - t0) / (t1 - t0)
        lerp = lambda v: tuple(x + a * (y - x) for x, y in zip(v[i - 1], v[i]))  # noqa: E731
        return ReferenceSample(lerp(self._q), lerp(self._dq), lerp(self._ddq))


class ReferenceBuffer:
    """The trajectories received and still useful, kept in order of their first time.

    A reference node publishes horizons ahead of time, so the sample for tick k is normally
    here before the state for tick k arrives, whatever the order in which the two topics are
    delivered.  Trajectories are dropped by time (:meth:`prune`), never by count: at a high
    publish rate one message may hold a single point, and evicting by count could discard
    the sample of the current tick.  ``limit`` only bounds memory against a flood.  A 5 s
    horizon at 100 messages/s holds about 500 trajectories, so lookups bisect on the first
    times instead of scanning.

    Which trajectory answers, when several cover a time: the latest-starting one (of equal
    starts, the later received).  A new trajectory that starts at or after ``now`` (the
    caller's current time) supersedes the stored ones that start after it: the reference
    changed shape and was republished from now.  One that starts before ``now`` only joins:
    it is either the new horizon of a clock that went back, arriving before the caller's
    jump callback (which then calls :meth:`forget_after`), or the first message of a
    restarted reference node that has not heard /clock yet, which must not wipe the valid
    horizon of its predecessor.
    """

    def __init__(self, limit: int = 10_000) -> None:
        self._limit = limit
        self._items: List[SampledTrajectory] = []
        self._starts: List[int] = []  # first time of each item, non-decreasing

    def add(self, trajectory: SampledTrajectory, now_ns: Optional[int] = None) -> None:
        start = trajectory.times_ns[0]
        if now_ns is None or start >= now_ns:
            self.forget_after(start)
        i = bisect.bisect_right(self._starts, start)
        self._items.insert(i, trajectory)
        self._starts.insert(i, start)
        if len(self._items) > self._limit:
            del self._items[0], self._starts[0]

    def forget_after(self, t_ns: int) -> None:
        """Drop the trajectories that start after ``t_ns`` (after a jump back: the old future)."""
        keep = bisect.bisect_right(self._starts, t_ns)
        del self._items[keep:], self._starts[keep:]

    def prune(self, before_ns: int) -> None:
        """Forget trajectories that end before ``before_ns`` (the controller is past them),
        but the latest-starting one if it holds its end (it still answers)."""
        # only those starting by ``before_ns`` can end before it: a few, of the ~500 a 5 s
        # horizon holds, so the 100 Hz reference costs the 1 kHz loop a bisection, not a scan
        last = len(self._items) - 1
        for i in reversed(range(bisect.bisect_right(self._starts, before_ns))):
            t = self._items[i]
            if t.times_ns[-1] < before_ns and not (i == last and t.hold_end):
                del self._items[i], self._starts[i]

    def end_ns(self) -> Optional[int]:
        """Latest time any stored trajectory reaches (for "waiting for a reference" messages)."""
        return max((t.times_ns[-1] for t in self._items), default=None)

    def sample(self, t_ns: int) -> Optional[ReferenceSample]:
        """The sample at ``t_ns`` from the latest-starting trajectory that covers it (of two
        that overlap, the later one was received later: it answers)."""
        for i in range(bisect.bisect_right(self._starts, t_ns) - 1, -1, -1):
            s = self._items[i].sample(t_ns)
            if s is not None:
                return s
        return None
