"""Torque disturbances d(t, q, q') of THEORY [P1] and §7, each a small composable object.

Every model is a callable ``d(t, q, dq) -> (d_1, …, d_m)``, one torque per joint, for any
number of joints (its per-joint arrays say how many), evaluated at each RK4 stage, so it
must be a smooth (at least continuous) function of time for the integrator to keep its
order: that is why the random noise is interpolated rather than piecewise constant.
Instances are built from the plant's ``disturbance.*`` parameters (afc_ros.configuration.schema).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence, Tuple

import numpy as np

Vector = Tuple[float, ...]  # one value per joint


@dataclass(frozen=True)
class SinusoidalTorque:
    """``d_i(t) = bias_i + amplitude_i sin(omega t + phase)``, the case-(b) torque of THEORY §7.

    With the defaults of ``paper_b.yaml`` this is ``[2 + 5 sin 2t, 1 + 2.5 sin 2t]`` N·m.
    """

    bias: Vector
    amplitude: Vector
    omega: float
    phase: float = 0.0

    def __call__(self, t: float, q: Vector, dq: Vector) -> Vector:
        s = math.sin(self.omega * t + self.phase)
        return tuple(b + a * s for b, a in zip(self.bias, self.amplitude))


@dataclass(frozen=True)
class Friction:
    """Joint friction ``d_i = −(viscous_i q'_i + coulomb_i tanh(q'_i / smoothing))``.

    The tanh replaces sign(q') so the right-hand side stays Lipschitz for RK4; ``smoothing``
    (rad/s) is the velocity below which Coulomb friction fades out linearly.
    """

    viscous: Vector
    coulomb: Vector
    smoothing: float = 0.01

    def __call__(self, t: float, q: Vector, dq: Vector) -> Vector:
        vs = self.smoothing
        return tuple(-(b * v + c * math.tanh(v / vs)) for b, c, v in zip(self.viscous, self.coulomb, dq))

    def torque(self, dq: np.ndarray) -> np.ndarray:
        """d_i at the velocities ``dq`` as an array (``__call__`` without the time and positions
        it ignores)."""
        v = np.asarray(dq, dtype=float)
        return -(np.asarray(self.viscous) * v + np.asarray(self.coulomb) * np.tanh(v / self.smoothing))

    def damping(self, dq: np.ndarray) -> np.ndarray:
        """−∂d_i/∂q'_i ≥ 0 at ``dq``, [P6].  Its peak, at rest, is viscous_i + coulomb_i /
        smoothing: the tanh that keeps RK4's right-hand side smooth is a steep one."""
        th = np.tanh(np.asarray(dq, dtype=float) / self.smoothing)
        return np.asarray(self.viscous) + np.asarray(self.coulomb) / self.smoothing * (1.0 - th * th)

    def dissipation(self, dq: np.ndarray) -> float:
        """Σ_i Φ_i(q'_i), the convex potential whose gradient is −d, [P6]:
        Φ_i(w) = viscous_i w²/2 + coulomb_i smoothing log cosh(w / smoothing)."""
        v = np.asarray(dq, dtype=float)
        x = np.abs(v) / self.smoothing
        log_cosh = x + np.log1p(np.exp(-2.0 * x)) - math.log(2.0)  # without overflow at large x
        return float(np.sum(0.5 * np.asarray(self.viscous) * v * v
                            + np.asarray(self.coulomb) * self.smoothing * log_cosh))

    @property
    def linear(self) -> bool:
        """Viscous only: the implicit step's equation is linear, one Newton step solves it."""
        return not any(self.coulomb)


@dataclass
class RandomTorqueNoise:
    """Seeded Gaussian torque noise, sampled every ``sample_period`` s and linearly interpolated.

    The value at time t depends only on (seed, t), never on how often or in which order the
    integrator asks, so runs are reproducible whatever the sub-step count.  Samples are
    drawn lazily in blocks as simulated time advances.
    """

    std: Vector
    sample_period: float = 0.01
    seed: int = 0
    _samples: np.ndarray = field(init=False, repr=False)
    _rng: np.random.Generator = field(init=False, repr=False)

    _BLOCK = 4096

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._samples = np.empty((0, len(self.std)))

    def _ensure(self, k: int) -> None:
        while k + 1 >= len(self._samples):
            block = self._rng.standard_normal((self._BLOCK, len(self.std))) * np.asarray(self.std)
            self._samples = np.vstack((self._samples, block))

    def samples_until(self, t: float) -> np.ndarray:
        """The samples (one row of m per sample time) drawn so far, at least up to the one after time ``t``."""
        self._ensure(int(max(t, 0.0) / self.sample_period))
        return self._samples

    def __call__(self, t: float, q: Vector, dq: Vector) -> Vector:
        s = max(t, 0.0) / self.sample_period
        k = int(s)
        self._ensure(k)
        a = s - k
        lo, hi = self._samples[k], self._samples[k + 1]
        return tuple(float(v) for v in lo + a * (hi - lo))


@dataclass(frozen=True)
class SumOfDisturbances:
    """Sum of several disturbance models (e.g. friction + noise + a load torque)."""

    parts: Sequence

    def __call__(self, t: float, q: Vector, dq: Vector) -> Vector:
        total = [0.0] * len(q)
        for part in self.parts:
            for j, d in enumerate(part(t, q, dq)):
                total[j] += d
        return tuple(total)
