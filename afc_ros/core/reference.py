"""Desired joint trajectories q_d(t) with exact derivatives (THEORY §7: q_d = [sin t, sin t]).

The controller needs q_d, q_d' and q_d'' ([C1]-[C3]); differentiating analytically keeps
χ free of the noise a numerical derivative of a sampled reference would inject.
Small per-joint vectors are tuples of floats throughout the control loop: at m = 2,
numpy's per-call overhead costs more than the arithmetic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Tuple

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
        q, dq, ddq = [], [], []
        for a, w, p, o in zip(self.amplitude, self.omega, self.phase, self.offset):
            s, c = math.sin(w * t + p), math.cos(w * t + p)
            q.append(a * s + o)
            dq.append(a * w * c)
            ddq.append(-a * w * w * s)
        return ReferenceSample(tuple(q), tuple(dq), tuple(ddq))
