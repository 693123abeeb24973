"""Desired joint trajectories q_d(t) with exact derivatives (THEORY §7: q_d = [sin t, sin t]).

The controller needs q_d, q_d' and q_d'' ([C1]-[C3]); differentiating analytically keeps
χ free of the noise a numerical derivative of a sampled reference would inject.
Small per-joint vectors are tuples of floats throughout the control loop: at m = 2,
numpy's per-call overhead costs more than the arithmetic.
"""

from __future__ import annotations

import bisect
import collections
import math
from dataclasses import dataclass
from typing import Deque, NamedTuple, Optional, Sequence, Tuple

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
    points).  Outside [first, last] it returns None: the caller decides to wait or hold.
    """

    def __init__(self, times_ns: Sequence[int], q: Sequence[Vector], dq: Sequence[Vector], ddq: Sequence[Vector]) -> None:
        if not times_ns or not (len(times_ns) == len(q) == len(dq) == len(ddq)):
            raise ValueError("a sampled trajectory needs at least one point and q, dq, ddq for every point")
        if any(b <= a for a, b in zip(times_ns, times_ns[1:])):
            raise ValueError("sample times must increase strictly")
        self.times_ns = list(times_ns)
        self._q, self._dq, self._ddq = list(q), list(dq), list(ddq)

    def covers(self, t_ns: int) -> bool:
        return self.times_ns[0] <= t_ns <= self.times_ns[-1]

    def sample(self, t_ns: int) -> Optional[ReferenceSample]:
        if not self.covers(t_ns):
            return None
        i = bisect.bisect_left(self.times_ns, t_ns)
        if self.times_ns[i] == t_ns:
            return ReferenceSample(tuple(self._q[i]), tuple(self._dq[i]), tuple(self._ddq[i]))
        t0, t1 = self.times_ns[i - 1], self.times_ns[i]
        a = (t_ns - t0) / (t1 - t0)
        lerp = lambda v: tuple(x + a * (y - x) for x, y in zip(v[i - 1], v[i]))  # noqa: E731
        return ReferenceSample(lerp(self._q), lerp(self._dq), lerp(self._ddq))


class ReferenceBuffer:
    """The trajectories received and still useful; the newest one covering t answers.

    A reference node publishes horizons ahead of time, so the sample for tick k is normally
    here before the state for tick k arrives, whatever the order in which the two topics are
    delivered.  Trajectories are dropped by time (:meth:`prune`), never by count: at a high
    publish rate one message may hold a single point, and evicting by count could discard
    the sample of the current tick.  ``limit`` only bounds memory against a flood.
    """

    def __init__(self, limit: int = 10_000) -> None:
        self._items: Deque[SampledTrajectory] = collections.deque(maxlen=limit)

    def add(self, trajectory: SampledTrajectory) -> None:
        self._items.append(trajectory)

    def clear(self) -> None:
        self._items.clear()

    def prune(self, before_ns: int) -> None:
        """Forget trajectories that end before ``before_ns`` (the controller is past them)."""
        self._items = collections.deque((t for t in self._items if t.times_ns[-1] >= before_ns),
                                        maxlen=self._items.maxlen)

    def end_ns(self) -> Optional[int]:
        """Latest time any stored trajectory reaches (for "waiting for a reference" messages)."""
        return max((t.times_ns[-1] for t in self._items), default=None)

    def sample(self, t_ns: int) -> Optional[ReferenceSample]:
        for traj in reversed(self._items):
            s = traj.sample(t_ns)
            if s is not None:
                return s
        return None
