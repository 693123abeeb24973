"""Compiled rigid-body dynamics of a URDF arm's kinematic tree: inverse dynamics (RNEA), the
mass matrix (CRBA) and forward dynamics (CRBA + Cholesky), [P1] generalised, as Pinocchio
computes them (afc_ros.core.urdf.UrdfArm, the reference) over the tree afc_ros.core.tree
takes once from Pinocchio's model.

Spatial algebra in Pinocchio's convention: a motion is (linear; angular) at the body frame's
origin in its axes, a force (force; moment) likewise, a spatial inertia the 6 × 6 matrix that
maps one to the other.  Per joint i of the tree (in Pinocchio's order, a parent before its
children): ``parent[i]`` (−1: the base), ``kind[i]`` (REVOLUTE for revolute and continuous
joints, whose state is the angle, [P7]; PRISMATIC), ``frames[i]`` its placement in its
parent's frame (R row-major, then p), ``axes[i]`` its unit axis, ``inertia[i]`` its body's
spatial inertia (fixed links merged in by Pinocchio's parser, a payload added).

``X[i]`` is the motion transform from the parent's frame to joint i's at the joint angle q_i;
the force transform back is its transpose.  Work arrays are the caller's: nothing allocates.
"""

from __future__ import annotations

import math

import numpy as np

from . import helper, kernel

REVOLUTE, PRISMATIC = 0, 1
WORK = 18  # the last size of the work array: X (6 columns), S, v, a, f, two temporaries, a 6 × 6


@helper
def joint_transform(frame: np.ndarray, axis: np.ndarray, kind: int, qi: float, X: np.ndarray) -> None:
    """X (6 × 6): the motion transform parent → child for the joint at ``qi``: with the
    child's pose in the parent's frame R = R0 R_J(q), p = p0 + R0 p_J(q),
    X = [[Rᵀ, −Rᵀ p̂], [0, Rᵀ]].  R_J (Rodrigues' formula, revolute) is built in X's lower
    left block, which ends zero."""
    ax, ay, az = axis[0], axis[1], axis[2]
    J = X[3:6, 0:3]
    if kind == REVOLUTE:  # R_J = I + sin q â + (1 − cos q) â²
        s, c = math.sin(qi), math.cos(qi)
        t = 1.0 - c
        J[0, 0], J[0, 1], J[0, 2] = c + t * ax * ax, t * ax * ay - s * az, t * ax * az + s * ay
        J[1, 0], J[1, 1], J[1, 2] = t * ax * ay + s * az, c + t * ay * ay, t * ay * az - s * ax
        J[2, 0], J[2, 1], J[2, 2] = t * ax * az - s * ay, t * ay * az + s * ax, c + t * az * az
        d0 = d1 = d2 = 0.0
    else:  # R_J = I, p_J = a q
        for r in range(3):
            for k in range(3):
                J[r, k] = 1.0 if r == k else 0.0
        d0, d1, d2 = ax * qi, ay * qi, az * qi
    p0 = frame[9] + frame[0] * d0 + frame[1] * d1 + frame[2] * d2
    p1 = frame[10] + frame[3] * d0 + frame[4] * d1 + frame[5] * d2
    p2 = frame[11] + frame[6] * d0 + frame[7] * d1 + frame[8] * d2
    for r in range(3):
        for k in range(3):  # X[r, k] = R[k, r] = Σ_m R0[k, m] R_J[m, r]
            X[r, k] = frame[3 * k] * J[0, r] + frame[3 * k + 1] * J[1, r] + frame[3 * k + 2] * J[2, r]
    for r in range(3):
        for k in range(3):
            J[r, k] = 0.0
            X[3 + r, 3 + k] = X[r, k]
    for r in range(3):  # row r of −Rᵀ p̂ is −(c × p)ᵀ, c = column r of R (row r of Rᵀ)
        c0, c1, c2 = X[r, 0], X[r, 1], X[r, 2]
        X[r, 3] = -(c1 * p2 - c2 * p1)
        X[r, 4] = -(c2 * p0 - c0 * p2)
        X[r, 5] = -(c0 * p1 - c1 * p0)


@helper
def subspace(kind: int, axis: np.ndarray, S: np.ndarray) -> None:
    """S (6): the joint's motion subspace in its frame, (0; a) revolute, (a; 0) prismatic."""
    for r in range(6):
        S[r] = 0.0
    o = 3 if kind == REVOLUTE else 0
    S[o], S[o + 1], S[o + 2] = axis[0], axis[1], axis[2]


@helper
def transforms(parent: np.ndarray, kind: np.ndarray, frames: np.ndarray, axes: np.ndarray, q: np.ndarray,
               X: np.ndarray, S: np.ndarray) -> None:
    """Every joint's X[i] at q and S[i]."""
    for i in range(parent.shape[0]):
        joint_transform(frames[i], axes[i], kind[i], q[i], X[i])
        subspace(kind[i], axes[i], S[i])


@helper
def _motion_cross(v: np.ndarray, m: np.ndarray, out: np.ndarray) -> None:
    """out = v × m for motions (linear; angular): (ω × m_l + v_l × m_ω, ω × m_ω)."""
    w0, w1, w2, l0, l1, l2 = v[3], v[4], v[5], v[0], v[1], v[2]
    out[0] = w1 * m[2] - w2 * m[1] + l1 * m[5] - l2 * m[4]
    out[1] = w2 * m[0] - w0 * m[2] + l2 * m[3] - l0 * m[5]
    out[2] = w0 * m[1] - w1 * m[0] + l0 * m[4] - l1 * m[3]
    out[3] = w1 * m[5] - w2 * m[4]
    out[4] = w2 * m[3] - w0 * m[5]
    out[5] = w0 * m[4] - w1 * m[3]


@helper
def _force_cross(v: np.ndarray, f: np.ndarray, out: np.ndarray) -> None:
    """out = v ×* f for a motion and a force (force; moment): (ω × f, ω × n + v_l × f)."""
    w0, w1, w2, l0, l1, l2 = v[3], v[4], v[5], v[0], v[1], v[2]
    out[0] = w1 * f[2] - w2 * f[1]
    out[1] = w2 * f[0] - w0 * f[2]
    out[2] = w0 * f[1] - w1 * f[0]
    out[3] = w1 * f[5] - w2 * f[4] + l1 * f[2] - l2 * f[1]
    out[4] = w2 * f[3] - w0 * f[5] + l2 * f[0] - l0 * f[2]
    out[5] = w0 * f[4] - w1 * f[3] + l0 * f[1] - l1 * f[0]


@kernel
def rnea(parent: np.ndarray, kind: np.ndarray, frames: np.ndarray, axes: np.ndarray, inertia: np.ndarray,
         gravity: np.ndarray, q: np.ndarray, v: np.ndarray, a: np.ndarray, work: np.ndarray,
         tau: np.ndarray) -> None:
    """tau = M(q) a + C(q, v) v + g(q), [P1] generalised, by the recursive Newton–Euler
    algorithm (Pinocchio's rnea; the base accelerates at −gravity so that every body feels
    it).  ``work``: (n, 6, WORK) scratch (X, then S, v, a, f, two temporaries and a 6 × 6)."""
    n = parent.shape[0]
    X = work[:, :, :6]
    S, vel, acc, force = work[:, :, 6], work[:, :, 7], work[:, :, 8], work[:, :, 9]
    t1, t2 = work[0, :, 10], work[0, :, 11]
    for i in range(n):
        joint_transform(frames[i], axes[i], kind[i], q[i], X[i])
        subspace(kind[i], axes[i], S[i])
        p = parent[i]
        for r in range(6):
            vp = 0.0
            ap = 0.0
            for k in range(6):
                if p >= 0:
                    vp += X[i, r, k] * vel[p, k]
                    ap += X[i, r, k] * acc[p, k]
                elif k < 3:
                    ap -= X[i, r, k] * gravity[k]
            vel[i, r] = vp + S[i, r] * v[i]
            acc[i, r] = ap + S[i, r] * a[i]
        for r in range(6):
            t1[r] = S[i, r] * v[i]
        _motion_cross(vel[i], t1, t2)
        for r in range(6):
            acc[i, r] += t2[r]
        for r in range(6):  # f = I a + v ×* (I v)
            fa = 0.0
            iv = 0.0
            for k in range(6):
                fa += inertia[i, r, k] * acc[i, k]
                iv += inertia[i, r, k] * vel[i, k]
            force[i, r] = fa
            t1[r] = iv
        _force_cross(vel[i], t1, t2)
        for r in range(6):
            force[i, r] += t2[r]
    for i in range(n - 1, -1, -1):
        acc_tau = 0.0
        for r in range(6):
            acc_tau += S[i, r] * force[i, r]
        tau[i] = acc_tau
        p = parent[i]
        if p >= 0:
            for k in range(6):  # f_p += Xᵀ f_i
                fk = 0.0
                for r in range(6):
                    fk += X[i, r, k] * force[i, r]
                force[p, k] += fk


@kernel
def rnea_reference(parent: np.ndarray, kind: np.ndarray, frames: np.ndarray, axes: np.ndarray,
                   inertia: np.ndarray, gravity: np.ndarray, q: np.ndarray, v: np.ndarray, w: np.ndarray,
                   a: np.ndarray, work: np.ndarray, tau: np.ndarray) -> None:
    """tau = M(q) a + C(q, v) w + g(q) with C the factorisation for which Ṁ − 2C is skew
    ([R2]'s M0 q_r'' + C0 q_r' + g0 with v = q', w = q_r', a = q_r''), by the recursive
    algorithm of Niemeyer and Slotine: each body's reference velocity ω_i = X ω_p + S w_i and
    its rate in the body's frame ω̇_i = X ω̇_p + S a_i + ω_i × S v_i, and the force
    f_i = I ω̇_i + ½ (ν_i ×* I ω_i + ω_i ×* I ν_i + I (ν_i × ω_i)), ν_i the body's velocity:
    the body-level factorisation B(ν) = ½ ((ν×*) I + (Iν)×̄ − I (ν×)) of the ground frame
    (whose İ − 2B is skew), carried into the body's frame, where the frame's own motion adds
    I (ν × ω).  With w = v it is rnea.  ``work``: (n, 6, WORK) scratch; the reference velocities take the
    temporaries' columns of every joint."""
    n = parent.shape[0]
    X = work[:, :, :6]
    S, vel, acc, force, ref = work[:, :, 6], work[:, :, 7], work[:, :, 8], work[:, :, 9], work[:, :, 10]
    t1, t2, t3 = work[0, :, 11], work[0, :, 12], work[0, :, 13]
    for i in range(n):
        joint_transform(frames[i], axes[i], kind[i], q[i], X[i])
        subspace(kind[i], axes[i], S[i])
        p = parent[i]
        for r in range(6):
            vp = 0.0
            wp = 0.0
            ap = 0.0
            for k in range(6):
                if p >= 0:
                    vp += X[i, r, k] * vel[p, k]
                    wp += X[i, r, k] * ref[p, k]
                    ap += X[i, r, k] * acc[p, k]
                elif k < 3:
                    ap -= X[i, r, k] * gravity[k]
            vel[i, r] = vp + S[i, r] * v[i]
            ref[i, r] = wp + S[i, r] * w[i]
            acc[i, r] = ap + S[i, r] * a[i]
        for r in range(6):
            t1[r] = S[i, r] * v[i]
        _motion_cross(ref[i], t1, t2)  # ω_i × S v_i
        for r in range(6):
            acc[i, r] += t2[r]
        for r in range(6):  # t1 = I ω_i, t2 = I ν_i, force = I ω̇_i
            iw = 0.0
            iv = 0.0
            fa = 0.0
            for k in range(6):
                iw += inertia[i, r, k] * ref[i, k]
                iv += inertia[i, r, k] * vel[i, k]
                fa += inertia[i, r, k] * acc[i, k]
            t1[r], t2[r], force[i, r] = iw, iv, fa
        _force_cross(vel[i], t1, t3)  # ν ×* I ω
        for r in range(6):
            force[i, r] += 0.5 * t3[r]
        _force_cross(ref[i], t2, t3)  # ω ×* I ν
        for r in range(6):
            force[i, r] += 0.5 * t3[r]
        _motion_cross(vel[i], ref[i], t1)  # ν × ω, then + ½ I (ν × ω)
        for r in range(6):
            acc_r = 0.0
            for k in range(6):
                acc_r += inertia[i, r, k] * t1[k]
            force[i, r] += 0.5 * acc_r
    for i in range(n - 1, -1, -1):
        acc_tau = 0.0
        for r in range(6):
            acc_tau += S[i, r] * force[i, r]
        tau[i] = acc_tau
        p = parent[i]
        if p >= 0:
            for k in range(6):
                fk = 0.0
                for r in range(6):
                    fk += X[i, r, k] * force[i, r]
                force[p, k] += fk


@kernel
def crba(parent: np.ndarray, kind: np.ndarray, frames: np.ndarray, axes: np.ndarray, inertia: np.ndarray,
         q: np.ndarray, work: np.ndarray, composite: np.ndarray, mass: np.ndarray) -> None:
    """M(q), [P3] generalised, by the composite-rigid-body algorithm (Pinocchio's crba, both
    triangles filled).  ``work``: (n, 6, WORK) scratch; ``composite``: (n, 6, 6)."""
    n = parent.shape[0]
    X = work[:, :, :6]
    S, F, G, Z = work[:, :, 6], work[0, :, 10], work[0, :, 11], work[0, :, 12:18]
    for i in range(n):
        joint_transform(frames[i], axes[i], kind[i], q[i], X[i])
        subspace(kind[i], axes[i], S[i])
        composite[i, :, :] = inertia[i]
    for i in range(n - 1, -1, -1):
        p = parent[i]
        if p >= 0:  # I_p += Xᵀ (I_i X), I_i X first (in Z): 2 × 216 products
            for a in range(6):
                for k in range(6):
                    acc = 0.0
                    for b in range(6):
                        acc += composite[i, a, b] * X[i, b, k]
                    F[k] = acc
                for k in range(6):
                    Z[a, k] = F[k]
            for r in range(6):
                for k in range(6):
                    acc = 0.0
                    for a in range(6):
                        acc += X[i, a, r] * Z[a, k]
                    composite[p, r, k] += acc
    for i in range(n):
        for r in range(6):
            acc = 0.0
            for k in range(6):
                acc += composite[i, r, k] * S[i, k]
            F[r] = acc
        m_ii = 0.0
        for r in range(6):
            m_ii += S[i, r] * F[r]
        mass[i, i] = m_ii
        j = i
        while parent[j] >= 0:
            for k in range(6):  # F in the parent's frame: Xᵀ F
                acc = 0.0
                for r in range(6):
                    acc += X[j, r, k] * F[r]
                G[k] = acc
            F[:] = G
            j = parent[j]
            m_ij = 0.0
            for r in range(6):
                m_ij += S[j, r] * F[r]
            mass[i, j] = mass[j, i] = m_ij


@helper
def cholesky_solve(mass: np.ndarray, rhs: np.ndarray, factor: np.ndarray, out: np.ndarray) -> bool:
    """out = M⁻¹ rhs by Cholesky (M = L Lᵀ, L in ``factor``); False if M is not positive
    definite (out then undefined)."""
    n = mass.shape[0]
    for i in range(n):
        for j in range(i + 1):
            acc = mass[i, j]
            for k in range(j):
                acc -= factor[i, k] * factor[j, k]
            if i == j:
                if not acc > 0.0:
                    return False
                factor[i, i] = math.sqrt(acc)
            else:
                factor[i, j] = acc / factor[j, j]
    for i in range(n):  # L y = rhs
        acc = rhs[i]
        for k in range(i):
            acc -= factor[i, k] * out[k]
        out[i] = acc / factor[i, i]
    for i in range(n - 1, -1, -1):  # Lᵀ x = y
        acc = out[i]
        for k in range(i + 1, n):
            acc -= factor[k, i] * out[k]
        out[i] = acc / factor[i, i]
    return True


@kernel
def forward_dynamics(parent: np.ndarray, kind: np.ndarray, frames: np.ndarray, axes: np.ndarray,
                     inertia: np.ndarray, gravity: np.ndarray, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                     work: np.ndarray, composite: np.ndarray, square: np.ndarray, ddq: np.ndarray) -> bool:
    """q'' = M⁻¹ (tau − C q' − g), [P5] generalised: CRBA, the bias by RNEA at q'' = 0, and a
    Cholesky solve.  ``square``: (3, n, n) scratch (M, L, and the bias in row 0 of the third).
    False if M is not positive definite."""
    n = parent.shape[0]
    mass, factor, bias = square[0], square[1], square[2, 0]
    crba(parent, kind, frames, axes, inertia, q, work, composite, mass)
    zero = square[2, 1]
    for i in range(n):
        zero[i] = 0.0
    rnea(parent, kind, frames, axes, inertia, gravity, q, v, zero, work, bias)
    for i in range(n):
        bias[i] = tau[i] - bias[i]
    return cholesky_solve(mass, bias, factor, ddq)
