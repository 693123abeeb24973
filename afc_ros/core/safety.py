"""Safety rules shared by the control laws, the plant and the controller node (not in the paper).

* ``saturate``: the effort limit (doc/decisions/0010-effort-saturation.md);
* ``trip_reason``: the divergence trip (doc/decisions/0011-divergence-trip.md);
* ``JointLimits``: a real arm's joint limits, where the plant stops the arm and, by a margin
  before them, the controller trips (doc/decisions/0073-joint-limits.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional, Sequence, Tuple

import numpy as np

from .reference import ReferenceSample, Vector
from .tracking import tracking_errors


def saturate(u: Sequence[float], limit: Optional[Sequence[float]]) -> Tuple[Vector, bool]:
    """Clamp each joint's effort to [-limit_j, limit_j] (limit_j = 0: unlimited); and whether
    any joint was clamped.  A non-finite effort is left as it is: clamping NaN would hide a
    fault that the divergence check must see."""
    u = tuple(u)
    if limit is None:
        return u, False
    out = tuple(max(-lim, min(lim, v)) if lim > 0.0 and math.isfinite(v) else v for v, lim in zip(u, limit))
    return out, out != u


def rate_steps(rate: Optional[Sequence[float]], m: int, dt: float) -> Optional[tuple]:
    """A torque-rate limit [N m/s] (one value: every joint; None or all 0: none) as the largest
    change per tick, or None."""
    if rate is None or not any(rate):
        return None
    rate = tuple(rate) * m if len(rate) == 1 else tuple(rate)
    if len(rate) != m:
        raise ValueError(f"torque_rate_limit needs 1 or {m} entries")
    return tuple(float(r) * dt for r in rate)


def limit_command(u: Sequence[float], previous: Sequence[float], max_change: Optional[Sequence[float]],
                  limit: Optional[Sequence[float]]) -> Tuple[Vector, bool]:
    """A command as a torque-rate-limited interface takes it, [I5]: at most max_change_j from
    ``previous`` per cycle (0 or None: no limit), then the effort limit (``saturate``); and
    whether either changed it.  The robot's interface applies it to what it accepts, a law with
    interface.torque_rate_limit to what it commands (and then does not adapt on the change it
    could not make)."""
    u = tuple(u)
    limited = u if max_change is None else tuple(
        a + max(-d, min(d, v - a)) if d > 0.0 and math.isfinite(v) else v for v, a, d in zip(u, previous, max_change))
    out, clamped = saturate(limited, limit)
    return out, clamped or limited != u


def trip_reason(x: Sequence[float], ref: ReferenceSample, lam: Sequence[float], max_error: float,
                max_kappa: float) -> Optional[str]:
    """Why the loop must stop commanding the arm, or None: a tracking error max_j |e_j| or a
    filtered error ‖κ‖ [C2] beyond its bound (0 = that check off)."""
    e, _, kappa, _ = tracking_errors(x, ref, lam)
    worst = max(abs(v) for v in e)
    if max_error > 0.0 and not worst <= max_error:  # NaN trips too
        return f"|e| = {worst:.3g} rad > trip.max_error {max_error:g} rad"
    norm = math.sqrt(sum(k * k for k in kappa))
    if max_kappa > 0.0 and not norm <= max_kappa:
        return f"‖κ‖ = {norm:.3g} rad/s > trip.max_kappa {max_kappa:g} rad/s"
    return None


@dataclass(frozen=True)
class JointLimits:
    """A real arm's joint limits, a URDF's ``<limit lower upper velocity>`` per joint: ∓inf
    (inf) where a joint has none (a continuous joint's position; a velocity of 0 in the URDF)."""

    names: Tuple[str, ...]
    lower: Tuple[float, ...]
    upper: Tuple[float, ...]
    velocity: Tuple[float, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "_bounds", (np.asarray(self.lower, dtype=float),  # arrays once, for every tick
                                             np.asarray(self.upper, dtype=float),
                                             np.asarray(self.velocity, dtype=float)))
        object.__setattr__(self, "_span", np.asarray(self.upper, dtype=float) - np.asarray(self.lower, dtype=float))

    @property
    def any(self) -> bool:
        """Whether any joint has a finite limit (else nothing needs checking)."""
        return any(math.isfinite(v) for v in self.lower + self.upper + self.velocity)

    def violation(self, t: float, x: Sequence[float]) -> Optional[str]:
        """Why the arm at ``x`` (after the step ending at ``t``) is past a limit, or None: the
        robot's protective stop, naming the first joint past its limit."""
        hit = self._first(x, 0.0, 0.0)
        if hit is None:
            return None
        j, kind, value, bound = hit
        if kind == "velocity":
            return (f"{self.names[j]} at {value:.4g}/s, past its velocity limit {bound:g}/s (the URDF's <limit "
                    f"velocity>); the arm stopped at t = {t:.3f} s")
        return (f"{self.names[j]} at {value:.6g}, past its {kind} limit {bound:.6g} (the URDF's <limit>); the arm "
                f"stopped at t = {t:.3f} s")

    def trip_reason(self, x: Sequence[float], position_margin: float, velocity_margin: float) -> Optional[str]:
        """Why a controller must stop before a limit, or None: a joint within
        ``position_margin`` of a position limit, or faster than (1 − ``velocity_margin``) of
        its velocity limit (0: that check off).  A joint whose range is no wider than twice
        the margin (a gripper's finger: 4 cm) has no position check: it would always trip."""
        margin = np.where(self._span > 2.0 * position_margin, position_margin, -math.inf) \
            if position_margin > 0.0 else np.full(len(self.names), -math.inf)
        hit = self._first(x, margin, velocity_margin if velocity_margin > 0.0 else -math.inf)
        if hit is None:
            return None
        j, kind, value, bound = hit
        if kind == "velocity":
            return (f"{self.names[j]} at {value:.4g}/s, beyond {1.0 - velocity_margin:.0%} of its velocity limit "
                    f"{bound:g}/s (trip.velocity_margin {velocity_margin:g})")
        return (f"{self.names[j]} at {value:.6g}, within trip.position_margin {position_margin:g} of its {kind} "
                f"limit {bound:.6g}")

    def _first(self, x: Sequence[float], margin: Any, share: float) -> Optional[Tuple[int, str, float, float]]:
        """(joint, "lower" | "upper" | "velocity", its position or velocity, the limit) of the
        first joint within ``margin`` (one value, or one per joint) of a position limit or
        faster than (1 − ``share``) of its velocity limit; None if none is (a margin or share
        of −inf: that check off)."""
        low, high, fast = self._bounds
        x = np.asarray(x, dtype=float)
        q, dq = x[0::2], x[1::2]
        below, above, speeding = q < low + margin, q > high - margin, np.abs(dq) > fast * (1.0 - share)
        past = below | above | speeding
        if not past.any():
            return None
        j = int(np.argmax(past))
        if below[j]:
            return j, "lower", float(q[j]), float(low[j])
        if above[j]:
            return j, "upper", float(q[j]), float(high[j])
        return j, "velocity", float(dq[j]), float(fast[j])
