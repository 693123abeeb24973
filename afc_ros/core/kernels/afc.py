"""Compiled adaptive fuzzy update: [F1], [C1]-[C16] and fixes 2, 3 and 6, as in
afc_ros.core.controller (the reference implementation), operation for operation where it
matters: the same Cramer/Cholesky solve, the same closed-form 2x2 projection.

Argument layout (built by afc_ros.core.compiled, the only caller):

* ``inp``: ``[x (2m), q_d (m), q_d' (m), q_d'' (m)]``;
* ``design``: the design parameters, scalars at the ``C_*`` offsets, then per-joint blocks
  λ, k0, ξ̄_f (m each), Ξ̄_g (m², row-major), effort limit (m, 0 = unlimited), the largest
  change of the command per tick (m, 0 = none: interface.torque_rate_limit), then the fuzzy
  partition: the number of sets p_i of each of the 2m inputs, their centres and their inverse
  widths (P = Σ p_i each);
* ``theta`` ((m + m²) × L): the learned θ, updated in place;
* ``work``: ``[δ, out (out_size(m)), ξ (L)]``: δ read and updated in place, out written (its
  u, the tick before's command, read first: the rate limit's start), ξ work space.

Four arrays rather than one per role: each array argument costs numba's dispatcher about
0.07 µs to unbox, a tenth of the whole kernel's work at 81 rules.
"""

from __future__ import annotations

import math

import numpy as np

from . import helper, kernel
from .arm import within

# design scalar offsets
C_EPS0, C_ETA_F, C_ETA_G, C_ETA_DELTA, C_SIGMA0, C_DELTA_MIN, C_DELTA_FLOOR, C_G_MIN = range(8)
C_PROJECTION, C_THETA_F_MAX, C_THETA_G_MAX, C_ROBUST, C_DT, C_INTERNALS = range(8, 14)
C_LOOP_DELAY, C_DELAY_MARGIN = 14, 15  # [C15] τ (core.controller.robust_delay), c
C_HORIZON = 16  # [C16] τ_p (core.controller.prediction_horizon), 0 = none
N_SCALARS = 17
LAYER_SLOPE = 3.0 * math.sqrt(3.0) / 8.0  # [C15], as core.controller.LAYER_SLOPE


def out_size(m: int) -> int:
    """u, κ, u_c, u_0, u_r (m each), then δ, Φ, ‖θ_f‖, ‖θ_g‖, σ_min(Ĝ), saturated."""
    return 5 * m + 6


@helper
def fuzzy_basis(x: np.ndarray, sizes: np.ndarray, centers: np.ndarray, inv_widths: np.ndarray,
                xi: np.ndarray) -> None:
    """[F1]: ξ = ⊗_i μ(x_i)/Σ_j μ_j(x_i), into ``xi`` (input 1 most significant, np.kron order).

    Each input's memberships are taken relative to its largest one (exp(−½(z² − min z²))),
    which cancels in the normalisation and keeps ξ a partition of unity for any finite x.
    """
    size = 1
    xi[0] = 1.0
    start = 0
    mu = np.empty(int(sizes.max()))
    for i in range(sizes.size):
        p = int(sizes[i])
        zmin = np.inf
        for j in range(p):
            z = (x[i] - centers[start + j]) * inv_widths[start + j]
            zmin = min(zmin, z * z)
        total = 0.0
        for j in range(p):
            z = (x[i] - centers[start + j]) * inv_widths[start + j]
            mu[j] = math.exp(-0.5 * (z * z - zmin))
            total += mu[j]
        for j in range(p):
            mu[j] /= total
        for a in range(size - 1, -1, -1):  # in place, from the back: xi[a] is read before it is overwritten
            v = xi[a]
            for j in range(p - 1, -1, -1):
                xi[a * p + j] = v * mu[j]
        size *= p
        start += p


@helper
def spd_solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a y = b for SPD a: Cramer's rule for 2x2, Cholesky otherwise (linalg.spd_solve)."""
    n = b.size
    y = np.empty(n)
    if n == 2:
        det = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
        y[0] = (a[1, 1] * b[0] - a[0, 1] * b[1]) / det
        y[1] = (a[0, 0] * b[1] - a[1, 0] * b[0]) / det
        return y
    low = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1):
            s = a[i, j]
            for k in range(j):
                s -= low[i, k] * low[j, k]
            low[i, j] = math.sqrt(s) if i == j else s / low[j, j]
    z = np.empty(n)
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= low[i, k] * z[k]
        z[i] = s / low[i, i]
    for i in range(n - 1, -1, -1):
        s = z[i]
        for k in range(i + 1, n):
            s -= low[k, i] * y[k]
        y[i] = s / low[i, i]
    return y


@helper
def min_singular_value(g: np.ndarray) -> float:
    """σ_min(Ĝ): |det| / σ_max for 2x2 (linalg.min_singular_value), else √λ_min(ĜᵀĜ)."""
    if g.shape[0] == 2:
        fro2 = g[0, 0] ** 2 + g[0, 1] ** 2 + g[1, 0] ** 2 + g[1, 1] ** 2
        det = g[0, 0] * g[1, 1] - g[0, 1] * g[1, 0]
        sigma_max = math.sqrt(0.5 * (fro2 + math.sqrt(max(fro2 * fro2 - 4.0 * det * det, 0.0))))
        return abs(det) / sigma_max if sigma_max > 0.0 else 0.0
    n = g.shape[0]
    gtg = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            for k in range(n):
                gtg[i, j] += g[k, i] * g[k, j]
    return math.sqrt(max(np.linalg.eigvalsh(gtg)[0], 0.0))


@helper
def bound_norm(theta: np.ndarray, first: int, last: int, limit: float) -> None:
    """fix 6: rows [first, last) of θ scaled back onto the ball of Frobenius radius ``limit``."""
    if limit > 0.0:
        s = 0.0
        for r in range(first, last):
            for l in range(theta.shape[1]):
                s += theta[r, l] * theta[r, l]
        norm = math.sqrt(s)
        if norm > limit:
            scale = limit / norm
            for r in range(first, last):
                for l in range(theta.shape[1]):
                    theta[r, l] *= scale


@helper
def frobenius(theta: np.ndarray, first: int, last: int) -> float:
    s = 0.0
    for r in range(first, last):
        for l in range(theta.shape[1]):
            s += theta[r, l] * theta[r, l]
    return math.sqrt(s)


@helper
def project_2x2(theta: np.ndarray, g_min: float) -> None:
    """fix 3 for m = 2 (linalg._project_2x2): clip the eigenvalues of sym(Θ_l) at g_min."""
    for l in range(theta.shape[1]):
        r11, r12, r21, r22 = theta[2, l], theta[3, l], theta[4, l], theta[5, l]
        b = 0.5 * (r12 + r21)
        hs = 0.5 * (r11 + r22)
        hd = 0.5 * (r11 - r22)
        r = math.sqrt(hd * hd + b * b)  # not hypot: its overflow care cost a fifth of the kernel
        if hs - r < g_min:
            hi = max(hs + r, g_min)
            ns, nd = 0.5 * (g_min + hi), 0.5 * (hi - g_min)
            k = nd / r if r > 0.0 else 0.0
            anti = 0.5 * (r12 - r21)
            theta[2, l] = ns + k * hd
            theta[5, l] = ns - k * hd
            theta[3, l] = k * b + anti
            theta[4, l] = k * b - anti


@helper
def project_general(theta: np.ndarray, m: int, g_min: float) -> None:
    """fix 3 for any m (linalg.project_sym_part): a rule whose sym(Θ_l) − g_min I has a
    Cholesky factor is already inside; the others get their eigenvalues clipped."""
    sym = np.empty((m, m))
    low = np.zeros((m, m))
    for l in range(theta.shape[1]):
        for i in range(m):
            for j in range(m):
                sym[i, j] = 0.5 * (theta[m + i * m + j, l] + theta[m + j * m + i, l])
        inside = True
        for i in range(m):
            for j in range(i + 1):
                s = sym[i, j] - (g_min if i == j else 0.0)
                for k in range(j):
                    s -= low[i, k] * low[j, k]
                if i == j:
                    if not s > 0.0:
                        inside = False
                        break
                    low[i, i] = math.sqrt(s)
                else:
                    low[i, j] = s / low[j, j]
            if not inside:
                break
        if inside:
            continue
        lam, vec = np.linalg.eigh(sym)
        if lam[0] >= g_min:
            continue
        for i in range(m):
            for j in range(m):
                clipped = 0.0
                for k in range(m):
                    clipped += vec[i, k] * max(lam[k], g_min) * vec[j, k]
                theta[m + i * m + j, l] += clipped - sym[i, j]


@kernel
def afc_update(inp: np.ndarray, design: np.ndarray, theta: np.ndarray, work: np.ndarray) -> None:
    """One tick of the adaptive law: u from the θ, δ before the tick ([C1]-[C11]), then one
    forward-Euler step of [C12]-[C14] unless a joint was clamped, the norm bounds (fix 6),
    the δ floor (fix 2) and the projection (fix 3)."""
    m = inp.size // 5
    n_rules = theta.shape[1]
    lam = design[N_SCALARS:N_SCALARS + m]
    k0 = design[N_SCALARS + m:N_SCALARS + 2 * m]
    xi_f_bar = design[N_SCALARS + 2 * m:N_SCALARS + 3 * m]
    xi_g_bar = design[N_SCALARS + 3 * m:N_SCALARS + 3 * m + m * m]
    limit = design[N_SCALARS + 3 * m + m * m:N_SCALARS + 4 * m + m * m]
    rate = design[N_SCALARS + 4 * m + m * m:N_SCALARS + 5 * m + m * m]
    start = N_SCALARS + 5 * m + m * m
    sizes = design[start:start + 2 * m]
    n_sets = (design.size - start - 2 * m) // 2
    centers = design[start + 2 * m:start + 2 * m + n_sets]
    inv_widths = design[start + 2 * m + n_sets:]
    state = work[:1]
    out = work[1:1 + 5 * m + 6]
    xi = work[1 + 5 * m + 6:]
    eps0 = design[C_EPS0]
    kappa = out[m:2 * m]
    u_c = out[2 * m:3 * m]
    u_0 = out[3 * m:4 * m]
    u_r = out[4 * m:5 * m]

    chi = np.empty(m)
    for i in range(m):
        e = inp[2 * m + i] - inp[2 * i]  # [C1]
        de = inp[3 * m + i] - inp[2 * i + 1]
        kappa[i] = de + lam[i] * e  # [C2]
        chi[i] = inp[4 * m + i] + lam[i] * de  # [C3]
    fuzzy_basis(inp, sizes, centers, inv_widths, xi)  # [F1]
    est = np.zeros(m + m * m)  # F̂ = θ_f ξ, Ĝ = θ_g ξ (§3)
    for r in range(m + m * m):
        s = 0.0
        for l in range(n_rules):
            s += theta[r, l] * xi[l]
        est[r] = s
    g_hat = est[m:].reshape(m, m)
    w = np.empty(m)
    for i in range(m):
        w[i] = chi[i] - est[i] + k0[i] * kappa[i]  # [C6]
    ggt = np.empty((m, m))
    for i in range(m):
        for j in range(m):
            s = 0.0
            for k in range(m):
                s += g_hat[i, k] * g_hat[j, k]
            ggt[i, j] = s
    for i in range(m):
        ggt[i, i] += eps0
    y = spd_solve(ggt, w)  # y = (ε0 I + Ĝ Ĝᵀ)⁻¹ w  [C6]
    for j in range(m):
        s = 0.0
        for i in range(m):
            s += g_hat[i, j] * y[i]
        u_c[j] = s  # [C7]
    for i in range(m):
        u_0[i] = eps0 * y[i]  # [C8]
    kappa_hat = kappa.copy()  # [C16] κ̂ = κ + τ_p (χ − F̂ − Ĝ u_k−1), u_k−1 = out[:m] still
    horizon = design[C_HORIZON]
    if horizon > 0.0:
        for i in range(m):
            s = 0.0
            for j in range(m):
                s += g_hat[i, j] * out[j]
            kappa_hat[i] = kappa[i] + horizon * (chi[i] - est[i] - s)
    phi = 0.0
    kk = 0.0
    bb = 0.0
    for i in range(m):
        sg = 0.0
        for j in range(m):
            sg += xi_g_bar[i * m + j] * abs(u_c[j])
        b = xi_f_bar[i] + sg + abs(u_0[i])
        phi += abs(kappa_hat[i]) * b  # [C9]
        kk += kappa_hat[i] * kappa_hat[i]
        bb += b * b
    delta = state[0]
    if design[C_LOOP_DELAY] > 0.0:  # [C15] δ projected onto [δ_τ, ∞) (core.controller.delay_layer)
        gg = 0.0
        for i in range(m * m):
            gg += est[m + i] * est[m + i]
        layer = (LAYER_SLOPE * math.sqrt(bb) * math.sqrt(gg) * design[C_LOOP_DELAY]
                 / (design[C_DELAY_MARGIN] * 0.5 * math.pi)) ** 2 / design[C_SIGMA0]
        delta = max(delta, layer)
    den = design[C_SIGMA0] * kk + delta  # [C10]
    gain = phi / den if (design[C_ROBUST] != 0.0 and phi != 0.0) else 0.0  # [C10]; 0 when Φ = 0
    saturated = False
    for i in range(m):
        u_r[i] = kappa_hat[i] * gain
        u = u_c[i] + u_r[i]  # [C11]
        out[i] = within(u, out[i], rate[i], limit[i])  # the rate limit from the last command, the effort limit
        saturated = saturated or (out[i] != u and math.isfinite(u))  # NaN is left to the divergence check
    o = 5 * m
    out[o], out[o + 1], out[o + 5] = delta, phi, 1.0 if saturated else 0.0
    if design[C_INTERNALS] != 0.0:  # analysis only: of the θ that produced u
        out[o + 2] = frobenius(theta, 0, m)
        out[o + 3] = frobenius(theta, m, m + m * m)
        out[o + 4] = min_singular_value(g_hat.copy())
    if saturated:
        return  # conditional integration: no adaptation on a torque the arm did not get
    dt = design[C_DT]
    step_f, step_g = -dt * design[C_ETA_F], -dt * design[C_ETA_G]
    for i in range(m):
        cf = step_f * kappa[i]  # [C12] θ_fi' = −η_f ξ κ_i
        for l in range(n_rules):
            theta[i, l] += cf * xi[l]
        for j in range(m):
            cg = step_g * kappa[i] * u_c[j]  # [C13] θ_gij' = −η_g ξ κ_i u_cj
            r = m + i * m + j
            for l in range(n_rules):
                theta[r, l] += cg * xi[l]
    bound_norm(theta, 0, m, design[C_THETA_F_MAX])  # fix 6
    bound_norm(theta, m, m + m * m, design[C_THETA_G_MAX])
    if gain != 0.0:
        delta_next = delta - dt * design[C_ETA_DELTA] * gain  # [C14]
        if design[C_DELTA_FLOOR] != 0.0:
            delta_next = max(delta_next, design[C_DELTA_MIN])  # fix 2
        state[0] = delta_next
    if design[C_PROJECTION] != 0.0:  # fix 3
        if m == 2:
            project_2x2(theta, design[C_G_MIN])
        else:
            project_general(theta, m, design[C_G_MIN])
