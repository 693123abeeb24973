"""The mathematics, plain numpy (``kernels``: their numba twins), no ROS: the arm (``arm``: the
paper's closed form; ``urdf``: any URDF, by Pinocchio; ``plant``: either behind one
integrator; ``interface``: behind a robot's torque interface), the fuzzy basis (``fuzzy``),
the adaptive law (``controller``; ``residual`` for many joints), the baselines
(``baselines``), the law registry (``laws``), the references (``reference``), disturbances,
safety trips, internals, metrics and the offline loop (``simulate``); ``compiled`` puts the
kernels behind the same interfaces.  Every equation cites its label in doc/theory.md.
"""

__all__ = ["arm", "baselines", "compiled", "controller", "disturbance", "fuzzy", "interface", "internals", "laws",
           "linalg", "metrics", "plant", "reference", "residual", "safety", "simulate", "timing", "tracking", "urdf"]
