"""A drop's outputs between the integrator's step ends (lg_ros.model.integrator).

Steps need not land on the output grid: the fuselage displacement every dt_out (for t_b)
and simulate_drop's recorded rows are cubic Hermite interpolants of the accepted steps,
the acceleration linear between their ends, and a recorded row's forces come from the laws
of the step's regime at the interpolated state.
"""
from __future__ import annotations

from numba import njit

from lg_ros.model.bathe import MODE_DEFLECTION, MODE_STROKE, X_Q, X_Q1
from lg_ros.model.events import HS_C_HERTZ, HS_CONTACT, HS_LAW, HS_STRUT, lift_coefficients
from lg_ros.model.laws import LAW_NONE, strut_law, strut_parts, tire_law

# rows of a pass's fuselage history (2, samples): u0 every dt_out, and the local errors on
# u0 of the steps that led up to each sample (settling.settling_shift)
H_U0, H_ERROR = 0, 1

# recorded columns (then u, v, a with n columns each)
R_T, R_FS, R_FA, R_FL, R_FF, R_FT, R_S, R_SD, R_D, R_DD, R_MODE, R_LAW, R_LIFT = range(13)
N_REC_FIXED = 13


@njit(cache=True, error_model='numpy')
def hermite(x0, xd0, x1, xd1, h, th):
    """Cubic Hermite interpolant of x over a step of length h at fraction th."""
    t2 = th * th
    t3 = t2 * th
    return ((2 * t3 - 3 * t2 + 1) * x0 + (t3 - 2 * t2 + th) * h * xd0 + (-2 * t3 + 3 * t2) * x1
            + (t3 - t2) * h * xd1)


@njit(cache=True, error_model='numpy')
def record_row(rec, row, t, th, h, x, start, end, hs, modal, shapes, p, work, general):
    """One output row at fraction th of the modal step x[start:start + 3] -> x[end:end + 3]
    (displacement, rate, acceleration rows): the state by cubic Hermite interpolation (the
    acceleration linearly), back in nodal coordinates, and the forces from the laws of the
    step's regime at that state."""
    n = x.shape[1]
    for i in range(n):
        work[3 * n + i] = hermite(x[start, i], x[start + 1, i], x[end, i], x[end + 1, i], h, th)
        work[4 * n + i] = hermite(x[start + 1, i], x[start + 2, i], x[end + 1, i],
                                   x[end + 2, i], h, th)
        work[5 * n + i] = x[start + 2, i] + th * (x[end + 2, i] - x[start + 2, i])
    s = sd = d = dd = 0.0
    for i in range(n):
        s += modal[MODE_STROKE, i] * work[3 * n + i]
        d += modal[MODE_DEFLECTION, i] * work[3 * n + i]
        sd += modal[MODE_STROKE, i] * work[4 * n + i]
        dd += modal[MODE_DEFLECTION, i] * work[4 * n + i]
    for block in range(3):
        for i in range(n):
            nodal = 0.0
            for j in range(n):
                nodal += shapes[i, j] * work[(3 + block) * n + j]
            work[block * n + i] = nodal
    rs = int(hs[HS_STRUT])
    contact = hs[HS_CONTACT] > 0.0
    law = int(hs[HS_LAW])
    fa, fl, ff = strut_parts(s, sd, rs, p, general)
    rec[row, R_T] = t
    rec[row, R_FS] = strut_law(s, sd, rs, p, general)[0]
    rec[row, R_FA] = fa
    rec[row, R_FL] = fl
    rec[row, R_FF] = ff
    rec[row, R_FT] = tire_law(d, dd, contact, law, hs[HS_C_HERTZ], p, general)[0]
    rec[row, R_LIFT] = 0.0         # a constant lift: simulate_drop knows it
    if general is not None:
        lifted, lift0, lift_k = lift_coefficients(hs, general[0])
        if lifted:
            rec[row, R_LIFT] = lift0 + lift_k * work[0]
    rec[row, R_S] = s
    rec[row, R_SD] = sd
    rec[row, R_D] = d
    rec[row, R_DD] = dd
    rec[row, R_MODE] = law if contact else LAW_NONE
    rec[row, R_LAW] = law
    for i in range(3 * n):
        rec[row, N_REC_FIXED + i] = work[i]


@njit(cache=True, error_model='numpy')
def sample_fuselage(k_next, n_out, dt_out, t, h, fuselage, u0_hist):
    """The fuselage displacement at the output times k * dt_out inside the accepted step
    (t, t + h], fuselage = (u0, v0, u0, v0) at its start and end; returns the next k."""
    u0, v0, u0_end, v0_end = fuselage
    end = t + h + 1e-9 * dt_out
    while k_next <= n_out and k_next * dt_out <= end:
        th = min(max((k_next * dt_out - t) / h, 0.0), 1.0)
        u0_hist[H_U0, k_next] = hermite(u0, v0, u0_end, v0_end, h, th)
        k_next += 1
    return k_next


@njit(cache=True, error_model='numpy')
def record_samples(k_first, k_next, rec_every, dt_out, t, h, rec, x, hs, modal, shapes, p,
                   work, general):
    """The recorded rows among the output samples k_first <= k < k_next of the step."""
    for k in range(k_first, k_next):
        if k % rec_every == 0:
            th = min(max((k * dt_out - t) / h, 0.0), 1.0)
            record_row(rec, k // rec_every, k * dt_out, th, h, x, X_Q, X_Q1, hs, modal, shapes,
                       p, work, general)
