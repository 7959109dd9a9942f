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

from numba import njit

from lg_ros.model.laws import inline_copy, strut_law, strut_law_inline, tire_law, tire_law_inline

NEWTON_MAX_ITER = 40
NEWTON_RTOL = 1e-10        # force residual tolerance, relative to P0*A
NEWTON_STALL_RTOL = 1e-7   # accepted when round-off stops the descent above NEWTON_RTOL

# Rows of a structure's modal array (N_MODE_ROWS, n): the diagonal damping, stiffness and
# gravity of its modes, the modal coupling Bm (stroke and tire-deflection columns as rows),
# the fuselage row of the mode shapes (which is also how a force on the fuselage node, the
# honeycomb lift, enters the modes), the modal coefficients of the rod-1 mean stress, and
# the hub (tire node) row of the mode shapes.
(MODE_DAMPING, MODE_STIFFNESS, MODE_GRAVITY, MODE_STROKE, MODE_DEFLECTION, MODE_FUSELAGE,
 MODE_STRESS_U, MODE_STRESS_A, MODE_HUB) = range(9)
N_MODE_ROWS = 9
# Columns of a stage's coefficients after its n modal inverses: Q = Bm^T S^-1 Bm (2x2,
# row-major), then the fuselage column of the coupling (Q_s2, Q_d2, Q_22) for the lift.
N_STAGE_EXTRA = 7
# Rows of the modal state array (N_STATE_ROWS, n): a step's start, mid point and end.
X_Q, X_QD, X_QDD, X_QM, X_QDM, X_QDDM, X_Q1, X_QD1, X_QDD1 = range(9)
N_STATE_ROWS = 9

# Array arguments cost the compiled calls an atomic reference count each, so the per-step
# functions take the state, the modal data and the coefficients as three 2-D/3-D arrays, and
# the law parameters as a tuple (laws.parameter_tuple), which is passed by value.


@njit(cache=True, error_model='numpy', inline='always')
def modal_row_dot(modal, mode_row, x, row):
    """One physical coordinate of the modal vector x[row]: modal[mode_row] . x[row] (the
    stroke, the tire deflection, the fuselage or the hub, by the modal array's row). Inlined:
    the hub's acceleration takes it on every step, and as a call it cost 5 % of a drop."""
    total = 0.0
    for i in range(x.shape[1]):
        total += modal[mode_row, i] * x[row, i]
    return total


@njit(cache=True, error_model='numpy')
def stage_coefficients(modal, h, out):
    """Fill out (2, n + N_STAGE_EXTRA) with the stage operators of a step h.

    Stage 0, trapezoidal over h/2: out[0, :n] = 1 / (1 + h/4 c_i + h^2/16 k_i), the modal
    inverse of S0 = M + h/4 C + h^2/16 K. Stage 1, BDF over (0, h/2, h) with c3 = 3/h:
    out[1, :n] = 1 / (c3^2 + c3 c_i + k_i). out[stage, n:n + 4] = Q = Bm^T S^-1 Bm,
    row-major; out[stage, n + 4:] the products of the fuselage row with S^-1 Bm and itself.
    """
    n = modal.shape[1]
    h1 = 0.5 * h
    b = 0.25 * h1 * h1
    c = 0.5 * h1
    c3 = 3.0 / h
    for i in range(n):
        damping = modal[MODE_DAMPING, i]
        stiffness = modal[MODE_STIFFNESS, i]
        out[0, i] = 1.0 / (1.0 + c * damping + b * stiffness)
        out[1, i] = 1.0 / (c3 * c3 + c3 * damping + stiffness)
    for stage in range(2):
        q00 = q01 = q11 = 0.0
        for i in range(n):
            w = out[stage, i]
            bs = modal[MODE_STROKE, i]
            bd = modal[MODE_DEFLECTION, i]
            q00 += bs * w * bs
            q01 += bs * w * bd
            q11 += bd * w * bd
        out[stage, n] = q00
        out[stage, n + 1] = q01
        out[stage, n + 2] = q01
        out[stage, n + 3] = q11
        q02 = q12 = q22 = 0.0
        for i in range(n):
            w = out[stage, i]
            bf = modal[MODE_FUSELAGE, i]
            q02 += modal[MODE_STROKE, i] * w * bf
            q12 += modal[MODE_DEFLECTION, i] * w * bf
            q22 += bf * w * bf
        out[stage, n + 4] = q02
        out[stage, n + 5] = q12
        out[stage, n + 6] = q22


@njit(cache=True, error_model='numpy')
def _residual(g0, g1, z_lin, b, c, q, regime, p, general):
    """G(z(g)) - g and the laws' slopes along it, at the forces g = (g0, g1)."""
    zl0, zl1, zdl0, zdl1 = z_lin
    q00, q01, q10, q11 = q
    rs, contact, law, ch = regime
    w0 = q00 * g0 + q01 * g1
    w1 = q10 * g0 + q11 * g1
    if general is None:
        fs, fs_s, fs_sd = strut_law(zl0 - b * w0, zdl0 - c * w0, rs, p, general)
        ft, ft_d, ft_dd = tire_law(zl1 - b * w1, zdl1 - c * w1, contact, law, ch, p, general)
    else:
        fs, fs_s, fs_sd = strut_law_inline(zl0 - b * w0, zdl0 - c * w0, rs, p, general)
        ft, ft_d, ft_dd = tire_law_inline(zl1 - b * w1, zdl1 - c * w1, contact, law, ch, p,
                                          general)
    return g0 - fs, g1 - ft, fs_s * b + fs_sd * c, ft_d * b + ft_dd * c


_residual_inline = inline_copy(_residual)


@njit(cache=True, error_model='numpy')
def _solve(z_lin, b, c, q, g, regime, p, scale, general):
    """Newton for g = G(z(g)), z = z_lin - b Q g, zdot = zdot_lin - c Q g, from g.

    z_lin = (stroke, tire deflection, their rates) of the stage's linear part; q = Q
    row-major; regime = (strut regime, tire contact, tire law, Hertz c), as the laws take
    them. Returns (iterations, Fs, Ft); iterations = -1 when it failed.
    """
    q00, q01, q10, q11 = q
    g0, g1 = g
    tol = NEWTON_RTOL * scale
    if general is None:
        r0, r1, al0, al1 = _residual(g0, g1, z_lin, b, c, q, regime, p, general)
    else:
        r0, r1, al0, al1 = _residual_inline(g0, g1, z_lin, b, c, q, regime, p, general)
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
            if general is None:
                tr0, tr1, tal0, tal1 = _residual(t0, t1, z_lin, b, c, q, regime, p, general)
            else:
                tr0, tr1, tal0, tal1 = _residual_inline(t0, t1, z_lin, b, c, q, regime, p,
                                                        general)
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


@njit(cache=True, error_model='numpy')
def _lift_inputs(z_lin, b, c, coefs, row, stage, z_fuselage, lift0, lift_k):
    """A stage's Newton inputs with the lift L = lift0 + lift_k*u0 on the fuselage node
    eliminated. u0 is affine in (Fs, Ft, L) like z, so L solves in closed form,
    L = lift_c - kappa*(Q_s2*Fs + Q_d2*Ft), and the 2-unknown Newton keeps its shape on the
    Schur complement. z_fuselage is u0 of the stage's linear part. Returns (z_lin, Q,
    lift_c, kappa) as _solve takes them."""
    zl0, zl1, zdl0, zdl1 = z_lin
    n = coefs.shape[2] - N_STAGE_EXTRA
    q02 = coefs[row, stage, n + 4]
    q12 = coefs[row, stage, n + 5]
    den = 1.0 + lift_k * b * coefs[row, stage, n + 6]
    lift_c = (lift0 + lift_k * z_fuselage) / den
    kappa = lift_k * b / den
    return ((zl0 - b * q02 * lift_c, zl1 - b * q12 * lift_c, zdl0 - c * q02 * lift_c,
             zdl1 - c * q12 * lift_c),
            (coefs[row, stage, n] - kappa * q02 * q02,
             coefs[row, stage, n + 1] - kappa * q02 * q12,
             coefs[row, stage, n + 2] - kappa * q12 * q02,
             coefs[row, stage, n + 3] - kappa * q12 * q12), lift_c, kappa)


@njit(cache=True, error_model='numpy')
def _lift(coefs, row, stage, lift_c, kappa, fs, ft):
    """The stage's lift L = lift_c - kappa*(Q_s2*Fs + Q_d2*Ft) at its solved forces."""
    n = coefs.shape[2] - N_STAGE_EXTRA
    return lift_c - kappa * (coefs[row, stage, n + 4] * fs + coefs[row, stage, n + 5] * ft)


# advance's three passes over the modes. They are inlined into it, so they compile under its
# floating-point flags, as one function. The modal force of the corrections is written out
# in each loop: as a helper of its own, inlined, LLVM fuses its multiply-adds otherwise and
# every drop's last bits change.
@njit(cache=True, error_model='numpy', inline='always')
def _trapezoidal_predictor(x, coefs, row, modal, h1, b, c, general):
    """Stage 1's predictors at the mid point, and its linear part of the acceleration, into
    x[X_QM:X_QDDM + 1]; returns the stage's linear (stroke, deflection, their rates) and
    its linear u0 (summed for a general gear's lift only)."""
    zl0 = zl1 = zdl0 = zdl1 = zf = 0.0
    for i in range(x.shape[1]):
        um = x[X_Q, i] + h1 * x[X_QD, i] + b * x[X_QDD, i]
        vm = x[X_QD, i] + c * x[X_QDD, i]
        acc = coefs[row, 0, i] * (modal[MODE_GRAVITY, i] - modal[MODE_DAMPING, i] * vm
                                  - modal[MODE_STIFFNESS, i] * um)
        x[X_QM, i] = um
        x[X_QDM, i] = vm
        x[X_QDDM, i] = acc
        q = um + b * acc
        qd = vm + c * acc
        zl0 += modal[MODE_STROKE, i] * q
        zl1 += modal[MODE_DEFLECTION, i] * q
        zdl0 += modal[MODE_STROKE, i] * qd
        zdl1 += modal[MODE_DEFLECTION, i] * qd
        if general is not None:
            zf += modal[MODE_FUSELAGE, i] * q
    return (zl0, zl1, zdl0, zdl1), zf


@njit(cache=True, error_model='numpy', inline='always')
def _backward_predictor(x, coefs, row, modal, h, b, c, forces, general):
    """Stage 1's correction by its forces (Fs, Ft, lift) into the mid point, then stage 2's
    predictors, BDF over (t, t + h/2, t + h): qd1 = pv + c3 q1, qdd1 = pa + c3 qd1, with
    its linear end into x[X_Q1:X_QDD1 + 1]. Returns what _trapezoidal_predictor does, for
    stage 2."""
    gm0, gm1, lift_force = forces
    c1 = 1.0 / h
    c2 = -4.0 / h
    c3 = 3.0 / h
    zl0 = zl1 = zdl0 = zdl1 = zf = 0.0
    for i in range(x.shape[1]):
        if general is None:
            acc = x[X_QDDM, i] - coefs[row, 0, i] * (modal[MODE_STROKE, i] * gm0
                                                     + modal[MODE_DEFLECTION, i] * gm1)
        else:
            acc = x[X_QDDM, i] - coefs[row, 0, i] * (modal[MODE_STROKE, i] * gm0
                                                     + modal[MODE_DEFLECTION, i] * gm1
                                                     + modal[MODE_FUSELAGE, i] * lift_force)
        qm = x[X_QM, i] + b * acc
        qdm = x[X_QDM, i] + c * acc
        x[X_QDDM, i] = acc
        x[X_QM, i] = qm
        x[X_QDM, i] = qdm
        pv = c1 * x[X_Q, i] + c2 * qm
        pa = c1 * x[X_QD, i] + c2 * qdm
        q = coefs[row, 1, i] * (modal[MODE_GRAVITY, i] - pa - (c3 + modal[MODE_DAMPING, i]) * pv)
        x[X_QD1, i] = pv
        x[X_QDD1, i] = pa
        x[X_Q1, i] = q
        qd = pv + c3 * q
        zl0 += modal[MODE_STROKE, i] * q
        zl1 += modal[MODE_DEFLECTION, i] * q
        zdl0 += modal[MODE_STROKE, i] * qd
        zdl1 += modal[MODE_DEFLECTION, i] * qd
        if general is not None:
            zf += modal[MODE_FUSELAGE, i] * q
    return (zl0, zl1, zdl0, zdl1), zf


@njit(cache=True, error_model='numpy', inline='always')
def _backward_correction(x, coefs, row, modal, c3, forces, general):
    """Stage 2's correction by its forces (Fs, Ft, lift) into the end x[X_Q1:X_QDD1 + 1]."""
    ge0, ge1, lift_force = forces
    for i in range(x.shape[1]):
        if general is None:
            q = x[X_Q1, i] - coefs[row, 1, i] * (modal[MODE_STROKE, i] * ge0
                                                 + modal[MODE_DEFLECTION, i] * ge1)
        else:
            q = x[X_Q1, i] - coefs[row, 1, i] * (modal[MODE_STROKE, i] * ge0
                                                 + modal[MODE_DEFLECTION, i] * ge1
                                                 + modal[MODE_FUSELAGE, i] * lift_force)
        x[X_Q1, i] = q
        x[X_QD1, i] += c3 * q
        x[X_QDD1, i] += c3 * x[X_QD1, i]


@njit(cache=True, error_model='numpy', fastmath={'reassoc', 'contract'})
def advance(x, coefs, row, modal, g, dg_prev, h, regime, p, scale, general, lift):
    """One composite step of length h from the modal state x[X_Q:X_QDD + 1] with forces
    g = (Fs, Ft) (dg_prev: their change over the previous step, to predict the Newton
    start) in the laws' regime = (strut regime, tire contact, tire law, Hertz c); coefs[row]
    are the step's stage_coefficients. With lift = (lifted, lift0, lift_k) lifted, the
    honeycomb lift L = lift0 + lift_k*u0 acts on the fuselage node too (otherwise the lift
    is constant and in the modes' gravity); only a general gear (general given,
    laws.strut_law) can have it, so a paper gear compiles the step without it.

    Writes the mid point x[X_QM:X_QDDM + 1] and the end x[X_Q1:X_QDD1 + 1]. Returns (Newton
    iterations of both stages or -1 if either failed, Fs_m, Ft_m, Fs, Ft).

    Each stage's linear predictor is summed into the stroke and tire deflection Bm^T q and
    their rates (what its 2-unknown Newton solves on) in the loop that forms it, and the
    first stage's correction shares a loop with the second stage's predictor: three passes
    over the modes in all. The lift rides in them too: its elimination needs the linear
    part's u0, summed in the predictor loops, and its force enters the correction loops.
    """
    n = x.shape[1]
    g0, g1 = g
    dg_prev0, dg_prev1 = dg_prev
    lifted, lift0, lift_k = lift
    h1 = 0.5 * h
    b = 0.25 * h1 * h1
    c = 0.5 * h1
    # Stage 1, trapezoidal over h/2: predictors, then the linear part of the acceleration.
    z_lin, zf = _trapezoidal_predictor(x, coefs, row, modal, h1, b, c, general)
    q = (coefs[row, 0, n], coefs[row, 0, n + 1], coefs[row, 0, n + 2], coefs[row, 0, n + 3])
    lift_c = kappa = lift_force = 0.0
    if general is not None:
        if lifted:
            z_lin, q, lift_c, kappa = _lift_inputs(z_lin, b, c, coefs, row, 0, zf, lift0,
                                                   lift_k)
    it1, gm0, gm1 = _solve(z_lin, b, c, q, (g0 + 0.5 * dg_prev0, g1 + 0.5 * dg_prev1), regime,
                           p, scale, general)
    if it1 < 0:
        return -1, g0, g1, g0, g1
    if general is not None:
        if lifted:
            lift_force = _lift(coefs, row, 0, lift_c, kappa, gm0, gm1)
    # Stage 1's correction, then stage 2, BDF over (t, t + h/2, t + h).
    c3 = 3.0 / h
    z_lin, zf = _backward_predictor(x, coefs, row, modal, h, b, c, (gm0, gm1, lift_force),
                                    general)
    q = (coefs[row, 1, n], coefs[row, 1, n + 1], coefs[row, 1, n + 2], coefs[row, 1, n + 3])
    if general is not None:
        if lifted:
            z_lin, q, lift_c, kappa = _lift_inputs(z_lin, 1.0, c3, coefs, row, 1, zf, lift0,
                                                   lift_k)
    it2, ge0, ge1 = _solve(z_lin, 1.0, c3, q, (2.0 * gm0 - g0, 2.0 * gm1 - g1), regime, p,
                           scale, general)
    if it2 < 0:
        return -1, gm0, gm1, g0, g1
    if general is not None:
        if lifted:
            lift_force = _lift(coefs, row, 1, lift_c, kappa, ge0, ge1)
    _backward_correction(x, coefs, row, modal, c3, (ge0, ge1, lift_force), general)
    return it1 + it2, gm0, gm1, ge0, ge1
