"""The non-smooth points of a drop (MODEL.md §3, §12): detect, locate and apply them.

A switch is a strut regime change (s = 0, s = s_max, and where the unilateral extension stop
starts or stops pushing, k_stop*s + c_stop*sd = 0), a touchdown or separation of the tire
(d = 0), the end of a hybrid impact episode (d back up by the hysteresis h from its
running minimum), or a change of the honeycomb lift between crushing (it ends where the
fuselage turns upward, v0 = 0), elastic and free (u0 = c and u0 = c + F_crush/k_h). Each is
located inside the step by regula falsi on the step fraction and the step is split there:
the first part runs with the old law, the law switches, the rest runs with the new one.

The regimes, the hybrid episode and the honeycomb's crush live in one float array with
named slots (HS_*).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from lg_ros.model.bathe import (MODE_DEFLECTION, MODE_FUSELAGE, MODE_STROKE, X_Q, X_Q1, X_QD,
                                X_QD1, advance, modal_row_dot, stage_coefficients)
from lg_ros.model.laws import (I_CRUSH_FORCE, I_CRUSH_STIFFNESS, I_CSTOP, I_HONEYCOMB, I_HYST,
                               I_KSTOP, I_LN, I_SMAX, I_VIMP_MIN, LAW_HERTZ, LAW_LINEAR,
                               LAW_TABLE, LIFT_CONSTANT, LIFT_CRUSHING, LIFT_ELASTIC, LIFT_FREE,
                               STRUT_BOTTOM_STOP, STRUT_EXTENSION_STOP, STRUT_FREE,
                               STRUT_STOP_RELEASED, extension_stop_contact, inline_copy,
                               lift_law)

TIRE_LINEAR, TIRE_HERTZ, TIRE_HYBRID, TIRE_TABLE = 0, 1, 2, 3      # tire_model codes

# Slots of the hybrid state array.
HS_STRUT = 0        # strut regime (laws.STRUT_*)
HS_CONTACT = 1      # 1.0 while the tire touches the ground
HS_LAW = 2          # tire law in use (laws.LAW_LINEAR or LAW_HERTZ)
HS_C_HERTZ = 3      # Lankarani-Nikravesh c = 3(1 - eps^2)/(4 v_imp) of the current episode
HS_IN_EPISODE = 4   # 1.0 during an impact episode
HS_PHASE = 5        # 0.0: looking for the first maximum of d; 1.0: for the following minimum
HS_RUN_MAX = 6      # running maximum of d since the episode began
HS_RUN_MIN = 7      # running minimum of d since the first maximum counted
HS_FLEW = 8         # 1.0 once d <= -h since the last contact (a real flight)
HS_LIFT = 9         # lift regime (laws.LIFT_*)
HS_CRUSH = 10       # the honeycomb's offset c (MODEL.md §12): L = k_h*(u0 - c) when elastic
N_HS = 11

EV_NONE, EV_STRUT, EV_SEPARATION, EV_TOUCHDOWN, EV_EPISODE_END, EV_LIFT = 0, 1, 2, 3, 4, 5
# the switching function's quantity: s, d, the extension stop's contact, u0 and v0
COL_STROKE, COL_DEFLECTION, COL_STOP_CONTACT, COL_FUSELAGE, COL_FUSELAGE_RATE = 0, 1, 2, 3, 4

LOCATE_MAX_ITER = 40       # regula falsi iterations to locate a switch
LOCATE_TOL = 1e-12         # m: located when |s - level| or |d - level| is below this
LOCATE_RATE_SCALE = 1e3    # 1/s: a rate (v0 = 0 ending the crush) to LOCATE_TOL times this


@njit(cache=True, error_model='numpy')
def z_of(modal, x, row, col):
    """The stroke (COL_STROKE), the tire deflection (COL_DEFLECTION) or the fuselage
    displacement (COL_FUSELAGE) of the modal vector x[row]."""
    coupling_row = MODE_STROKE if col == COL_STROKE else (
        MODE_DEFLECTION if col == COL_DEFLECTION else MODE_FUSELAGE)
    return modal_row_dot(modal, coupling_row, x, row)


@njit(cache=True, error_model='numpy')
def stop_branch(s, sd, p):
    """The extension-stop regime at (s, sd): pushing, or released (MODEL.md §3)."""
    return STRUT_EXTENSION_STOP if extension_stop_contact(s, sd, p) < 0.0 else STRUT_STOP_RELEASED


@njit(cache=True, error_model='numpy')
def strut_regime(s, sd, p):
    if s <= 0.0:
        return stop_branch(s, sd, p)
    return STRUT_FREE if s <= p[I_SMAX] else STRUT_BOTTOM_STOP


@njit(cache=True, error_model='numpy')
def initial_state(hs, d, u0, tire_model, p, sink, general):
    """The regime at touchdown: tire in contact, the first impact episode begins (hertz,
    hybrid), and a honeycomb lift is crushing (MODEL.md §12: c(0) = u0(0) - F_crush/k_h)."""
    impact = tire_model == TIRE_HERTZ or tire_model == TIRE_HYBRID
    hs[HS_CONTACT] = 1.0
    hs[HS_LAW] = LAW_HERTZ if impact else (LAW_TABLE if tire_model == TIRE_TABLE else LAW_LINEAR)
    hs[HS_C_HERTZ] = p[I_LN] / max(sink, p[I_VIMP_MIN])
    hs[HS_IN_EPISODE] = 1.0 if impact else 0.0
    hs[HS_PHASE] = 0.0
    hs[HS_RUN_MAX] = d
    hs[HS_RUN_MIN] = d
    hs[HS_FLEW] = 0.0
    hs[HS_LIFT] = LIFT_CONSTANT
    hs[HS_CRUSH] = 0.0
    if general is not None:
        gp = general[0]
        if gp[I_HONEYCOMB] > 0.0:
            hs[HS_LIFT] = LIFT_CRUSHING
            hs[HS_CRUSH] = u0 - crush_travel(gp)


@njit(cache=True, error_model='numpy')
def crush_travel(gp):
    """F_crush/k_h: the honeycomb's elastic travel, m (gp: laws.general_tuple's first)."""
    return gp[I_CRUSH_FORCE] / gp[I_CRUSH_STIFFNESS]


@njit(cache=True, error_model='numpy')
def lift_coefficients(hs, gp):
    """(lifted, lift0, lift_k) of the step: whether the lift acts outside the modes'
    gravity, and L = lift0 + lift_k*u0 in its regime."""
    regime = int(hs[HS_LIFT])
    lift0, lift_k = lift_law(regime, hs[HS_CRUSH], 0.0, gp)
    return regime != LIFT_CONSTANT, lift0, lift_k


@njit(cache=True, error_model='numpy')
def advance_in_regime(x, coefs, row, modal, fs, ft, dfs, dft, h, hs, p, scale, general):
    """bathe.advance in the regimes of hs (the honeycomb's too)."""
    lift = (False, 0.0, 0.0)
    if general is not None:
        lift = lift_coefficients(hs, general[0])
    regime = (int(hs[HS_STRUT]), hs[HS_CONTACT] > 0.0, int(hs[HS_LAW]), hs[HS_C_HERTZ])
    return advance(x, coefs, row, modal, (fs, ft), (dfs, dft), h, regime, p, scale, general,
                   lift)


advance_in_regime_inline = inline_copy(advance_in_regime)


@njit(cache=True, error_model='numpy')
def track_crush(hs, u0, gp):
    """While the honeycomb crushes, its offset follows the fuselage: c = u0 - F_crush/k_h."""
    if hs[HS_LIFT] == LIFT_CRUSHING:
        hs[HS_CRUSH] = max(hs[HS_CRUSH], u0 - crush_travel(gp))


@njit(cache=True, error_model='numpy')
def _event_value(modal, x, row, vrow, col, p):
    if col == COL_STOP_CONTACT:
        return extension_stop_contact(z_of(modal, x, row, 0), z_of(modal, x, vrow, 0), p)
    if col == COL_FUSELAGE_RATE:
        return z_of(modal, x, vrow, COL_FUSELAGE)
    return z_of(modal, x, row, col)


@njit(cache=True, error_model='numpy')
def _crossing(x0, xd0, x1, xd1, h, level):
    """Where in [0, 1] the cubic Hermite interpolant of x over a step crosses level.

    The first guess for the regula falsi that locates a switch; Newton on the cubic from the
    linear crossing, kept inside [0, 1].
    """
    f0 = x0 - level
    f1 = x1 - level
    th = min(max(f0 / (f0 - f1), 0.0), 1.0) if f1 != f0 else 1.0
    m0 = h * xd0
    m1 = h * xd1
    for _ in range(4):
        t2 = th * th
        t3 = t2 * th
        f = ((2 * t3 - 3 * t2 + 1) * f0 + (t3 - 2 * t2 + th) * m0 + (-2 * t3 + 3 * t2) * f1
             + (t3 - t2) * m1)
        df = ((6 * t2 - 6 * th) * f0 + (3 * t2 - 4 * th + 1) * m0 + (-6 * t2 + 6 * th) * f1
              + (3 * t2 - 2 * th) * m1)
        if df == 0.0:
            break
        th = min(max(th - f / df, 0.0), 1.0)
    return th


@njit(cache=True, error_model='numpy')
def detect_event(hs, tire_model, p, s, sd, d, dd, s1, sd1, d1, dd1, h, fuselage, general):
    """The earliest switch in a step from (s, sd, d, dd) to (s1, sd1, d1, dd1); fuselage
    holds (u0, v0, a0) at the step's start and end, for the honeycomb lift (general as
    laws.strut_law's: None for a paper gear).

    Returns (theta, event, target regime, col, level): the step fraction of the first
    guess, what happens, and the switching function col - level whose zero it is.
    """
    theta = 2.0
    event = EV_NONE
    rs = int(hs[HS_STRUT])
    target = rs
    col = COL_STROKE
    level = 0.0
    smax = p[I_SMAX]
    if rs == STRUT_EXTENSION_STOP or rs == STRUT_STOP_RELEASED:
        if s1 > 0.0:
            theta, event, target = _crossing(s, sd, s1, sd1, h, 0.0), EV_STRUT, STRUT_FREE
        c0 = extension_stop_contact(s, sd, p)
        c1 = extension_stop_contact(s1, sd1, p)
        # Without a stop damper the contact force is k_stop*s: it ends with s = 0.
        if (c1 > 0.0 and rs == STRUT_EXTENSION_STOP and p[I_CSTOP] > 0.0) or \
                (c1 < 0.0 and rs == STRUT_STOP_RELEASED):
            th = min(max(c0 / (c0 - c1), 0.0), 1.0) if c0 != c1 else 1.0
            if th < theta:
                theta, event, col = th, EV_STRUT, COL_STOP_CONTACT
                target = STRUT_STOP_RELEASED if rs == STRUT_EXTENSION_STOP \
                    else STRUT_EXTENSION_STOP
    elif rs == STRUT_FREE and s1 <= 0.0:
        theta, event, target = _crossing(s, sd, s1, sd1, h, 0.0), EV_STRUT, STRUT_EXTENSION_STOP
    elif rs == STRUT_FREE and s1 > smax:
        theta, event, target = _crossing(s, sd, s1, sd1, h, smax), EV_STRUT, STRUT_BOTTOM_STOP
        level = smax
    elif rs == STRUT_BOTTOM_STOP and s1 <= smax:
        theta, event, target = _crossing(s, sd, s1, sd1, h, smax), EV_STRUT, STRUT_FREE
        level = smax
    contact = hs[HS_CONTACT] > 0.0
    if contact and d1 <= 0.0:
        th = _crossing(d, dd, d1, dd1, h, 0.0)
        if th < theta:
            theta, event, col, level = th, EV_SEPARATION, COL_DEFLECTION, 0.0
    elif not contact and d1 > 0.0:
        th = _crossing(d, dd, d1, dd1, h, 0.0)
        if th < theta:
            theta, event, col, level = th, EV_TOUCHDOWN, COL_DEFLECTION, 0.0
    rise = hs[HS_RUN_MIN] + p[I_HYST]
    if (tire_model == TIRE_HYBRID and hs[HS_IN_EPISODE] > 0.0 and hs[HS_PHASE] == 1.0
            and d1 >= rise):
        th = _crossing(d, dd, d1, dd1, h, rise)
        if th < theta:
            theta, event, col, level = th, EV_EPISODE_END, COL_DEFLECTION, rise
    if general is not None:      # only a general gear (MODEL.md §12) has a honeycomb lift
        if hs[HS_LIFT] != LIFT_CONSTANT:
            th, lift_target, lift_col, lift_level = _lift_event(hs, general[0], h, fuselage)
            if th < theta:
                theta, event, target, col, level = th, EV_LIFT, lift_target, lift_col, lift_level
    return theta, event, target, col, level


@njit(cache=True, error_model='numpy')
def _lift_event(hs, gp, h, fuselage):
    """The honeycomb's next regime change in the step, as detect_event's (theta, target,
    col, level); theta = 2 if none. Crushing ends where the fuselage turns upward; the
    elastic range runs from u0 = c (free below) to u0 = c + F_crush/k_h (crushing above)."""
    u0, v0, a0, u01, v01, a01 = fuselage
    regime = int(hs[HS_LIFT])
    crush = hs[HS_CRUSH]
    if regime == LIFT_CRUSHING and v01 < 0.0:
        return _crossing(v0, a0, v01, a01, h, 0.0), LIFT_ELASTIC, COL_FUSELAGE_RATE, 0.0
    if regime == LIFT_ELASTIC and u01 < crush:
        return _crossing(u0, v0, u01, v01, h, crush), LIFT_FREE, COL_FUSELAGE, crush
    top = crush + crush_travel(gp)
    if regime == LIFT_ELASTIC and u01 > top:
        return _crossing(u0, v0, u01, v01, h, top), LIFT_CRUSHING, COL_FUSELAGE, top
    if regime == LIFT_FREE and u01 > crush:
        return _crossing(u0, v0, u01, v01, h, crush), LIFT_ELASTIC, COL_FUSELAGE, crush
    return 2.0, regime, COL_FUSELAGE, 0.0


detect_event_inline = inline_copy(detect_event)


@njit(cache=True, error_model='numpy')
def locate_switch(x, coefs, row, modal, theta, full_h, col, level, fs, ft, fs_rate, ft_rate,
                  hs, p, scale, general):
    """Advance with the old law to the zero of the switching function inside the step.

    Regula falsi (Illinois) on the step fraction, from the first guess theta, since the
    force after a switch depends on where it happens. The sub-steps' stage coefficients go
    to coefs[row]. On entry x[X_Q1], x[X_QD1] hold the end of the full step. Leaves the
    located sub-step in x and returns (Newton iterations of its last trial or -1, its
    length, trials, Fs_m, Ft_m, Fs, Ft).
    """
    th_lo, th_hi = 0.0, 1.0
    f_lo = _event_value(modal, x, X_Q, X_QD, col, p) - level
    f_hi = _event_value(modal, x, X_Q1, X_QD1, col, p) - level
    tol = LOCATE_TOL * (p[I_KSTOP] if col == COL_STOP_CONTACT else
                        LOCATE_RATE_SCALE if col == COL_FUSELAGE_RATE else 1.0)
    side = 0
    it = 0
    h = theta * full_h
    trials = 0
    forces = (fs, ft, fs, ft)
    for _ in range(LOCATE_MAX_ITER):
        h = theta * full_h
        stage_coefficients(modal, h, coefs[row])
        it, gm0, gm1, ge0, ge1 = advance_in_regime(x, coefs, row, modal, fs, ft, fs_rate * h,
                                                   ft_rate * h, h, hs, p, scale, general)
        forces = (gm0, gm1, ge0, ge1)
        trials += 1
        if it < 0:
            break
        f_mid = _event_value(modal, x, X_Q1, X_QD1, col, p) - level
        if abs(f_mid) <= tol or th_hi - th_lo <= 1e-13:
            break
        if (f_mid > 0.0) == (f_hi > 0.0):
            th_hi, f_hi = theta, f_mid
            if side == 1:
                f_lo *= 0.5
            side = 1
        else:
            th_lo, f_lo = theta, f_mid
            if side == -1:
                f_hi *= 0.5
            side = -1
        theta = th_lo - f_lo * (th_hi - th_lo) / (f_hi - f_lo)
    return it, h, trials, forces[0], forces[1], forces[2], forces[3]


@njit(cache=True, error_model='numpy')
def apply_switch(hs, event, target, col, tire_model, p, s, sd, d, dd):
    """The regime after a located switch at (s, sd, d, dd). Returns 1 if the tire law
    changed from the impact law to the linear one (a hybrid law switch), else 0."""
    if event == EV_STRUT:
        rs = target
        if rs == STRUT_EXTENSION_STOP and col == COL_STROKE:   # from free: which branch
            rs = stop_branch(s, sd, p)
        hs[HS_STRUT] = rs
    elif event == EV_SEPARATION:
        hs[HS_CONTACT] = 0.0
    elif event == EV_TOUCHDOWN:
        hs[HS_CONTACT] = 1.0
        impact = tire_model == TIRE_HERTZ or tire_model == TIRE_HYBRID
        if impact and hs[HS_FLEW] > 0.0:   # it flew: a new episode
            hs[HS_IN_EPISODE] = 1.0
            hs[HS_PHASE] = 0.0
            hs[HS_RUN_MAX] = d
            hs[HS_LAW] = LAW_HERTZ
            hs[HS_C_HERTZ] = p[I_LN] / max(dd, p[I_VIMP_MIN])
        hs[HS_FLEW] = 0.0
    elif event == EV_EPISODE_END:
        hs[HS_IN_EPISODE] = 0.0
        if hs[HS_LAW] != LAW_LINEAR:
            hs[HS_LAW] = LAW_LINEAR
            return 1
    elif event == EV_LIFT:
        hs[HS_LIFT] = target
    return 0


@njit(cache=True, error_model='numpy', inline='always')
def _step_low(d0, dd0, d, dd, h):
    """The lowest d over a step (d0, dd0) -> (d, dd): its end, or the Hermite interpolant's
    minimum inside it where dd turns from falling to rising."""
    return min(d, hermite_extreme(d0, dd0, d, dd, h)) if dd0 < 0.0 <= dd else d


@njit(cache=True, error_model='numpy')
def hermite_extreme(d0, dd0, d1, dd1, h):
    """Value at the interior stationary point of the cubic Hermite interpolant of d over a
    step (d0, dd0) -> (d1, dd1), or d1 if dd keeps its sign. Keeps running maxima and
    minima from lagging by d''h^2/8 on coarse steps."""
    if (dd0 > 0.0) == (dd1 > 0.0) or dd0 == 0.0:
        return d1
    m0 = h * dd0
    m1 = h * dd1
    qa = 6.0 * (d0 - d1) + 3.0 * (m0 + m1)
    qb = 6.0 * (d1 - d0) - 4.0 * m0 - 2.0 * m1
    if abs(qa) < 1e-300:
        th = -m0 / qb
    else:
        disc = max(qb * qb - 4.0 * qa * m0, 0.0)
        root = np.sqrt(disc)
        th = (-qb + root) / (2.0 * qa)
        if not 0.0 <= th <= 1.0:
            th = (-qb - root) / (2.0 * qa)
    if not 0.0 <= th <= 1.0:
        return d1
    t2 = th * th
    t3 = t2 * th
    return ((2 * t3 - 3 * t2 + 1) * d0 + (t3 - 2 * t2 + th) * m0 + (-2 * t3 + 3 * t2) * d1
            + (t3 - t2) * m1)


@njit(cache=True, error_model='numpy')
def track_episode(hs, d0, dd0, d, dd, h, tire_model, p):
    """Force-neutral hybrid-episode bookkeeping over a step ending at d (MODEL.md §3).

    The end of an episode changes the law only for `hybrid`, where it is a located switch;
    for `hertz` it is noted here.
    """
    hyst = p[I_HYST]
    if hs[HS_IN_EPISODE] > 0.0:
        if hs[HS_PHASE] == 0.0:
            peak = max(d, hermite_extreme(d0, dd0, d, dd, h)) if dd0 > 0.0 >= dd else d
            if peak > hs[HS_RUN_MAX]:
                hs[HS_RUN_MAX] = peak
            if d <= hs[HS_RUN_MAX] - hyst:
                hs[HS_PHASE] = 1.0
                hs[HS_RUN_MIN] = d
        else:
            low = _step_low(d0, dd0, d, dd, h)
            if low < hs[HS_RUN_MIN]:
                hs[HS_RUN_MIN] = low
            if d >= hs[HS_RUN_MIN] + hyst and tire_model == TIRE_HERTZ:
                hs[HS_IN_EPISODE] = 0.0
    # A flight's lowest point can lie inside a long step whose ends are both above -h.
    if hs[HS_FLEW] == 0.0 and hs[HS_CONTACT] == 0.0:
        if _step_low(d0, dd0, d, dd, h) <= -hyst:
            hs[HS_FLEW] = 1.0
