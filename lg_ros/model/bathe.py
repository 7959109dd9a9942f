"""Bathe's composite step for  M u'' + C u' + K u = F_g - B g(B^T u, B^T u'), in modes.

A trapezoidal half step, then a 3-point backward difference over the whole step: second
order and L-stable. Why not plain trapezoidal: in the flexible model the strut's oil damper
and the stops' damper act between rod-end nodes of a few kilograms, which makes relaxation
modes of 1e5 1/s; the trapezoidal rule keeps them ringing step to step (the strut force then
alternates by tens of kN), while the backward difference annihilates them like the true
dynamics does.

The step runs in the structure's modal coordinates (lg_ros.model.structure.modal_form): M, C
and K are diagonal there, so a stage's linear solve is one division per mode and a step of
any size costs O(n), the located sub-steps of a switch included. The nonlinear forces
g = [Fs, Ft] enter through f = -Bm g, which makes every stage's end state affine in g:
z = z_lin - b Q g, zdot = zdot_lin - c Q g  (Q = Bm^T S^-1 Bm, 2x2). Newton therefore
solves for 2 unknowns per stage, whatever the number of DOF.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from lg_ros.model.laws import strut_law, tire_law

NEWTON_MAX_ITER = 40
NEWTON_RTOL = 1e-10        # force residual tolerance, relative to P0*A
NEWTON_STALL_RTOL = 1e-7   # accepted when round-off stops the descent above NEWTON_RTOL

# Rows of the modal arrays (3, n) of a structure: its diagonal damping, stiffness, gravity.
MODE_DAMPING, MODE_STIFFNESS, MODE_GRAVITY = 0, 1, 2


@njit(cache=True, error_model='numpy')
def stage_coefficients(modes, coupling, h, out):
    """Fill out (2, n + 4) with the stage operators of a step h.

    Stage 0, trapezoidal over h/2: out[0, :n] = 1 / (1 + h/4 c_i + h^2/16 k_i), the modal
    inverse of S0 = M + h/4 C + h^2/16 K. Stage 1, BDF over (0, h/2, h) with c3 = 3/h:
    out[1, :n] = 1 / (c3^2 + c3 c_i + k_i). out[stage, n:] = Q = Bm^T S^-1 Bm, row-major.
    """
    n = modes.shape[1]
    h1 = 0.5 * h
    b = 0.25 * h1 * h1
    c = 0.5 * h1
    c3 = 3.0 / h
    for i in range(n):
        damping = modes[MODE_DAMPING, i]
        stiffness = modes[MODE_STIFFNESS, i]
        out[0, i] = 1.0 / (1.0 + c * damping + b * stiffness)
        out[1, i] = 1.0 / (c3 * c3 + c3 * damping + stiffness)
    for stage in range(2):
        q00 = q01 = q11 = 0.0
        for i in range(n):
            w = out[stage, i]
            q00 += coupling[i, 0] * w * coupling[i, 0]
            q01 += coupling[i, 0] * w * coupling[i, 1]
            q11 += coupling[i, 1] * w * coupling[i, 1]
        out[stage, n] = q00
        out[stage, n + 1] = q01
        out[stage, n + 2] = q01
        out[stage, n + 3] = q11


@njit(cache=True, error_model='numpy')
def _residual(g0, g1, zl0, zl1, zdl0, zdl1, b, c, q00, q01, q10, q11, rs, contact, law, ch, p):
    w0 = q00 * g0 + q01 * g1
    w1 = q10 * g0 + q11 * g1
    fs, fs_s, fs_sd = strut_law(zl0 - b * w0, zdl0 - c * w0, rs, p)
    ft, ft_d, ft_dd = tire_law(zl1 - b * w1, zdl1 - c * w1, contact, law, ch, p)
    return g0 - fs, g1 - ft, fs_s * b + fs_sd * c, ft_d * b + ft_dd * c


@njit(cache=True, error_model='numpy')
def _solve(zl0, zl1, zdl0, zdl1, b, c, q00, q01, q10, q11, g0, g1, rs, contact, law, ch, p,
           scale):
    """Newton for g = G(z(g)), z = z_lin - b Q g, zdot = zdot_lin - c Q g.

    Returns (iterations, Fs, Ft); iterations = -1 when it failed.
    """
    tol = NEWTON_RTOL * scale
    r0, r1, al0, al1 = _residual(g0, g1, zl0, zl1, zdl0, zdl1, b, c, q00, q01, q10, q11, rs,
                                 contact, law, ch, p)
    norm = max(abs(r0), abs(r1))
    iterations = 0
    while norm > tol:
        if iterations >= NEWTON_MAX_ITER:
            return -1, g0, g1
        iterations += 1
        j00 = 1.0 + al0 * q00
        j01 = al0 * q01
        j10 = al1 * q10
        j11 = 1.0 + al1 * q11
        det = j00 * j11 - j01 * j10
        dg0 = (j11 * r0 - j01 * r1) / det
        dg1 = (j00 * r1 - j10 * r0) / det
        if max(abs(dg0), abs(dg1)) <= tol:   # quadratic convergence: done after this update
            return iterations, g0 - dg0, g1 - dg1
        lam = 1.0
        t0 = g0 - dg0
        t1 = g1 - dg1
        for _ in range(30):   # backtrack on the residual: the laws have kinks
            t0 = g0 - lam * dg0
            t1 = g1 - lam * dg1
            tr0, tr1, tal0, tal1 = _residual(t0, t1, zl0, zl1, zdl0, zdl1, b, c, q00, q01, q10,
                                             q11, rs, contact, law, ch, p)
            tnorm = max(abs(tr0), abs(tr1))
            if tnorm < norm or tnorm <= tol:
                break
            lam *= 0.5
        if not tnorm < norm and tnorm > tol:
            if norm <= NEWTON_STALL_RTOL * scale:   # round-off floor
                return iterations, g0, g1
            return -1, g0, g1
        g0, g1, r0, r1, al0, al1, norm = t0, t1, tr0, tr1, tal0, tal1, tnorm
    return iterations, g0, g1


@njit(cache=True, error_model='numpy', fastmath={'reassoc', 'contract'})
def _coupled(coupling, x0, dx, kx, xd0, dxd, kxd):
    """The strut and tire coordinates B^T x and their rates B^T xd of a stage's linear
    predictor, x = x0 + kx*dx and xd = xd0 + kxd*dxd: what the 2-unknown Newton solves on."""
    zl0 = zl1 = zdl0 = zdl1 = 0.0
    for i in range(x0.shape[0]):
        x = x0[i] + kx * dx[i]
        xd = xd0[i] + kxd * dxd[i]
        zl0 += coupling[i, 0] * x
        zl1 += coupling[i, 1] * x
        zdl0 += coupling[i, 0] * xd
        zdl1 += coupling[i, 1] * xd
    return zl0, zl1, zdl0, zdl1


@njit(cache=True, error_model='numpy', fastmath={'reassoc', 'contract'})
def advance(q, qd, qdd, g0, g1, dg_prev0, dg_prev1, h, coef, modes, coupling, rs, contact,
            law, ch, p, scale, qm, qdm, qddm, q1, qd1, qdd1, gout):
    """One composite step of length h from the modal state (q, qd, qdd) with forces g
    (dg_prev: their change over the previous step, to predict the Newton start); coef are
    the step's stage_coefficients and coupling is Bm.

    Writes the mid point (qm, qdm, qddm), the end (q1, qd1, qdd1) and gout = [Fs_m, Ft_m,
    Fs, Ft]. Returns the Newton iterations of both stages, or -1 if either failed.
    """
    n = q.shape[0]
    h1 = 0.5 * h
    b = 0.25 * h1 * h1
    c = 0.5 * h1
    # Stage 1, trapezoidal over h/2: predictors, then the linear part of the acceleration.
    for i in range(n):
        um = q[i] + h1 * qd[i] + b * qdd[i]
        vm = qd[i] + c * qdd[i]
        qm[i] = um
        qdm[i] = vm
        qddm[i] = coef[0, i] * (modes[MODE_GRAVITY, i] - modes[MODE_DAMPING, i] * vm
                                - modes[MODE_STIFFNESS, i] * um)
    zl0, zl1, zdl0, zdl1 = _coupled(coupling, qm, qddm, b, qdm, qddm, c)
    it1, gm0, gm1 = _solve(zl0, zl1, zdl0, zdl1, b, c, coef[0, n], coef[0, n + 1],
                           coef[0, n + 2], coef[0, n + 3], g0 + 0.5 * dg_prev0,
                           g1 + 0.5 * dg_prev1, rs, contact, law, ch, p, scale)
    if it1 < 0:
        return -1
    for i in range(n):
        acc = qddm[i] - coef[0, i] * (coupling[i, 0] * gm0 + coupling[i, 1] * gm1)
        qddm[i] = acc
        qm[i] += b * acc
        qdm[i] += c * acc
    # Stage 2, BDF over (t, t + h/2, t + h): qd1 = pv + c3 q1, qdd1 = pa + c3 qd1.
    c1 = 1.0 / h
    c2 = -4.0 / h
    c3 = 3.0 / h
    for i in range(n):
        pv = c1 * q[i] + c2 * qm[i]
        pa = c1 * qd[i] + c2 * qdm[i]
        qd1[i] = pv
        qdd1[i] = pa
        q1[i] = coef[1, i] * (modes[MODE_GRAVITY, i] - pa - (c3 + modes[MODE_DAMPING, i]) * pv)
    zl0, zl1, zdl0, zdl1 = _coupled(coupling, q1, q1, 0.0, qd1, q1, c3)
    it2, ge0, ge1 = _solve(zl0, zl1, zdl0, zdl1, 1.0, c3, coef[1, n], coef[1, n + 1],
                           coef[1, n + 2], coef[1, n + 3], 2.0 * gm0 - g0, 2.0 * gm1 - g1,
                           rs, contact, law, ch, p, scale)
    if it2 < 0:
        return -1
    for i in range(n):
        x = q1[i] - coef[1, i] * (coupling[i, 0] * ge0 + coupling[i, 1] * ge1)
        q1[i] = x
        qd1[i] += c3 * x
        qdd1[i] += c3 * qd1[i]
    gout[0] = gm0
    gout[1] = gm1
    gout[2] = ge0
    gout[3] = ge1
    return it1 + it2
