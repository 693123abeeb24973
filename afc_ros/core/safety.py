"""Safety rules shared by the control laws, the plant and the controller node (not in the paper).

* ``saturate``: the effort limit (doc/decisions/0010-effort-saturation.md);
* ``trip_reason``: the divergence trip (doc/decisions/0011-divergence-trip.md).
"""

from __future__ import annotations

import math
from typing import Optional, Sequence, Tuple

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
