"""Torque disturbances d(t, q, q') of THEORY [P1] and §7, each a small composable object.

Every model is a callable ``d(t, q, dq) -> (d1, d2)`` evaluated at each RK4 stage, so it
must be a smooth (at least continuous) function of time for the integrator to keep its
order: that is why the random noise is interpolated rather than piecewise constant.
Instances are built from the plant's ``disturbance.*`` parameters (afc_ros.configuration.schema).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence, Tuple

import numpy as np

Pair = Tuple[float, float]


@dataclass(frozen=True)
class SinusoidalTorque:
    """``d_i(t) = bias_i + amplitude_i sin(omega t + phase)``, the case-(b) torque of THEORY §7.

    With the defaults of ``paper_b.yaml`` this is ``[2 + 5 sin 2t, 1 + 2.5 sin 2t]`` N·m.
    """

    bias: Pair
    amplitude: Pair
    omega: float
    phase: float = 0.0

    def __call__(self, t: float, q: Pair, dq: Pair) -> Pair:
        s = math.sin(self.omega * t + self.phase)
        return self.bias[0] + self.amplitude[0] * s, self.bias[1] + self.amplitude[1] * s


@dataclass(frozen=True)
class Friction:
    """Joint friction ``d_i = −(viscous_i q'_i + coulomb_i tanh(q'_i / smoothing))``.

    The tanh replaces sign(q') so the right-hand side stays Lipschitz for RK4; ``smoothing``
    (rad/s) is the velocity below which Coulomb friction fades out linearly.
    """

    viscous: Pair
    coulomb: Pair
    smoothing: float = 0.01

    def __call__(self, t: float, q: Pair, dq: Pair) -> Pair:
        vs = self.smoothing
        return (
            -(self.viscous[0] * dq[0] + self.coulomb[0] * math.tanh(dq[0] / vs)),
            -(self.viscous[1] * dq[1] + self.coulomb[1] * math.tanh(dq[1] / vs)),
        )


@dataclass
class RandomTorqueNoise:
    """Seeded Gaussian torque noise, sampled every ``sample_period`` s and linearly interpolated.

    The value at time t depends only on (seed, t), never on how often or in which order the
    integrator asks, so runs are reproducible whatever the sub-step count.  Samples are
    drawn lazily in blocks as simulated time advances.
    """

    std: Pair
    sample_period: float = 0.01
    seed: int = 0
    _samples: np.ndarray = field(init=False, repr=False)
    _rng: np.random.Generator = field(init=False, repr=False)

    _BLOCK = 4096

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._samples = np.empty((0, 2))

    def _ensure(self, k: int) -> None:
        while k + 1 >= len(self._samples):
            block = self._rng.standard_normal((self._BLOCK, 2)) * np.asarray(self.std)
            self._samples = np.vstack((self._samples, block))

    def samples_until(self, t: float) -> np.ndarray:
        """The samples (rows of 2) drawn so far, at least up to the one after time ``t``."""
        self._ensure(int(max(t, 0.0) / self.sample_period))
        return self._samples

    def __call__(self, t: float, q: Pair, dq: Pair) -> Pair:
        s = max(t, 0.0) / self.sample_period
        k = int(s)
        self._ensure(k)
        a = s - k
        lo, hi = self._samples[k], self._samples[k + 1]
        return float(lo[0] + a * (hi[0] - lo[0])), float(lo[1] + a * (hi[1] - lo[1]))


@dataclass(frozen=True)
class SumOfDisturbances:
    """Sum of several disturbance models (e.g. friction + noise + a load torque)."""

    parts: Sequence

    def __call__(self, t: float, q: Pair, dq: Pair) -> Pair:
        d1 = d2 = 0.0
        for part in self.parts:
            a, b = part(t, q, dq)
            d1 += a
            d2 += b
        return d1, d2
