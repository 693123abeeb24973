"""Small dense linear algebra for the control loop.

The m×m matrices of the control law (m = number of joints) are nested lists of floats:
numpy's LAPACK wrappers cost microseconds of call overhead on 2x2 matrices, more than the
arithmetic.  Only the projection, which works on all L rules at once, uses numpy, with a
closed form for m = 2 (the paper's arm) and LAPACK for any other m.
"""

from __future__ import annotations

import math
from typing import List, Sequence

import numpy as np

Matrix = List[List[float]]


def spd_solve(a: Matrix, b: Sequence[float]) -> List[float]:
    """Solve ``a y = b`` for a symmetric positive definite ``a`` by Cholesky (pure Python).

    2x2 (the paper's arm) by Cramer's rule: a tenth of the generic loop's cost.
    """
    n = len(b)
    if n == 2:
        (a11, a12), (a21, a22) = a
        det = a11 * a22 - a12 * a21
        return [(a22 * b[0] - a12 * b[1]) / det, (a11 * b[1] - a21 * b[0]) / det]
    low = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            s = a[i][j] - sum(low[i][k] * low[j][k] for k in range(j))
            low[i][j] = math.sqrt(s) if i == j else s / low[j][j]
    z = [0.0] * n
    for i in range(n):
        z[i] = (b[i] - sum(low[i][k] * z[k] for k in range(i))) / low[i][i]
    y = [0.0] * n
    for i in reversed(range(n)):
        y[i] = (z[i] - sum(low[k][i] * y[k] for k in range(i + 1, n))) / low[i][i]
    return y


def min_singular_value(g: Matrix) -> float:
    """σ_min(g); for 2x2 as |det| / σ_max (no cancellation for ill-conditioned g), else by SVD."""
    if len(g) == 2:
        (g11, g12), (g21, g22) = g
        fro2 = g11 * g11 + g12 * g12 + g21 * g21 + g22 * g22
        det = g11 * g22 - g12 * g21
        sigma_max = math.sqrt(0.5 * (fro2 + math.sqrt(max(fro2 * fro2 - 4.0 * det * det, 0.0))))
        return abs(det) / sigma_max if sigma_max > 0.0 else 0.0
    return float(np.linalg.svd(np.asarray(g), compute_uv=False).min())


def project_sym_part(theta_g: np.ndarray, m: int, g_min: float) -> int:
    """Projection of THEORY §6 fix 3, in place; returns how many rules were changed.

    ``theta_g`` holds the rule consequents of Ĝ row-major: row ``i*m + j`` is θ_gij over
    the L rules.  For every rule l the m×m matrix Θ_l = S + A is split into symmetric and
    antisymmetric parts and the eigenvalues of S are clipped at ``g_min``.  Since Ĝ(x) is a
    convex combination of the Θ_l, sym(Ĝ(x)) ≥ g_min I for every x afterwards.
    """
    if m == 2:
        return _project_2x2(theta_g, g_min)
    t = theta_g.reshape(m, m, -1).transpose(2, 0, 1)  # (L, m, m) view
    sym = 0.5 * (t + t.transpose(0, 2, 1))
    lam, vec = np.linalg.eigh(sym)
    idx = np.flatnonzero(lam[:, 0] < g_min)
    if idx.size:
        v = vec[idx]
        s_clip = v @ (np.maximum(lam[idx], g_min)[:, :, None] * v.transpose(0, 2, 1))
        t[idx] = s_clip + (t[idx] - sym[idx])
    return int(idx.size)


def _project_2x2(theta_g: np.ndarray, g_min: float) -> int:
    """Closed-form eigenvalue clip of S = [[a, b], [b, c]] for all rules.

    With hs = (a+c)/2, hd = (a−c)/2, r = √(hd² + b²): λ = hs ∓ r, and (S − hs I)/r has the
    same eigenvectors with eigenvalues ∓1, so the clipped matrix is
    ``n_s I + (n_d / r)(S − hs I)`` with n_s, n_d the half sum / half difference of the
    clipped eigenvalues.  Rules already satisfying λ_min ≥ g_min are untouched.
    """
    r11, r12, r21, r22 = theta_g
    b = 0.5 * (r12 + r21)
    hs = 0.5 * (r11 + r22)
    hd = 0.5 * (r11 - r22)
    r = np.hypot(hd, b)
    idx = np.flatnonzero(hs - r < g_min)
    if idx.size == 0:
        return 0
    hs, hd, b, r = hs[idx], hd[idx], b[idx], r[idx]
    lo = np.full_like(hs, g_min)
    hi = np.maximum(hs + r, g_min)
    ns, nd = 0.5 * (lo + hi), 0.5 * (hi - lo)
    k = np.divide(nd, r, out=np.zeros_like(r), where=r > 0.0)
    anti = 0.5 * (r12[idx] - r21[idx])
    r11[idx] = ns + k * hd
    r22[idx] = ns - k * hd
    r12[idx] = k * b + anti
    r21[idx] = k * b - anti
    return int(idx.size)
