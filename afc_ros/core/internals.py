"""What a control law reports beside its torque, declared once: name, shape, unit, meaning.

Every law's ``update`` returns its internals as a dict keyed by these names (the readable
classes build it, core.compiled unpacks the kernels' output by a :class:`Layout` in this
order); ``~/state`` labels them ``name`` or ``name.j`` per joint, the bag keeps those labels,
and the analysis, the report and the plots ask for them by the names here, which
:func:`known` checks at import.  A law's list is in afc_ros.core.laws; test/unit/test_compiled.py
checks that both numerics of every law return exactly it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Iterable, List, Sequence, Tuple

from .reference import Vector


@dataclass(frozen=True)
class Internal:
    name: str
    per_joint: bool  # a vector of m values (one per joint), else one value
    unit: str
    meaning: str  # with the THEORY label of its equation


INTERNALS: Dict[str, Internal] = {i.name: i for i in (
    Internal("kappa", True, "rad/s", "filtered error κ = e' + Λ e [C2]"),
    Internal("u_c", True, "N m", "certainty-equivalence term u_c = Ĝᵀ R w [C7]"),
    Internal("u_0", True, "N m", "its residual u_0 = ε0 R w: Ĝ u_c = w − u_0 [C8]"),
    Internal("u_r", True, "N m", "robust term [C10] (per-joint structure: [R4])"),
    Internal("delta", False, "1", "adaptive δ [C14]"),
    Internal("phi", False, "N m rad/s", "Φ, the bound the robust term covers [C9]"),
    Internal("theta_f_norm", False, "1", "‖θ_f‖ of the θ that produced u [C12]"),
    Internal("theta_g_norm", False, "1", "‖θ_g‖ of the θ that produced u [C13]"),
    Internal("min_sigma_g_hat", False, "1", "smallest singular value of Ĝ(x) (Assumption 1, fix 3)"),
    Internal("u_model", True, "N m", "the nominal model's torque M0 q_r'' + C0 q_r' + g0 [R2]"),
    Internal("u_w", True, "N m", "the learned per-joint residual ŵ_i = θ_iᵀ ξ_i(z_i) [R3]"),
    Internal("rho", True, "N m", "adaptive gain ρ_i of the robust term [R6]"),
    Internal("theta_w_norm", False, "N m", "‖θ‖ of the per-joint consequents that produced u [R5]"),
    Internal("saturated", False, "1", "1 when the effort limit clamped the torque, else 0"),
)}

SATURATED = "saturated"
#: What every law reports even when the analysis does not ask (``record`` false).
ALWAYS = (SATURATED,)
#: The adaptive fuzzy law's internals, in the compiled kernel's output order.
AFC = ("kappa", "u_c", "u_0", "u_r", "delta", "phi", "theta_f_norm", "theta_g_norm", "min_sigma_g_hat", "saturated")
#: The adaptive fuzzy law's with the per-joint rule base (core.residual), in its kernel's order.
RESIDUAL = ("kappa", "u_model", "u_w", "u_r", "rho", "theta_w_norm", "saturated")
#: The baselines' (pd, ct).
BASELINE = ("kappa", "saturated")


def known(names: Iterable[str]) -> Tuple[str, ...]:
    """``names`` as a tuple, each one declared above; a misspelt one is a KeyError at import."""
    names = tuple(names)
    for name in names:
        if name not in INTERNALS:
            raise KeyError(f"{name!r} is no declared controller internal ({', '.join(INTERNALS)})")
    return names


def label_problem(label: str) -> str:
    """What is wrong with a ``~/state`` entry label ('' if nothing): a declared scalar is
    ``name``, a per-joint one ``name.j``."""
    name, dot, joint = label.partition(".")
    if name not in INTERNALS:
        return f"undeclared entry {label!r}"
    if INTERNALS[name].per_joint != bool(dot) or (dot and not joint.isdigit()):
        return f"entry {label!r} is not of {name}'s shape ({'name.j' if INTERNALS[name].per_joint else 'name'})"
    return ""


class Layout:
    """Where each of ``names`` sits in a flat array for m joints, in their declared order (a
    kernel's output); made once per controller, so that a tick only slices."""

    def __init__(self, names: Sequence[str], m: int) -> None:
        self._slots: List[Tuple[str, int, int]] = []  # name, start, stop (stop 0: one value at start)
        i = 0
        for name in known(names):
            if INTERNALS[name].per_joint:
                self._slots.append((name, i, i + m))
                i += m
            else:
                self._slots.append((name, i, 0))
                i += 1
        self.size = i

    def unpack(self, values: Sequence[float]) -> Dict[str, float | Vector]:
        return {name: tuple(values[a:b]) if b else values[a] for name, a, b in self._slots}


for _names in (ALWAYS, AFC, RESIDUAL, BASELINE):
    known(_names)
