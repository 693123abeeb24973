"""Tracking errors shared by every control law, THEORY [C1]-[C3], and the controller interface.

The state is ``x = [q1, q1', q2, q2', ...]`` (joint-major, THEORY §1), so positions are
``x[0::2]`` and velocities ``x[1::2]`` for any number of joints m.  Per-joint vectors are
tuples of floats (see afc_ros.core.reference for why).
"""

from __future__ import annotations

from typing import Dict, NamedTuple, Protocol, Sequence, Union

from .reference import ReferenceSample, Vector

Internals = Dict[str, Union[float, Vector]]


class ControlOutput(NamedTuple):
    """One control tick's result: the torque to apply and what produced it (for analysis)."""

    effort: Vector
    internals: Internals


class Controller(Protocol):
    """Common interface of the adaptive law and the baselines (``afc``, ``pd``, ``ct``)."""

    n_joints: int

    def update(self, t: float, x: Sequence[float], ref: ReferenceSample, record: bool = True) -> ControlOutput:
        """Effort for this control tick; adaptive laws also advance their parameters.  With
        ``record`` false the internals may hold only ``saturated``: what only analysis reads
        need not be computed."""

    def reset(self) -> None:
        """Return to the initial (unlearned) state."""

    def forget_command(self) -> None:
        """Let the next command start from none (zero), keeping what was learned: a plant that
        restarted, or a clock that jumped back, holds no command of this law (the rate limit
        and [C16]'s prediction start from the command the arm holds)."""


class TrackingErrors(NamedTuple):
    e: Vector
    de: Vector
    kappa: Vector
    chi: Vector


def tracking_errors(x: Sequence[float], ref: ReferenceSample, lam: Sequence[float]) -> TrackingErrors:
    """``e = q_d − q`` [C1], ``κ = e' + Λ e`` [C2], ``χ = q_d'' + Λ e'`` [C3] (Λ diagonal)."""
    e = tuple(qd - q for qd, q in zip(ref.q, x[0::2]))
    de = tuple(dqd - dq for dqd, dq in zip(ref.dq, x[1::2]))
    kappa = tuple(d + l * v for d, l, v in zip(de, lam, e))
    chi = tuple(a + l * d for a, l, d in zip(ref.ddq, lam, de))
    return TrackingErrors(e, de, kappa, chi)
