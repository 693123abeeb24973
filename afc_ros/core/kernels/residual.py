"""Compiled per-joint adaptive fuzzy update: THEORY [R1]-[R7], as afc_ros.core.residual (the
reference implementation), operation for operation.

The nominal model's terms M0(q) q_r'' + C0(q, q') q_r' + g0(q) of [R2] come from the model's
kinematic tree (core.tree, taken once from Pinocchio's model) by one recursive pass
(tree.rnea_reference), with the Coriolis factorisation Pinocchio's computeCoriolisMatrix gives:
no Pinocchio call in the tick.  Argument layout (built by afc_ros.core.compiled):

* ``inp``: ``[x (2m), q_d (m), q_d' (m), q_d'' (m)]``;
* ``design``: the scalars at the ``R_*`` offsets, then per-joint blocks (m each) at the
  ``B_*`` indices: λ, K, nominal inertia, bound, centre, 1/span, 1/velocity span, effort
  limit, the largest change of the command per tick (0 = none), the model's viscous and
  Coulomb friction (its tanh's smoothing a scalar); then the membership centres
  of the two inputs (N each: the same), then their inverse widths (the layout of afc's
  fuzzy_basis);
* ``state`` (m × (N² + 1)): θ_i then ρ_i per row, updated in place;
* ``out``: u (m; the tick before's command, read first: the rate limit's start), then the
  internals of core.internals.RESIDUAL (5m + 2).
"""

from __future__ import annotations

import math

import numpy as np

from . import helper, kernel
from .afc import fuzzy_basis
from .arm import within
from .tree import rnea_reference

R_DT, R_ETA, R_ETA_RHO, R_BOUNDARY, R_INTERNALS, R_DELAY, R_SMOOTHING = range(7)  # R_DELAY: [R8] τ_d / (c π/2)
N_SCALARS = 7
B_LAM, B_GAIN, B_INERTIA, B_BOUND, B_CENTER, B_INV_SPAN, B_INV_VSPAN, B_LIMIT, B_RATE, B_VISCOUS, B_COULOMB = range(11)
N_BLOCKS = 11


def out_size(m: int) -> int:
    """The whole ``out``: u, κ, u_model, ŵ, u_r, ρ (m each), then ‖θ‖ and saturated."""
    return 6 * m + 2


@helper
def block(design: np.ndarray, which: int, m: int) -> np.ndarray:
    return design[N_SCALARS + which * m:N_SCALARS + (which + 1) * m]


@kernel
def residual_update(inp: np.ndarray, parent: np.ndarray, kind: np.ndarray, frames: np.ndarray, axes: np.ndarray,
                    inertia_tree: np.ndarray, gravity: np.ndarray, work: np.ndarray, design: np.ndarray,
                    state: np.ndarray, out: np.ndarray) -> None:
    """One tick: u from θ, ρ before the tick ([R1]-[R4]), then one forward-Euler step of
    [R5], [R6] unless a joint was clamped, and the projection [R7].  The nominal model's tree:
    ``parent`` … ``gravity`` and its ``work`` (kernels/tree.py)."""
    m = parent.shape[0]
    n_rules = state.shape[1] - 1
    lam, gain, inertia = block(design, B_LAM, m), block(design, B_GAIN, m), block(design, B_INERTIA, m)
    bound, center, inv_span = block(design, B_BOUND, m), block(design, B_CENTER, m), block(design, B_INV_SPAN, m)
    inv_vspan, limit, rate = block(design, B_INV_VSPAN, m), block(design, B_LIMIT, m), block(design, B_RATE, m)
    start = N_SCALARS + N_BLOCKS * m
    n_sets = (design.size - start) // 4
    centers, inv_widths = design[start:start + 2 * n_sets], design[start + 2 * n_sets:]
    sizes = np.empty(2)
    sizes[0] = sizes[1] = n_sets
    kappa, u_model, w_hat = out[m:2 * m], out[2 * m:3 * m], out[3 * m:4 * m]
    u_r, rho_out = out[4 * m:5 * m], out[5 * m:6 * m]
    chi, dq_r, q, dq = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    for i in range(m):
        q[i], dq[i] = inp[2 * i], inp[2 * i + 1]
        e = inp[2 * m + i] - inp[2 * i]  # [C1]
        de = inp[3 * m + i] - inp[2 * i + 1]
        kappa[i] = de + lam[i] * e  # [C2]
        chi[i] = inp[4 * m + i] + lam[i] * de  # [C3]: q_r''
        dq_r[i] = inp[3 * m + i] + lam[i] * e  # [R1]: q_r'
    # [R2] M0 q_r'' + C0(q, q') q_r' + g0
    rnea_reference(parent, kind, frames, axes, inertia_tree, gravity, q, dq, dq_r, chi, work, u_model)
    viscous, coulomb = block(design, B_VISCOUS, m), block(design, B_COULOMB, m)
    for i in range(m):  # and the model's friction at q_r' (the URDF's <dynamics>; zeros without)
        u_model[i] += viscous[i] * dq_r[i] + coulomb[i] * math.tanh(dq_r[i] / design[R_SMOOTHING])
    xi = np.empty((m, n_rules))
    z = np.empty(2)
    boundary = design[R_BOUNDARY]
    squash = np.empty(m)
    saturated = False
    for i in range(m):
        z[0] = (inp[2 * i] - center[i]) * inv_span[i]
        z[1] = inp[2 * i + 1] * inv_vspan[i]
        fuzzy_basis(z, sizes, centers, inv_widths, xi[i])  # [F1] on joint i's two inputs
        s = 0.0
        for l in range(n_rules):
            s += state[i, l] * xi[i, l]
        w_hat[i] = s  # [R3]
        phi_i = max(boundary, state[i, n_rules] * design[R_DELAY] / inertia[i])  # [R8]
        squash[i] = math.tanh(kappa[i] / phi_i)
        rho_out[i] = state[i, n_rules]
        u_r[i] = state[i, n_rules] * squash[i]  # [R4]
        u = u_model[i] + gain[i] * kappa[i] + w_hat[i] + u_r[i]
        out[i] = within(u, out[i], rate[i], limit[i])  # the rate limit from the last command, the effort limit
        saturated = saturated or (out[i] != u and math.isfinite(u))  # NaN is left to the divergence check
    o = 6 * m
    out[o + 1] = 1.0 if saturated else 0.0
    if design[R_INTERNALS] != 0.0:  # analysis only: of the θ that produced u
        s = 0.0
        for i in range(m):
            for l in range(n_rules):
                s += state[i, l] * state[i, l]
        out[o] = math.sqrt(s)
    if saturated:
        return  # no adaptation on a torque the arm did not get
    dt = design[R_DT]
    for i in range(m):
        c = dt * design[R_ETA] * inertia[i] * kappa[i]
        for l in range(n_rules):
            state[i, l] = max(-bound[i], min(bound[i], state[i, l] + c * xi[i, l]))  # [R5], [R7]
        rho = state[i, n_rules] + dt * design[R_ETA_RHO] * inertia[i] * kappa[i] * squash[i]  # [R6]
        state[i, n_rules] = max(0.0, min(bound[i], rho))  # [R7]
