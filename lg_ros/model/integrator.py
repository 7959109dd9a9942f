"""The compiled drop integrator shared by `simulate_drop` and `evaluate_designs`.

Newmark average acceleration (trapezoidal, A-stable, no numerical damping) with a constant
step. M, C, K are design-independent, so S = M + h/2 C + h^2/4 K is inverted once per gear.
The nonlinear forces g = [Fs, Ft] enter through f = -B g, which makes the end-of-step state
affine in g:  z = z_lin - h^2/4 Q g,  zdot = zdot_lin - h/2 Q g,  Q = B^T S^-1 B (2x2).
Newton therefore solves for 2 unknowns per step, whatever the number of DOF.

Non-smooth points (strut regime s = 0 / s = s_max, touchdown, separation, the end of a hybrid
impact episode) are located by linear interpolation inside the step, and the step is split
there: the first part runs with the old law, the law switches, the rest runs with the new
one. The acceleration is made consistent with the new law at the switch, and peaks include
the force right after it.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

# --- per-design parameter vector (built by lg_ros.model.drop.pack_parameters) ---
I_PRELOAD = 0      # P0*A, N
I_V0 = 1           # air volume, m^3
I_A = 2            # pneumatic area, m^2
I_GAMMA = 3
I_OIL = 4          # rho_oil*A^3/(2*(xi*A0)^2), N*s^2/m^2
I_KM = 5
I_KN = 6
I_KSTOP = 7
I_CSTOP = 8
I_SMAX = 9
I_K2 = 10
I_C2 = 11
I_KH = 12          # Hertz stiffness, N/m^e
I_EXP = 13         # Hertz exponent e
I_LN = 14          # 3*(1 - eps^2)/4; Lankarani-Nikravesh c = I_LN/v_imp
I_HYST = 15        # switch hysteresis h, m
I_VIMP_MIN = 16
I_SINK = 17        # v0, m/s
I_BAND = 18        # settle band, -
N_PARAMS = 19

# --- tire_model codes, and the law in use (recorded as tire_mode; 0 = not in contact) ---
TIRE_LINEAR, TIRE_HERTZ, TIRE_HYBRID = 0, 1, 2
LAW_NONE, LAW_LINEAR, LAW_HERTZ = 0, 1, 2

# --- strut regimes ---
STRUT_EXTENSION_STOP, STRUT_FREE, STRUT_BOTTOM_STOP = 0, 1, 2

# --- status codes ---
OK, BOTTOMED, NONFINITE, NEWTON_FAILED, DIVERGED = 0, 1, 2, 3, 4

# --- metrics vector ---
M_F1, M_EFFICIENCY, M_F3, M_SETTLING, M_PEAK_TIRE, M_PEAK_STRUT, M_MAX_STROKE = 0, 1, 2, 3, 4, 5, 6
M_PEAK_ACC, M_FINAL_U0, M_LAW_SWITCHES, M_EVENTS, M_NEWTON_MAX, M_FAIL_TIME = 7, 8, 9, 10, 11, 12
N_METRICS = 13

# --- recorded columns (then u, v, a with n columns each) ---
R_T, R_FS, R_FA, R_FL, R_FF, R_FT, R_S, R_SD, R_D, R_DD, R_MODE, R_LAW = range(12)
N_REC_FIXED = 12

NEWTON_MAX_ITER = 40
NEWTON_RTOL = 1e-10        # residual tolerance, relative to P0*A
NEWTON_STALL_RTOL = 1e-7   # accepted when round-off stops the descent
MAX_SPLITS = 8          # event splits per step; beyond, the event applies at the step end
DIVERGED_DISPLACEMENT = 100.0   # m: a state this far from touchdown is a diverged drop

_EV_NONE, _EV_STRUT, _EV_SEPARATION, _EV_TOUCHDOWN, _EV_EPISODE_END = 0, 1, 2, 3, 4


@njit(cache=True)
def strut_law(s, sd, regime, p):
    """Fs and its partials (s, sd), with the parts Fa, Fl, Ff (MODEL.md §3)."""
    if regime == STRUT_EXTENSION_STOP:
        f = p[I_PRELOAD] + p[I_KSTOP] * s + p[I_CSTOP] * sd
        return f, p[I_KSTOP], p[I_CSTOP], p[I_PRELOAD], 0.0, 0.0
    smax = p[I_SMAX]
    sc = s if s < smax else smax
    gap = p[I_V0] - p[I_A] * sc
    ratio = (p[I_V0] / gap) ** p[I_GAMMA]
    fa = p[I_PRELOAD] * ratio
    dfa = fa * p[I_GAMMA] * p[I_A] / gap if s < smax else 0.0
    asd = abs(sd)
    fl = p[I_OIL] * sd * asd
    ff = p[I_KM] * sd + p[I_KN] * sd * asd
    f = fa + fl + ff
    df_s = dfa
    df_sd = 2.0 * (p[I_OIL] + p[I_KN]) * asd + p[I_KM]
    if regime == STRUT_BOTTOM_STOP:
        f += p[I_KSTOP] * (s - smax) + p[I_CSTOP] * sd
        df_s += p[I_KSTOP]
        df_sd += p[I_CSTOP]
    return f, df_s, df_sd, fa, fl, ff


@njit(cache=True)
def tire_law(d, dd, contact, law, c_hertz, p):
    """Ft >= 0 and its partials (d, dd) for the law in use (MODEL.md §3)."""
    if not contact:
        return 0.0, 0.0, 0.0
    if law == LAW_LINEAR:
        f = p[I_K2] * d + p[I_C2] * dd
        if f <= 0.0:
            return 0.0, 0.0, 0.0
        return f, p[I_K2], p[I_C2]
    if d <= 0.0:
        return 0.0, 0.0, 0.0
    e = p[I_EXP]
    spring = p[I_KH] * d ** e
    damp = 1.0 + c_hertz * dd
    f = spring * damp
    if f <= 0.0:
        return 0.0, 0.0, 0.0
    return f, e * spring / d * damp, spring * c_hertz


@njit(cache=True)
def step_matrices(mass, damping, stiffness, gravity, coupling, h):
    """S^-1 C, S^-1 K, S^-1 F_g, P = S^-1 B and Q = B^T P for a step h."""
    s = mass + 0.5 * h * damping + 0.25 * h * h * stiffness
    s_inv = np.linalg.inv(s)
    p_mat = s_inv @ coupling
    return s_inv @ damping, s_inv @ stiffness, s_inv @ gravity, p_mat, coupling.T @ p_mat


@njit(cache=True)
def _residual(g0, g1, zl0, zl1, zdl0, zdl1, b, c, q, rs, contact, law, ch, p):
    s = zl0 - b * (q[0, 0] * g0 + q[0, 1] * g1)
    d = zl1 - b * (q[1, 0] * g0 + q[1, 1] * g1)
    sd = zdl0 - c * (q[0, 0] * g0 + q[0, 1] * g1)
    dd = zdl1 - c * (q[1, 0] * g0 + q[1, 1] * g1)
    fs, fs_s, fs_sd, _, _, _ = strut_law(s, sd, rs, p)
    ft, ft_d, ft_dd = tire_law(d, dd, contact, law, ch, p)
    return g0 - fs, g1 - ft, fs_s * b + fs_sd * c, ft_d * b + ft_dd * c, fs, ft


@njit(cache=True)
def advance(u, v, a, g_guess0, g_guess1, h, ct, kt, f0, pm, q, coupling, rs, contact, law, ch,
            p, force_scale, u1, v1, a1):
    """One Newmark step of length h into (u1, v1, a1); returns (iterations or -1, Fs, Ft)."""
    n = u.shape[0]
    b = 0.25 * h * h
    c = 0.5 * h
    for i in range(n):
        u1[i] = u[i] + h * v[i] + b * a[i]      # predictors u*, v*
        v1[i] = v[i] + c * a[i]
    zl0 = zl1 = zdl0 = zdl1 = 0.0
    for i in range(n):
        acc = f0[i]
        for j in range(n):
            acc -= ct[i, j] * v1[j] + kt[i, j] * u1[j]
        a1[i] = acc                              # a_lin
        zl0 += coupling[i, 0] * (u1[i] + b * acc)
        zl1 += coupling[i, 1] * (u1[i] + b * acc)
        zdl0 += coupling[i, 0] * (v1[i] + c * acc)
        zdl1 += coupling[i, 1] * (v1[i] + c * acc)
    g0, g1 = g_guess0, g_guess1
    r0, r1, al0, al1, fs, ft = _residual(g0, g1, zl0, zl1, zdl0, zdl1, b, c, q, rs, contact,
                                         law, ch, p)
    tol = NEWTON_RTOL * force_scale
    norm = max(abs(r0), abs(r1))
    iterations = 0
    while norm > tol:
        if iterations >= NEWTON_MAX_ITER:
            return -1, fs, ft
        iterations += 1
        j00 = 1.0 + al0 * q[0, 0]
        j01 = al0 * q[0, 1]
        j10 = al1 * q[1, 0]
        j11 = 1.0 + al1 * q[1, 1]
        det = j00 * j11 - j01 * j10
        dg0 = (j11 * r0 - j01 * r1) / det
        dg1 = (j00 * r1 - j10 * r0) / det
        lam = 1.0
        for _ in range(30):   # backtrack on the residual: the laws have kinks
            t0 = g0 - lam * dg0
            t1 = g1 - lam * dg1
            tr0, tr1, tal0, tal1, tfs, tft = _residual(t0, t1, zl0, zl1, zdl0, zdl1, b, c, q, rs,
                                                       contact, law, ch, p)
            tnorm = max(abs(tr0), abs(tr1))
            if tnorm < norm or tnorm <= tol:
                break
            lam *= 0.5
        if not tnorm < norm and tnorm > tol:
            # No descent left: round-off floor. Accept it if it is still tiny.
            if norm <= NEWTON_STALL_RTOL * force_scale:
                break
            return -1, fs, ft
        g0, g1, r0, r1, al0, al1, fs, ft, norm = t0, t1, tr0, tr1, tal0, tal1, tfs, tft, tnorm
        if not (norm < 1e300):
            return -1, fs, ft
    for i in range(n):
        acc = a1[i] - pm[i, 0] * g0 - pm[i, 1] * g1
        a1[i] = acc
        u1[i] += b * acc
        v1[i] += c * acc
    return iterations, g0, g1


@njit(cache=True)
def _fraction(x0, x1, level):
    """Where in [0, 1] the linear interpolant from x0 to x1 crosses level."""
    if x1 == x0:
        return 1.0
    f = (level - x0) / (x1 - x0)
    return min(max(f, 0.0), 1.0)


@njit(cache=True)
def _z(coupling, x, col):
    acc = 0.0
    for i in range(x.shape[0]):
        acc += coupling[i, col] * x[i]
    return acc


@njit(cache=True)
def _stress1(st_u, st_a, st_misc, u, a, fs, ft):
    acc = st_misc[2] + st_misc[0] * fs + st_misc[1] * ft
    for i in range(u.shape[0]):
        acc += st_u[i] * u[i] + st_a[i] * a[i]
    return acc


@njit(cache=True)
def drop_one(mass, damping, stiffness, gravity, coupling, minv, st_u, st_a, st_misc, u_init, p,
             tire_model, dt, nsteps, stop_on_bottom, rec_every, rec, metrics):
    """Integrate one drop from touchdown to nsteps*dt. Fills metrics; returns a status code.

    rec_every > 0 records every rec_every-th step into rec (N_REC_FIXED + 3n columns).
    """
    n = mass.shape[0]
    ct, kt, f0, pm, q = step_matrices(mass, damping, stiffness, gravity, coupling, dt)
    minv_b = minv @ coupling
    u = u_init.copy()
    v = np.full(n, p[I_SINK])
    a = np.zeros(n)
    u1 = np.empty(n)
    v1 = np.empty(n)
    a1 = np.empty(n)
    u0_hist = np.empty(nsteps + 1)
    for i in range(N_METRICS):
        metrics[i] = np.nan
    force_scale = p[I_PRELOAD] + 1.0
    hyst = p[I_HYST]
    smax = p[I_SMAX]

    # Regimes and hybrid-episode state (MODEL.md §3-§4).
    s = _z(coupling, u, 0)
    sd = _z(coupling, v, 0)
    d = _z(coupling, u, 1)
    dd = _z(coupling, v, 1)
    rs = STRUT_EXTENSION_STOP if s <= 0.0 else (STRUT_FREE if s <= smax else STRUT_BOTTOM_STOP)
    contact = True
    law = LAW_LINEAR if tire_model == TIRE_LINEAR else LAW_HERTZ
    in_episode = tire_model != TIRE_LINEAR
    phase = 0
    d_max = d
    d_min = d
    flew = False
    ch = p[I_LN] / max(p[I_SINK], p[I_VIMP_MIN])
    bottomed = rs == STRUT_BOTTOM_STOP

    fs, _, _, fa, fl, ff = strut_law(s, sd, rs, p)
    ft, _, _ = tire_law(d, dd, contact, law, ch, p)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += minv[i, j] * (gravity[j] - damping[j, :] @ v - stiffness[j, :] @ u
                                 - coupling[j, 0] * fs - coupling[j, 1] * ft)
        a[i] = acc

    # Objective accumulators, all on the integrator's own (sub)steps.
    f1 = 0.0
    work = 0.0
    peak_fs_running = max(fs, 0.0)
    max_stroke = s
    work_at_max = 0.0
    peak_fs_at_max = peak_fs_running
    peak_ft = ft
    peak_fs = fs
    peak_acc = abs(a[0])
    sig1 = _stress1(st_u, st_a, st_misc, u, a, fs, ft)
    peak_sig1 = abs(sig1)
    law_switches = 0
    events = 0
    newton_max = 0
    status = OK
    u0_hist[0] = u[0]
    if rec_every > 0:
        _record(rec, 0, 0.0, fs, fa, fl, ff, ft, s, sd, d, dd, law if contact else LAW_NONE,
                law, u, v, a)
    if bottomed and stop_on_bottom:
        status = BOTTOMED
        nsteps = 0

    base_h = dt
    for k in range(1, nsteps + 1):
        remaining = 1.0
        splits = 0
        while remaining > 1e-12:
            h = remaining * base_h
            if remaining == 1.0:
                sct, skt, sf0, spm, sq = ct, kt, f0, pm, q
            else:
                sct, skt, sf0, spm, sq = step_matrices(mass, damping, stiffness, gravity,
                                                       coupling, h)
            it, g0, g1 = advance(u, v, a, fs, ft, h, sct, skt, sf0, spm, sq, coupling, rs,
                                 contact, law, ch, p, force_scale, u1, v1, a1)
            if it < 0:
                status = NEWTON_FAILED
                break
            s_new = _z(coupling, u1, 0)
            d_new = _z(coupling, u1, 1)

            # The earliest non-smooth point inside this step, if any.
            theta = 2.0
            event = _EV_NONE
            target = rs
            if rs == STRUT_EXTENSION_STOP and s_new > 0.0:
                theta, event, target = _fraction(s, s_new, 0.0), _EV_STRUT, STRUT_FREE
            elif rs == STRUT_FREE and s_new <= 0.0:
                theta, event, target = _fraction(s, s_new, 0.0), _EV_STRUT, STRUT_EXTENSION_STOP
            elif rs == STRUT_FREE and s_new > smax:
                theta, event, target = _fraction(s, s_new, smax), _EV_STRUT, STRUT_BOTTOM_STOP
            elif rs == STRUT_BOTTOM_STOP and s_new <= smax:
                theta, event, target = _fraction(s, s_new, smax), _EV_STRUT, STRUT_FREE
            if contact and d_new <= 0.0:
                th = _fraction(d, d_new, 0.0)
                if th < theta:
                    theta, event = th, _EV_SEPARATION
            elif not contact and d_new > 0.0:
                th = _fraction(d, d_new, 0.0)
                if th < theta:
                    theta, event = th, _EV_TOUCHDOWN
            if (tire_model == TIRE_HYBRID and in_episode and phase == 1
                    and d_new >= d_min + hyst):
                th = _fraction(d, d_new, d_min + hyst)
                if th < theta:
                    theta, event = th, _EV_EPISODE_END

            if event != _EV_NONE and theta < 1.0 - 1e-9 and splits < MAX_SPLITS:
                splits += 1
                if theta * h > 1e-9 * base_h:     # advance to the crossing with the old law
                    h = theta * h
                    sct, skt, sf0, spm, sq = step_matrices(mass, damping, stiffness, gravity,
                                                           coupling, h)
                    it, g0, g1 = advance(u, v, a, fs, ft, h, sct, skt, sf0, spm, sq, coupling,
                                         rs, contact, law, ch, p, force_scale, u1, v1, a1)
                    if it < 0:
                        status = NEWTON_FAILED
                        break
                    remaining -= remaining * theta
                else:
                    h = 0.0
            else:
                remaining = 0.0
            newton_max = max(newton_max, it)

            # Accept the (sub)step h: accumulate objectives on its end points.
            if h > 0.0:
                s_old = s
                fs_old = fs
                a0_old = a[0]
                for i in range(n):
                    u[i] = u1[i]
                    v[i] = v1[i]
                    a[i] = a1[i]
                s = _z(coupling, u, 0)
                sd = _z(coupling, v, 0)
                d = _z(coupling, u, 1)
                dd = _z(coupling, v, 1)
                fs, _, _, fa, fl, ff = strut_law(s, sd, rs, p)
                ft = g1
                fs = g0
                f1 += 0.5 * h * (a0_old * a0_old + a[0] * a[0])
                work += 0.5 * (max(fs_old, 0.0) + max(fs, 0.0)) * (max(s, 0.0) - max(s_old, 0.0))
                # Hybrid-episode bookkeeping that changes no force (MODEL.md §3).
                if in_episode:
                    if phase == 0:
                        if d > d_max:
                            d_max = d
                        elif d <= d_max - hyst:
                            phase = 1
                            d_min = d
                    else:
                        if d < d_min:
                            d_min = d
                        elif d >= d_min + hyst and tire_model == TIRE_HERTZ:
                            in_episode = False
                if d <= -hyst:
                    flew = True
            else:
                s = _z(coupling, u, 0)

            if event != _EV_NONE:
                events += 1
                if event == _EV_STRUT:
                    rs = target
                    if rs == STRUT_BOTTOM_STOP:
                        bottomed = True
                elif event == _EV_SEPARATION:
                    contact = False
                elif event == _EV_TOUCHDOWN:
                    contact = True
                    if tire_model != TIRE_LINEAR and flew:
                        in_episode = True
                        phase = 0
                        d_max = d
                        law = LAW_HERTZ
                        ch = p[I_LN] / max(dd, p[I_VIMP_MIN])
                    flew = False
                elif event == _EV_EPISODE_END:
                    in_episode = False
                    if law != LAW_LINEAR:
                        law = LAW_LINEAR
                        law_switches += 1
                # The new law at the same state: forces jump, the acceleration follows.
                fs_new, _, _, fa, fl, ff = strut_law(s, sd, rs, p)
                ft_new, _, _ = tire_law(d, dd, contact, law, ch, p)
                for i in range(n):
                    a[i] -= minv_b[i, 0] * (fs_new - fs) + minv_b[i, 1] * (ft_new - ft)
                fs = fs_new
                ft = ft_new
                if bottomed and stop_on_bottom:
                    status = BOTTOMED
                    break

            # Peaks (after any switch, so the post-switch force counts).
            if fs > peak_fs_running:
                peak_fs_running = fs
            if s > max_stroke:
                max_stroke = s
                work_at_max = work
                peak_fs_at_max = peak_fs_running
            peak_ft = max(peak_ft, ft)
            peak_fs = max(peak_fs, fs)
            peak_acc = max(peak_acc, abs(a[0]))
            sig1 = _stress1(st_u, st_a, st_misc, u, a, fs, ft)
            peak_sig1 = max(peak_sig1, abs(sig1))
        if status != OK:
            metrics[M_FAIL_TIME] = (k - 1 + (1.0 - remaining)) * dt
            break
        if not (abs(u[0]) < DIVERGED_DISPLACEMENT and abs(fs) < 1e300 and abs(ft) < 1e300
                and abs(a[0]) < 1e300):
            status = NONFINITE if not (np.isfinite(u[0]) and np.isfinite(fs)
                                      and np.isfinite(ft) and np.isfinite(a[0])) else DIVERGED
            metrics[M_FAIL_TIME] = k * dt
            break
        u0_hist[k] = u[0]
        if rec_every > 0 and k % rec_every == 0:
            _record(rec, k // rec_every, k * dt, fs, fa, fl, ff, ft, s, sd, d, dd,
                    law if contact else LAW_NONE, law, u, v, a)

    metrics[M_LAW_SWITCHES] = law_switches
    metrics[M_EVENTS] = events
    metrics[M_NEWTON_MAX] = newton_max
    metrics[M_PEAK_TIRE] = peak_ft
    metrics[M_PEAK_STRUT] = peak_fs
    metrics[M_MAX_STROKE] = max_stroke
    metrics[M_PEAK_ACC] = peak_acc
    metrics[M_F1] = f1
    metrics[M_F3] = peak_sig1
    denominator = peak_fs_at_max * max(max_stroke, 0.0)
    metrics[M_EFFICIENCY] = work_at_max / denominator if denominator > 0.0 else 0.0
    if status == OK and bottomed:
        status = BOTTOMED
    if status != OK:
        return status
    metrics[M_FINAL_U0] = u[0]
    metrics[M_SETTLING] = settling_time(u0_hist, dt, p[I_BAND])
    return status


@njit(cache=True)
def settling_time(u0, dt, band_fraction):
    """First time after which u0 stays within band*|u0(Tf)| of u0(Tf); crossing interpolated."""
    last = u0.shape[0] - 1
    final = u0[last]
    band = band_fraction * abs(final)
    for i in range(last - 1, -1, -1):
        dev = abs(u0[i] - final)
        if dev > band:
            dev_next = abs(u0[i + 1] - final)
            theta = (dev - band) / (dev - dev_next) if dev > dev_next else 1.0
            return (i + theta) * dt
    return 0.0


@njit(cache=True)
def _record(rec, row, t, fs, fa, fl, ff, ft, s, sd, d, dd, mode, law, u, v, a):
    n = u.shape[0]
    rec[row, R_T] = t
    rec[row, R_FS] = fs
    rec[row, R_FA] = fa
    rec[row, R_FL] = fl
    rec[row, R_FF] = ff
    rec[row, R_FT] = ft
    rec[row, R_S] = s
    rec[row, R_SD] = sd
    rec[row, R_D] = d
    rec[row, R_DD] = dd
    rec[row, R_MODE] = mode
    rec[row, R_LAW] = law
    for i in range(n):
        rec[row, N_REC_FIXED + i] = u[i]
        rec[row, N_REC_FIXED + n + i] = v[i]
        rec[row, N_REC_FIXED + 2 * n + i] = a[i]


@njit(cache=True, parallel=True)
def drop_batch(mass, damping, stiffness, gravity, coupling, minv, st_u, st_a, st_misc, u_inits,
               params, tire_model, dt, nsteps, stop_on_bottom, metrics, status):
    """drop_one for every row of params (B, N_PARAMS) and u_inits (B, n), in parallel."""
    no_record = np.empty((0, 0))
    for b in prange(params.shape[0]):
        status[b] = drop_one(mass, damping, stiffness, gravity, coupling, minv, st_u, st_a,
                             st_misc, u_inits[b], params[b], tire_model, dt, nsteps, stop_on_bottom,
                             0, no_record, metrics[b])
