"""The derivatives of a trajectory sent as positions (and perhaps velocities) only: splines
through its points.  Its own module, apart from core.reference, because scipy's splines take
0.5 s to import: the nodes that decode trajectories import it at start (protocol.messages),
never at the first such message in the real-time loop, and the offline tools, which never
meet one, do not import it at all.
"""

from __future__ import annotations

from typing import List, Optional, Sequence, Tuple

import numpy as np
from scipy.interpolate import CubicHermiteSpline, CubicSpline

from .reference import Vector


def derivatives(times_ns: Sequence[int], q: Sequence[Vector],
                dq: Optional[Sequence[Vector]] = None) -> Tuple[List[Vector], List[Vector]]:
    """Velocities and accelerations for a trajectory given by positions (and perhaps
    velocities) only, as a publisher that follows joint_trajectory_controller's conventions
    may send it (doc/ros_interfaces.md, "reference").

    Positions only: the cubic spline through the points (scipy's CubicSpline, not-a-knot
    ends), its first and second derivatives at the points; two points: the straight line
    between them (constant velocity, no acceleration); one point: a set point (q' = q'' = 0).
    Positions and velocities: the cubic Hermite spline through both, its second derivative.
    Either spline is C² (C¹ for Hermite) inside one message; two messages join where they
    meet, so a publisher that wants a smooth reference across messages sends overlapping or
    complete trajectories, or the derivatives themselves.
    """
    m = len(q[0])
    if len(q) == 1:
        return [dq[0] if dq else (0.0,) * m], [(0.0,) * m]
    t = (np.asarray(times_ns, dtype=np.int64) - times_ns[0]) * 1e-9  # from the first: wall-clock ns lose digits
    y = np.asarray(q, dtype=float)
    if dq is not None:
        spline = CubicHermiteSpline(t, y, np.asarray(dq, dtype=float), axis=0)
        velocities = [tuple(v) for v in dq]
    elif len(q) == 2:
        slope = (y[1] - y[0]) / (t[1] - t[0])
        return [tuple(map(float, slope))] * 2, [(0.0,) * m] * 2
    else:
        spline = CubicSpline(t, y, axis=0, bc_type="not-a-knot")
        velocities = [tuple(map(float, v)) for v in spline(t, 1)]
    return velocities, [tuple(map(float, a)) for a in spline(t, 2)]
