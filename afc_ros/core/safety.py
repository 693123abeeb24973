"""Safety rules shared by the control laws, the plant and the controller node (not in the paper).

* ``saturate``: the effort limit (doc/decisions.md, "Effort saturation");
* ``trip_reason``: the divergence trip (doc/decisions.md, "Divergence trip").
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
