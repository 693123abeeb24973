"""Fuzzy basis functions ξ(x) of the full-grid rule base, THEORY [F1] (seed eqs. 18-20).

Singleton fuzzifier, product inference and centre-average defuzzifier over the full grid
of per-input Gaussian memberships.  Because the rule base is the full grid, the
normalisation Σ_l Π_i μ factorises, so ξ equals the Kronecker product of the per-input
normalised memberships (the form THEORY writes as [F1]).

It is computed in log space: log of rule l's firing strength is −½ Σ_i z²_{i,j_i(l)}, one
product of a fixed 0/1 selector matrix with the P = Σ_i p_i squared scaled distances, then
one exp and one normalisation over the L rules.  Far outside the centres every firing
strength underflows; only then each input's distances are shifted by their minimum (which
divides every memberships vector by its largest entry and cancels in the normalisation),
so ξ stays a correct partition of unity up to |x_i| ≈ 1e15 (beyond, x − c rounds to the same
number for every centre), far past any state the divergence guard lets through.
"""

from __future__ import annotations

import itertools
import math
from typing import List, Sequence

import numpy as np

# Below this sum of firing strengths, relative accuracy is at risk: use the shifted form.
_UNDERFLOW_GUARD = 1e-150


class FuzzyBasis:
    """ξ(x) ∈ R^L, L = Π_i p_i, with ξ_l ≥ 0 and Σ_l ξ_l = 1 (for |x_i| up to about 1e15).

    ``centers[i]`` and ``widths[i]`` are the Gaussian centres and standard deviations of
    input i (THEORY §3: c = {−1.25, 0, 1.25}, σ = 0.5 for each of the 4 state inputs).
    Rule l = (j_1, …, j_n) is enumerated row-major, input 1 most significant (np.kron order).
    """

    def __init__(self, centers: Sequence[Sequence[float]], widths: Sequence[Sequence[float]]) -> None:
        if len(centers) == 0 or len(centers) != len(widths):
            raise ValueError("centers and widths must be non-empty and list one entry per input")
        self.centers: List[np.ndarray] = []
        self.widths: List[np.ndarray] = []
        for i, (c, w) in enumerate(zip(centers, widths)):
            c, w = np.asarray(c, dtype=float), np.asarray(w, dtype=float)
            if c.ndim != 1 or c.size == 0 or w.shape != c.shape:
                raise ValueError(f"input {i}: need one width per centre and at least one centre")
            if not np.all(np.isfinite(c)) or not np.all(np.isfinite(w) & (w > 0.0)):
                raise ValueError(f"input {i}: centres must be finite and widths finite and > 0")
            self.centers.append(c)
            self.widths.append(w)
        sizes = [c.size for c in self.centers]
        self.n_inputs = len(sizes)
        self.n_rules = math.prod(sizes)
        self._input_of = np.repeat(np.arange(self.n_inputs), sizes)  # input index of each membership
        self._c = np.concatenate(self.centers)
        self._inv_w = 1.0 / np.concatenate(self.widths)
        self._sizes = np.asarray(sizes)
        self._starts = np.concatenate(([0], np.cumsum(sizes)[:-1]))
        self._selector = np.zeros((self.n_rules, self._c.size))
        for rule, js in enumerate(itertools.product(*(range(p) for p in sizes))):
            self._selector[rule, self._starts + np.asarray(js)] = 1.0

    @classmethod
    def uniform(cls, n_inputs: int, centers: Sequence[float], width: float) -> "FuzzyBasis":
        """Same memberships on every input (the paper's design)."""
        return cls([centers] * n_inputs, [[width] * len(centers)] * n_inputs)

    def memberships(self, x: Sequence[float]) -> List[np.ndarray]:
        """Per-input normalised memberships μ_j(x_i) / Σ_j μ_j(x_i): the factors of [F1]."""
        z2 = self._scaled_sq_distances(x)
        m = np.exp(-0.5 * self._shifted(z2))
        return [seg / seg.sum() for seg in np.split(m, self._starts[1:])]

    def __call__(self, x: Sequence[float]) -> np.ndarray:
        """ξ(x): normalised product-inference firing strengths of all L rules, [F1]."""
        z2 = self._scaled_sq_distances(x)
        fire = np.exp(-0.5 * (self._selector @ z2))
        total = fire.sum()
        if not total > _UNDERFLOW_GUARD:
            fire = np.exp(-0.5 * (self._selector @ self._shifted(z2)))
            total = fire.sum()
        fire /= total
        return fire

    def _shifted(self, z2: np.ndarray) -> np.ndarray:
        """z² minus each input's smallest z²: every membership vector divided by its maximum."""
        return z2 - np.repeat(np.minimum.reduceat(z2, self._starts), self._sizes)

    def _scaled_sq_distances(self, x: Sequence[float]) -> np.ndarray:
        """((x_i − c_j) / σ_j)² for every membership j of every input i."""
        z = (np.asarray(x, dtype=float)[self._input_of] - self._c) * self._inv_w
        return z * z
