"""Compiled baselines of THEORY §2, as afc_ros.core.baselines (the reference implementation).

``inp`` is ``[x (2m), q_d (m), q_d' (m), q_d'' (m)]`` as for the adaptive law; ``out`` gets
``[u (m), κ (m), saturated]``; ``limit`` is the per-joint effort limit (0 = unlimited).  The
two-link arm's laws take its closed form [P2]-[P5]; a URDF arm's take the model's kinematic
tree (kernels/tree.py): g(q) and M v + C q' + g by RNEA, no Pinocchio call in the tick.
"""

from __future__ import annotations

import math

import numpy as np

from . import helper, kernel
from .arm import actuate
from .tree import rnea


@helper
def errors(inp: np.ndarray, lam: np.ndarray, e: np.ndarray, de: np.ndarray, out: np.ndarray) -> None:
    """e [C1], e' and κ [C2] (into out[m:2m])."""
    m = lam.shape[0]
    for i in range(m):
        e[i] = inp[2 * m + i] - inp[2 * i]
        de[i] = inp[3 * m + i] - inp[2 * i + 1]
        out[m + i] = de[i] + lam[i] * e[i]


@helper
def saturate(out: np.ndarray, limit: np.ndarray) -> None:
    """safety.saturate on out[0:m], the flag into out[2m]."""
    m = limit.shape[0]
    saturated = False
    for i in range(m):
        u = out[i]
        out[i] = actuate(u, limit[i])
        saturated = saturated or (out[i] != u and math.isfinite(u))
    out[2 * m] = 1.0 if saturated else 0.0


@kernel
def pd_update(inp: np.ndarray, kp: np.ndarray, kd: np.ndarray, lam: np.ndarray, limit: np.ndarray,
              out: np.ndarray) -> None:
    """u = Kp e + Kd e' (PdController)."""
    e, de = np.empty(2), np.empty(2)
    errors(inp, lam, e, de, out)
    for i in range(2):
        out[i] = (kp[i, 0] * e[0] + kp[i, 1] * e[1]) + (kd[i, 0] * de[0] + kd[i, 1] * de[1])
    saturate(out, limit)


@kernel
def ct_update(inp: np.ndarray, a: np.ndarray, lam: np.ndarray, k0: np.ndarray, limit: np.ndarray,
              out: np.ndarray) -> None:
    """[C5] u = M(q) (q_d'' + (Λ+K0) e' + K0 Λ e) + C(q, q') q' with the model's [P2] a1..a4."""
    e, de = np.empty(2), np.empty(2)
    errors(inp, lam, e, de, out)
    v = np.empty(2)
    for i in range(2):
        v[i] = (inp[8 + i] + (lam[i] + k0[i]) * de[i]) + k0[i] * lam[i] * e[i]
    q2, dq1, dq2 = inp[2], inp[1], inp[3]
    c, s = math.cos(q2), math.sin(q2)
    m12 = a[1] + a[2] * c + a[3] * s  # [P3]
    m11 = a[0] + 2.0 * (a[2] * c + a[3] * s)
    h = a[2] * s - a[3] * c  # [P4]
    out[0] = (m11 * v[0] + m12 * v[1]) + (-h * dq2 * dq1 + -h * (dq1 + dq2) * dq2)
    out[1] = (m12 * v[0] + a[1] * v[1]) + (h * dq1 * dq1 + 0.0 * dq2)
    saturate(out, limit)


@kernel
def pd_tree_update(inp: np.ndarray, kp: np.ndarray, kd: np.ndarray, lam: np.ndarray, limit: np.ndarray,
                   model: tuple, scratch: np.ndarray, out: np.ndarray) -> None:
    """u = Kp e + Kd e' + g(q) (PdController on a URDF arm), g by RNEA at rest on the model's
    tree ``model`` = (parent, kind, frames, axes, inertia, gravity, work); ``scratch`` (4, m)."""
    parent, kind, frames, axes, inertia, gravity, work = model
    m = lam.shape[0]
    e, de, q, zero = scratch[0], scratch[1], scratch[2], scratch[3]
    errors(inp, lam, e, de, out)
    for i in range(m):
        q[i], zero[i] = inp[2 * i], 0.0
    rnea(parent, kind, frames, axes, inertia, gravity, q, zero, zero, work, out)  # g(q) into out[0:m]
    for i in range(m):
        acc = 0.0
        for k in range(m):
            acc += kp[i, k] * e[k]
        dacc = 0.0
        for k in range(m):
            dacc += kd[i, k] * de[k]
        out[i] = (acc + dacc) + out[i]
    saturate(out, limit)


@kernel
def ct_tree_update(inp: np.ndarray, lam: np.ndarray, k0: np.ndarray, limit: np.ndarray, model: tuple,
                   scratch: np.ndarray, out: np.ndarray) -> None:
    """[C5] u = M(q) v + C(q, q') q' + g(q), v = q_d'' + (Λ+K0) e' + K0 Λ e, by RNEA on the
    model's tree ``model`` (as pd_tree_update); ``scratch`` (4, m)."""
    parent, kind, frames, axes, inertia, gravity, work = model
    m = lam.shape[0]
    e, de, q, dq = scratch[0], scratch[1], scratch[2], scratch[3]
    errors(inp, lam, e, de, out)
    v = np.empty(m)
    for i in range(m):
        q[i], dq[i] = inp[2 * i], inp[2 * i + 1]
        v[i] = inp[4 * m + i] + (lam[i] + k0[i]) * de[i] + k0[i] * lam[i] * e[i]
    rnea(parent, kind, frames, axes, inertia, gravity, q, dq, v, work, out)
    saturate(out, limit)
