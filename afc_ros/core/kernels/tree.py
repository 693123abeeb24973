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

Every recursion runs on each joint's pose (R, p) in its parent's frame at q_i (joint_pose),
rather than on 6 × 6 transforms: a motion carried into the child's frame, a force back into
the parent's, a body's inertia applied as (m, h = m c, Ī).  Work arrays are the caller's:
nothing allocates.
"""

from __future__ import annotations

import math

import numpy as np

from . import helper, kernel

REVOLUTE, PRISMATIC = 0, 1
WORK = 16  # the last size of the work array: each joint's velocity, acceleration, force (columns 7-9) and
#            reference velocity (10, rnea_reference), its pose R, p (12-15, of crba and the recursions);
#            joint 0's columns 0-2 and 10-11 the temporaries of rnea_reference and crba


@helper
def joint_pose(frame: np.ndarray, axis: np.ndarray, kind: int, qi: float, R: np.ndarray, p: np.ndarray) -> None:
    """The child's pose in the parent's frame at ``qi``: R = R0 R_J(q), p = p0 + R0 p_J(q), with
    R_J by Rodrigues' formula (revolute: I + sin q â + (1 − cos q) â²) or p_J = a q (prismatic)."""
    ax, ay, az = axis[0], axis[1], axis[2]
    if kind == REVOLUTE:
        s, c = math.sin(qi), math.cos(qi)
        t = 1.0 - c
        j00, j01, j02 = c + t * ax * ax, t * ax * ay - s * az, t * ax * az + s * ay
        j10, j11, j12 = t * ax * ay + s * az, c + t * ay * ay, t * ay * az - s * ax
        j20, j21, j22 = t * ax * az - s * ay, t * ay * az + s * ax, c + t * az * az
        d0 = d1 = d2 = 0.0
    else:
        j00, j01, j02, j10, j11, j12, j20, j21, j22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
        d0, d1, d2 = ax * qi, ay * qi, az * qi
    for r in range(3):
        f0, f1, f2 = frame[3 * r], frame[3 * r + 1], frame[3 * r + 2]
        R[r, 0] = f0 * j00 + f1 * j10 + f2 * j20
        R[r, 1] = f0 * j01 + f1 * j11 + f2 * j21
        R[r, 2] = f0 * j02 + f1 * j12 + f2 * j22
        p[r] = frame[9 + r] + f0 * d0 + f1 * d1 + f2 * d2


@helper
def _into_child(R: np.ndarray, p: np.ndarray, motion: np.ndarray, out: np.ndarray) -> None:
    """out = a parent's motion (l; ω) in the child's frame at (R, p): (Rᵀ (l + ω × p); Rᵀ ω)."""
    l0 = motion[0] + motion[4] * p[2] - motion[5] * p[1]
    l1 = motion[1] + motion[5] * p[0] - motion[3] * p[2]
    l2 = motion[2] + motion[3] * p[1] - motion[4] * p[0]
    for r in range(3):
        out[r] = R[0, r] * l0 + R[1, r] * l1 + R[2, r] * l2
        out[3 + r] = R[0, r] * motion[3] + R[1, r] * motion[4] + R[2, r] * motion[5]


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


@helper
def _apply(I6: np.ndarray, motion: np.ndarray, out: np.ndarray) -> None:
    """out = I motion for a body's spatial inertia (m, h = m c, Ī about its origin):
    (m l + ω × h; h × l + Ī ω)."""
    m, h0, h1, h2 = I6[0, 0], I6[5, 1], I6[3, 2], I6[4, 0]
    l0, l1, l2, w0, w1, w2 = motion[0], motion[1], motion[2], motion[3], motion[4], motion[5]
    out[0] = m * l0 + w1 * h2 - w2 * h1
    out[1] = m * l1 + w2 * h0 - w0 * h2
    out[2] = m * l2 + w0 * h1 - w1 * h0
    for r in range(3):
        out[3 + r] = I6[3 + r, 3] * w0 + I6[3 + r, 4] * w1 + I6[3 + r, 5] * w2
    out[3] += h1 * l2 - h2 * l1
    out[4] += h2 * l0 - h0 * l2
    out[5] += h0 * l1 - h1 * l0


@helper
def _backward(parent: np.ndarray, kind: np.ndarray, axes: np.ndarray, work: np.ndarray, tau: np.ndarray) -> None:
    """tau_i = S_iᵀ f_i from the tips to the base, each force (f; n) in ``work``'s column 9
    added to its parent's as (R f; R n + p × R f)."""
    for i in range(parent.shape[0] - 1, -1, -1):
        force = work[i, :, 9]
        o = 3 if kind[i] == REVOLUTE else 0
        tau[i] = axes[i, 0] * force[o] + axes[i, 1] * force[o + 1] + axes[i, 2] * force[o + 2]
        par = parent[i]
        if par >= 0:
            R, p, up = work[i, 0:3, 12:15], work[i, 0:3, 15], work[par, :, 9]
            f0 = R[0, 0] * force[0] + R[0, 1] * force[1] + R[0, 2] * force[2]
            f1 = R[1, 0] * force[0] + R[1, 1] * force[1] + R[1, 2] * force[2]
            f2 = R[2, 0] * force[0] + R[2, 1] * force[1] + R[2, 2] * force[2]
            up[0] += f0
            up[1] += f1
            up[2] += f2
            for r in range(3):
                up[3 + r] += R[r, 0] * force[3] + R[r, 1] * force[4] + R[r, 2] * force[5]
            up[3] += p[1] * f2 - p[2] * f1
            up[4] += p[2] * f0 - p[0] * f2
            up[5] += p[0] * f1 - p[1] * f0


@kernel
def rnea(parent: np.ndarray, kind: np.ndarray, frames: np.ndarray, axes: np.ndarray, inertia: np.ndarray,
         gravity: np.ndarray, q: np.ndarray, v: np.ndarray, a: np.ndarray, work: np.ndarray,
         tau: np.ndarray) -> None:
    """tau = M(q) a + C(q, v) v + g(q), [P1] generalised, by the recursive Newton–Euler
    algorithm (Pinocchio's rnea): v_i = X v_p + S q'_i, a_i = X a_p + S q''_i + v_i × S q'_i,
    f_i = I a_i + v_i ×* I v_i, on each joint's pose (joint_pose into ``work``'s columns
    12-15, as crba leaves them; _newton_euler).  ``work``: (n, 6, WORK) scratch."""
    for i in range(parent.shape[0]):
        joint_pose(frames[i], axes[i], kind[i], q[i], work[i, 0:3, 12:15], work[i, 0:3, 15])
    _newton_euler(parent, kind, axes, inertia, gravity, v, a, work, tau)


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
    I (ν × ω).  With w = v it is rnea.  On the joints' poses as _newton_euler: ``work``'s
    columns 12-15 the poses, 7-10 the velocities, accelerations, forces and reference
    velocities, joint 0's columns 0-2 the temporaries."""
    n = parent.shape[0]
    t1, t2, t3 = work[0, :, 0], work[0, :, 1], work[0, :, 2]
    for i in range(n):
        joint_pose(frames[i], axes[i], kind[i], q[i], work[i, 0:3, 12:15], work[i, 0:3, 15])
        R, p = work[i, 0:3, 12:15], work[i, 0:3, 15]
        vel, acc, force, ref = work[i, :, 7], work[i, :, 8], work[i, :, 9], work[i, :, 10]
        par = parent[i]
        if par >= 0:
            _into_child(R, p, work[par, :, 7], vel)
            _into_child(R, p, work[par, :, 10], ref)
            _into_child(R, p, work[par, :, 8], acc)
        else:  # a root's parent is at rest, accelerating at −gravity
            for r in range(3):
                vel[r] = vel[3 + r] = ref[r] = ref[3 + r] = acc[3 + r] = 0.0
                acc[r] = -(R[0, r] * gravity[0] + R[1, r] * gravity[1] + R[2, r] * gravity[2])
        o = 3 if kind[i] == REVOLUTE else 0
        for r in range(6):
            t1[r] = 0.0
        for r in range(3):  # S q', S w, S a
            t1[o + r] = axes[i, r] * v[i]
            vel[o + r] += t1[o + r]
            ref[o + r] += axes[i, r] * w[i]
            acc[o + r] += axes[i, r] * a[i]
        _motion_cross(ref, t1, t2)  # ω_i × S v_i
        for r in range(6):
            acc[r] += t2[r]
        _apply(inertia[i], acc, force)  # I ω̇
        _apply(inertia[i], ref, t1)  # I ω
        _force_cross(vel, t1, t3)  # ν ×* I ω
        for r in range(6):
            force[r] += 0.5 * t3[r]
        _apply(inertia[i], vel, t2)  # I ν
        _force_cross(ref, t2, t3)  # ω ×* I ν
        for r in range(6):
            force[r] += 0.5 * t3[r]
        _motion_cross(vel, ref, t1)  # ν × ω
        _apply(inertia[i], t1, t2)  # I (ν × ω)
        for r in range(6):
            force[r] += 0.5 * t2[r]
    _backward(parent, kind, axes, work, tau)


@kernel
def crba(parent: np.ndarray, kind: np.ndarray, frames: np.ndarray, axes: np.ndarray, inertia: np.ndarray,
         q: np.ndarray, work: np.ndarray, composite: np.ndarray, mass: np.ndarray) -> None:
    """M(q), [P3] generalised, by the composite-rigid-body algorithm (Pinocchio's crba, both
    triangles filled), on rotations and translations rather than 6 × 6 products: each composite
    inertia as (m, h = m c, Ī about the body's origin), carried into the parent's frame as
    m, R h + m p, R Ī Rᵀ − ((R h)^ p̂ + p̂ (R h)^) − m p̂ p̂; each column's force F = I_i S_i carried
    up as (R f, R n + p × R f).  ``work``: (n, 6, WORK) scratch (each joint's R and p in its
    last columns); ``composite``: (n, 6, 6), row 0 (m, h), rows 3-5 Ī."""
    n = parent.shape[0]
    for i in range(n):
        joint_pose(frames[i], axes[i], kind[i], q[i], work[i, 0:3, 12:15], work[i, 0:3, 15])
        c, I6 = composite[i], inertia[i]
        c[0, 0] = I6[0, 0]  # m
        c[0, 1], c[0, 2], c[0, 3] = I6[5, 1], I6[3, 2], I6[4, 0]  # h from the lower-left ĥ
        for r in range(3):
            for k in range(3):
                c[3 + r, k] = I6[3 + r, 3 + k]  # Ī
    for i in range(n - 1, 0, -1):
        par = parent[i]
        if par < 0:
            continue
        R, p, c, d = work[i, 0:3, 12:15], work[i, 0:3, 15], composite[i], composite[par]
        m = c[0, 0]
        rh0 = R[0, 0] * c[0, 1] + R[0, 1] * c[0, 2] + R[0, 2] * c[0, 3]
        rh1 = R[1, 0] * c[0, 1] + R[1, 1] * c[0, 2] + R[1, 2] * c[0, 3]
        rh2 = R[2, 0] * c[0, 1] + R[2, 1] * c[0, 2] + R[2, 2] * c[0, 3]
        p0, p1, p2 = p[0], p[1], p[2]
        d[0, 0] += m
        d[0, 1] += rh0 + m * p0
        d[0, 2] += rh1 + m * p1
        d[0, 3] += rh2 + m * p2
        dot, pp = rh0 * p0 + rh1 * p1 + rh2 * p2, p0 * p0 + p1 * p1 + p2 * p2
        rh, pv = (rh0, rh1, rh2), (p0, p1, p2)
        for r in range(3):
            for k in range(3):  # (R Ī Rᵀ)[r, k]
                acc = 0.0
                for a in range(3):
                    ra = R[r, a]
                    acc += ra * (c[3 + a, 0] * R[k, 0] + c[3 + a, 1] * R[k, 1] + c[3 + a, 2] * R[k, 2])
                # − ((Rh)^ p̂ + p̂ (Rh)^) − m p̂ p̂, with â b̂ = b aᵀ − (a·b) E
                shift = pv[r] * rh[k] + rh[r] * pv[k] + m * pv[r] * pv[k]
                if r == k:
                    shift -= 2.0 * dot + m * pp
                d[3 + r, k] += acc - shift
    F = work[0, 0:6, 10]
    G = work[0, 0:6, 11]
    for i in range(n):
        c, a0, a1, a2 = composite[i], axes[i, 0], axes[i, 1], axes[i, 2]
        m, h0, h1, h2 = c[0, 0], c[0, 1], c[0, 2], c[0, 3]
        if kind[i] == REVOLUTE:  # F = I (0; a) = (a × h; Ī a)
            F[0], F[1], F[2] = a1 * h2 - a2 * h1, a2 * h0 - a0 * h2, a0 * h1 - a1 * h0
            for r in range(3):
                F[3 + r] = c[3 + r, 0] * a0 + c[3 + r, 1] * a1 + c[3 + r, 2] * a2
            mass[i, i] = a0 * F[3] + a1 * F[4] + a2 * F[5]
        else:  # F = I (a; 0) = (m a; h × a)
            F[0], F[1], F[2] = m * a0, m * a1, m * a2
            F[3], F[4], F[5] = h1 * a2 - h2 * a1, h2 * a0 - h0 * a2, h0 * a1 - h1 * a0
            mass[i, i] = a0 * F[0] + a1 * F[1] + a2 * F[2]
        j = i
        while parent[j] >= 0:
            R, p = work[j, 0:3, 12:15], work[j, 0:3, 15]
            for r in range(3):  # f' = R f, n' = R n + p × f'
                G[r] = R[r, 0] * F[0] + R[r, 1] * F[1] + R[r, 2] * F[2]
                G[3 + r] = R[r, 0] * F[3] + R[r, 1] * F[4] + R[r, 2] * F[5]
            G[3] += p[1] * G[2] - p[2] * G[1]
            G[4] += p[2] * G[0] - p[0] * G[2]
            G[5] += p[0] * G[1] - p[1] * G[0]
            for r in range(6):
                F[r] = G[r]
            j = parent[j]
            o = 3 if kind[j] == REVOLUTE else 0
            mass[i, j] = mass[j, i] = axes[j, 0] * F[o] + axes[j, 1] * F[o + 1] + axes[j, 2] * F[o + 2]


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


@helper
def _newton_euler(parent: np.ndarray, kind: np.ndarray, axes: np.ndarray, inertia: np.ndarray, gravity: np.ndarray,
                  v: np.ndarray, a: np.ndarray, work: np.ndarray, tau: np.ndarray) -> None:
    """tau = M(q) a + C(q, v) v + g(q) (rnea) on the poses (R, p) in ``work``'s columns 12-15,
    rather than on 6 × 6 transforms: a parent's motion (l; ω) reaches the child as
    (Rᵀ (l + ω × p); Rᵀ ω), a child's force (f; n) its parent as (R f; R n + p × R f), and a
    body's inertia acts as I (l; ω) = (m l + ω × h; h × l + Ī ω) with its (m, h = m c, Ī about
    its origin).  The velocities, accelerations and forces take columns 7-9."""
    n = parent.shape[0]
    for i in range(n):
        R, p, vel, acc = work[i, 0:3, 12:15], work[i, 0:3, 15], work[i, :, 7], work[i, :, 8]
        par = parent[i]
        if par >= 0:  # the parent's velocity and acceleration in this frame
            _into_child(R, p, work[par, :, 7], vel)
            _into_child(R, p, work[par, :, 8], acc)
        else:  # a root's parent is at rest, accelerating at −gravity
            for r in range(3):
                vel[r] = vel[3 + r] = acc[3 + r] = 0.0
                acc[r] = -(R[0, r] * gravity[0] + R[1, r] * gravity[1] + R[2, r] * gravity[2])
        a0, a1, a2 = axes[i, 0] * v[i], axes[i, 1] * v[i], axes[i, 2] * v[i]  # S q'
        o = 3 if kind[i] == REVOLUTE else 0  # acc += S q''
        acc[o] += axes[i, 0] * a[i]
        acc[o + 1] += axes[i, 1] * a[i]
        acc[o + 2] += axes[i, 2] * a[i]
        if kind[i] == REVOLUTE:  # acc += vel × (0; a q'), vel += (0; a q')
            acc[0] += vel[1] * a2 - vel[2] * a1
            acc[1] += vel[2] * a0 - vel[0] * a2
            acc[2] += vel[0] * a1 - vel[1] * a0
            acc[3] += vel[4] * a2 - vel[5] * a1
            acc[4] += vel[5] * a0 - vel[3] * a2
            acc[5] += vel[3] * a1 - vel[4] * a0
            vel[3] += a0
            vel[4] += a1
            vel[5] += a2
        else:  # acc += vel × (a q'; 0) = (ω × a q'; 0), vel += (a q'; 0)
            acc[0] += vel[4] * a2 - vel[5] * a1
            acc[1] += vel[5] * a0 - vel[3] * a2
            acc[2] += vel[3] * a1 - vel[4] * a0
            vel[0] += a0
            vel[1] += a1
            vel[2] += a2
        I6, force = inertia[i], work[i, :, 9]
        m, h0, h1, h2 = I6[0, 0], I6[5, 1], I6[3, 2], I6[4, 0]
        w0, w1, w2, l0, l1, l2 = vel[3], vel[4], vel[5], vel[0], vel[1], vel[2]
        # I v = (m l + ω × h; h × l + Ī ω), I a likewise
        p0, p1, p2 = m * l0 + w1 * h2 - w2 * h1, m * l1 + w2 * h0 - w0 * h2, m * l2 + w0 * h1 - w1 * h0
        n0 = h1 * l2 - h2 * l1 + I6[3, 3] * w0 + I6[3, 4] * w1 + I6[3, 5] * w2
        n1 = h2 * l0 - h0 * l2 + I6[4, 3] * w0 + I6[4, 4] * w1 + I6[4, 5] * w2
        n2 = h0 * l1 - h1 * l0 + I6[5, 3] * w0 + I6[5, 4] * w1 + I6[5, 5] * w2
        b0, b1, b2, c0, c1, c2 = acc[3], acc[4], acc[5], acc[0], acc[1], acc[2]
        # f = I a + v ×* (I v), v ×* (P; N) = (ω × P; ω × N + l × P)
        force[0] = m * c0 + b1 * h2 - b2 * h1 + (w1 * p2 - w2 * p1)
        force[1] = m * c1 + b2 * h0 - b0 * h2 + (w2 * p0 - w0 * p2)
        force[2] = m * c2 + b0 * h1 - b1 * h0 + (w0 * p1 - w1 * p0)
        force[3] = (h1 * c2 - h2 * c1 + I6[3, 3] * b0 + I6[3, 4] * b1 + I6[3, 5] * b2
                    + (w1 * n2 - w2 * n1 + l1 * p2 - l2 * p1))
        force[4] = (h2 * c0 - h0 * c2 + I6[4, 3] * b0 + I6[4, 4] * b1 + I6[4, 5] * b2
                    + (w2 * n0 - w0 * n2 + l2 * p0 - l0 * p2))
        force[5] = (h0 * c1 - h1 * c0 + I6[5, 3] * b0 + I6[5, 4] * b1 + I6[5, 5] * b2
                    + (w0 * n1 - w1 * n0 + l0 * p1 - l1 * p0))
    _backward(parent, kind, axes, work, tau)  # tau_i = S_iᵀ f_i, f_i into the parent's frame


@kernel
def forward_dynamics(parent: np.ndarray, kind: np.ndarray, frames: np.ndarray, axes: np.ndarray,
                     inertia: np.ndarray, gravity: np.ndarray, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                     work: np.ndarray, composite: np.ndarray, square: np.ndarray, ddq: np.ndarray) -> bool:
    """q'' = M⁻¹ (tau − C q' − g), [P5] generalised: CRBA, then accelerations (the bias by
    RNEA at q'' = 0 on CRBA's poses, and a Cholesky solve).  ``square``: (3, n, n) scratch (M,
    L, the bias in row 0 of the third).  False if M is not positive definite."""
    crba(parent, kind, frames, axes, inertia, q, work, composite, square[0])
    return accelerations(parent, kind, axes, inertia, gravity, v, tau, work, square, ddq)


@helper
def accelerations(parent: np.ndarray, kind: np.ndarray, axes: np.ndarray, inertia: np.ndarray, gravity: np.ndarray,
                  v: np.ndarray, tau: np.ndarray, work: np.ndarray, square: np.ndarray, ddq: np.ndarray) -> bool:
    """forward_dynamics after its CRBA (M in square[0], the poses in ``work``): a caller that
    has just computed M at this q (the plant's friction step) does not compute it again."""
    n = parent.shape[0]
    mass, factor, bias = square[0], square[1], square[2, 0]
    for i in range(n):
        ddq[i] = 0.0  # q'' = 0 for the bias (then the solve's output)
    _newton_euler(parent, kind, axes, inertia, gravity, v, ddq, work, bias)  # C q' + g on crba's poses
    for i in range(n):
        bias[i] = tau[i] - bias[i]
    return cholesky_solve(mass, bias, factor, ddq)
