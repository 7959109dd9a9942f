"""The compiled drop integrator shared by `simulate_drop` and `evaluate_designs`.

Steps: Bathe's composite step (lg_ros.model.bathe) in the structure's modal coordinates,
on a geometric ladder of step sizes h_min * r^k whose stage coefficients are computed once
per gear, since M, C, K do not depend on the design. The local error of every step is
estimated as the difference between the step's end and the trapezoidal
(average-acceleration) end from the same two accelerations, both second order, so their gap
is O(h^3); it is measured on the stroke, the tire deflection and the fuselage displacement
and their rates, against tolerances that are parameters. The next rung is the highest whose
predicted error, ratio * (h_new / h)^3, stays under SAFETY; a step whose error passes the
tolerance is redone lower. After touchdown and every switch the ladder starts again at its
bottom rung, where a force jump sets the rods ringing at kHz.

Non-smooth points are located inside the step and the step is split there
(lg_ros.model.events). The acceleration is made consistent with the new law at the
switch, and peaks include the forces just before and just after it.

Outputs (the fuselage displacement every dt_out for t_b, and the recorded time series of
simulate_drop) are cubic Hermite interpolants of the steps (lg_ros.model.sampling), so
steps need not land on the output grid. F1, the efficiency and the peaks come from the
steps themselves (lg_ros.model.step_metrics, MODEL.md §6).

t_b is the one objective that a drift of u0 far below the step tolerance can move by half a
swing: where a late swing peaks right at the band edge (MODEL.md §6). After the drop, the
peaks that decide t_b are compared with the drift the steps may have added up; where one is
too near the edge to tell, or where the last crossing of the band edge is so shallow that
the error of u0 may move it by more than SETTLING_JUMP, the drop is integrated again under a
tighter displacement tolerance (refine_settling). The refinements run after the whole
batch's first pass.
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit, prange

from lg_ros.model.bathe import (MODE_DAMPING, MODE_DEFLECTION, MODE_FUSELAGE, MODE_GRAVITY,
                                MODE_STIFFNESS, MODE_STRESS_A, MODE_STRESS_U, MODE_STROKE,
                                N_STAGE_EXTRA, N_STATE_ROWS, X_Q, X_Q1, X_QD, X_QD1, X_QDD,
                                X_QDD1, advance, stage_coefficients)
from lg_ros.model.events import (EV_LIFT, EV_NONE, HS_CONTACT, HS_C_HERTZ, HS_LAW, HS_LIFT,
                                 HS_STRUT, N_HS, TIRE_HERTZ, TIRE_HYBRID, TIRE_LINEAR,
                                 TIRE_TABLE, advance_in_regime_inline,
                                 apply_switch, detect_event, detect_event_inline,
                                 initial_state, lift_coefficients, locate_switch, strut_regime,
                                 track_crush, track_episode)
from lg_ros.model.laws import (I_BAND, I_PRELOAD, I_SINK, LIFT_ELASTIC, LIFT_FREE,
                               STRUT_BOTTOM_STOP, general_tuple, parameter_tuple, strut_law,
                               tire_law)
from lg_ros.model.sampling import H_ERROR, H_U0, record_row, record_samples, sample_fuselage
from lg_ros.model.settling import settling_margin, settling_shift, settling_time
from lg_ros.model.step_metrics import (A_F1, A_FS_AT_MAX, A_MAX_STROKE, A_PEAK_ACC,
                                       A_PEAK_FS, A_PEAK_FT, A_PEAK_HUB, A_PEAK_SIG1,
                                       A_WORK_AT_MAX, N_ACC, accept_step, hub_acceleration,
                                       hub_step_peak, stress1, visit)

__all__ = ['TIRE_LINEAR', 'TIRE_HERTZ', 'TIRE_HYBRID', 'TIRE_TABLE']

OK, BOTTOMED, NONFINITE, NEWTON_FAILED, DIVERGED = 0, 1, 2, 3, 4   # drop status

# metrics vector
M_F1, M_EFFICIENCY, M_F3, M_SETTLING, M_PEAK_TIRE, M_PEAK_STRUT, M_MAX_STROKE = 0, 1, 2, 3, 4, 5, 6
M_PEAK_ACC, M_FINAL_U0, M_LAW_SWITCHES, M_EVENTS, M_NEWTON_MAX, M_FAIL_TIME = 7, 8, 9, 10, 11, 12
M_NEWTON_TOTAL, M_STEPS, M_REJECTED, M_TRIALS = 13, 14, 15, 16
M_DRIFT, M_SETTLING_MARGIN, M_REFINED = 17, 18, 19
# MODEL.md §12: the hub's peak |acceleration|, and when the honeycomb lift first falls to
# zero, first comes back and falls to zero again (NaN where it does not)
M_PEAK_HUB_ACC, M_LIFT_ZERO, M_LIFT_RETURN, M_LIFT_ZERO_2 = 20, 21, 22, 23
M_SETTLING_SHIFT = 24      # settling.settling_shift: how far the error of u0 may move t_b
N_METRICS = 25

MAX_SPLITS = 8             # switches in a row at one instant; beyond, one applies at a step end
SHORTEST_SUBSTEP = 1e-4    # of the finest step: a switch closer than this to a step start is
                           # applied at the start
DIVERGED_DISPLACEMENT = 100.0   # m: a state this far from touchdown is a diverged drop
ERROR_ORDER = 3            # the local error grows as h^3
SAFETY = 0.5               # the next step aims at this fraction of the tolerance
MAX_CLIMB = 6              # rungs the next step may climb at once
# t_b refinement (drop_one): the drop is integrated again, the displacement tolerance
# REFINE_FACTOR times tighter, at most MAX_REFINEMENTS times, while a deviation peak that
# would move t_b by more than SETTLING_JUMP (s) if it crossed the band edge lies nearer that
# edge than SETTLING_SAFETY times the drift. The drift, the sum of the accepted steps' local
# errors on u0, overestimates the global error of u0 about threefold (median, 450 drops
# against 1e-10 m tolerance runs), with a wide spread: 0.1 refines 2-4 % of the drops, 0.3
# would refine 8 % and slow the paper-resolution SCM from about 45 s to 63 s. It is also
# integrated again where the error of u0 may move a shallow last crossing of the band edge by
# more than SETTLING_JUMP (settling.settling_shift): there t_b moves smoothly with the error.
SETTLING_SAFETY = 0.1
SETTLING_JUMP = 0.005
REFINE_FACTOR = 0.1
MAX_REFINEMENTS = 2

# Slots of the gear tuple (design-independent arrays, built once per gear and model from
# lg_ros.model.structure.ModalForm): the modal array (bathe.N_MODE_ROWS, n), the mode
# shapes Phi (n, n) and Phi^T M (n, n), the rod-1 stress's force and constant terms (3,),
# the stage coefficients (R + 1, 2, n + N_STAGE_EXTRA) of the ladder's R step sizes and a
# last row for a step of any other size, the step sizes (R,), and the law tables
# (laws.TABLE_*: the metering pin's and the tire's points).
G_MODAL, G_SHAPES, G_TO_MODAL, G_STRESS_MISC, G_COEFS, G_LADDER_H, G_TABLES = range(7)

@njit(cache=True, error_model='numpy')
def ladder_coefficients(modal, steps):
    """Stage coefficients (R + 1, 2, n + N_STAGE_EXTRA) of every step size in steps (R,);
    the last row is left for steps of other sizes."""
    n = modal.shape[1]
    out = np.zeros((steps.shape[0] + 1, 2, n + N_STAGE_EXTRA))
    for r in range(steps.shape[0]):
        stage_coefficients(modal, steps[r], out[r])
    return out


@njit(cache=True, error_model='numpy', fastmath={'reassoc', 'contract'})
def _step_end(modal, x, h, tol_disp, tol_vel):
    """The local error of a step against the tolerances, _observe of its end, and the
    fuselage displacement's own local error (m). The error is Bathe's end minus the
    trapezoidal end from the same accelerations, on s, d, u0 (displacements) and their
    rates. It runs on every trial step, so it sums all of them, _observe's sums included,
    in one pass over the modes: as four passes (three errors, then _observe) they took
    about a tenth of the drop."""
    es = ed = ef = vs = vd = vf = 0.0
    s = sd = d = dd = u0 = v0 = a0 = stress = 0.0
    hh = 0.25 * h * h
    hv = 0.5 * h
    for i in range(x.shape[1]):
        q = x[X_Q1, i]
        qd = x[X_QD1, i]
        qdd = x[X_QDD1, i]
        mean_acc = x[X_QDD, i] + qdd
        eu = q - x[X_Q, i] - h * x[X_QD, i] - hh * mean_acc
        ev = qd - x[X_QD, i] - hv * mean_acc
        ms = modal[MODE_STROKE, i]
        md = modal[MODE_DEFLECTION, i]
        mf = modal[MODE_FUSELAGE, i]
        es += ms * eu
        ed += md * eu
        ef += mf * eu
        vs += ms * ev
        vd += md * ev
        vf += mf * ev
        s += ms * q
        sd += ms * qd
        d += md * q
        dd += md * qd
        u0 += mf * q
        v0 += mf * qd
        a0 += mf * qdd
        stress += modal[MODE_STRESS_U, i] * q + modal[MODE_STRESS_A, i] * qdd
    disp = max(abs(es), abs(ed), abs(ef))
    rate = max(abs(vs), abs(vd), abs(vf))
    return (max(disp / tol_disp, rate / tol_vel), (s, sd, d, dd, u0, v0, a0, stress),
            abs(ef))


@njit(cache=True, error_model='numpy')
def _next_rung(rung, ratio, rungs, rung_growth):
    """The rung of the next step after one whose error was ratio x the tolerance: the
    highest whose predicted error, ratio * rung_growth^k for k rungs up (rung_growth =
    (h_next / h)^3 between neighbours), stays under SAFETY; at most MAX_CLIMB up, and at
    least one down after a rejected step."""
    change = 0
    predicted = ratio
    if ratio > 1.0:
        change = -1
        predicted = ratio / rung_growth
        while predicted > SAFETY and rung + change > 0:
            change -= 1
            predicted /= rung_growth
    else:
        while change < MAX_CLIMB and predicted * rung_growth < SAFETY:
            change += 1
            predicted *= rung_growth
        if predicted > SAFETY:
            change -= 1
    return min(max(rung + change, 0), rungs - 1)


@njit(cache=True, error_model='numpy', fastmath={'reassoc', 'contract'})
def _observe(modal, x, row):
    """(s, sd, d, dd, u0, v0, a0, the modal part of the rod-1 stress) of the modal state in
    rows row, row + 1, row + 2 of x, in one pass over the modes."""
    s = sd = d = dd = u0 = v0 = a0 = stress = 0.0
    for i in range(x.shape[1]):
        q = x[row, i]
        qd = x[row + 1, i]
        qdd = x[row + 2, i]
        s += modal[MODE_STROKE, i] * q
        sd += modal[MODE_STROKE, i] * qd
        d += modal[MODE_DEFLECTION, i] * q
        dd += modal[MODE_DEFLECTION, i] * qd
        u0 += modal[MODE_FUSELAGE, i] * q
        v0 += modal[MODE_FUSELAGE, i] * qd
        a0 += modal[MODE_FUSELAGE, i] * qdd
        stress += modal[MODE_STRESS_U, i] * q + modal[MODE_STRESS_A, i] * qdd
    return s, sd, d, dd, u0, v0, a0, stress


@njit(cache=True, error_model='numpy')
def _lift_acceleration(x, hs, gp, modal, u0):
    """The honeycomb lift's share of the modal accelerations x[X_QDD] at the state u0."""
    lifted, lift0, lift_k = lift_coefficients(hs, gp)
    if lifted:
        for i in range(x.shape[1]):
            x[X_QDD, i] -= modal[MODE_FUSELAGE, i] * (lift0 + lift_k * u0)


@njit(cache=True, error_model='numpy')
def _lift_event_time(metrics, t, regime, target):
    """Note when the honeycomb lift first falls to zero, first comes back and falls to zero
    again (the times a drop-test report reads off its lift channel)."""
    if target == LIFT_FREE:
        if np.isnan(metrics[M_LIFT_ZERO]):
            metrics[M_LIFT_ZERO] = t
        elif not np.isnan(metrics[M_LIFT_RETURN]) and np.isnan(metrics[M_LIFT_ZERO_2]):
            metrics[M_LIFT_ZERO_2] = t
    elif regime == LIFT_FREE and target == LIFT_ELASTIC and np.isnan(metrics[M_LIFT_RETURN]):
        metrics[M_LIFT_RETURN] = t


@njit(cache=True, error_model='numpy')
def _finish_metrics(metrics, acc, counts, drift):
    (metrics[M_LAW_SWITCHES], metrics[M_EVENTS], metrics[M_NEWTON_MAX], metrics[M_NEWTON_TOTAL],
     metrics[M_STEPS], metrics[M_REJECTED], metrics[M_TRIALS]) = counts
    metrics[M_DRIFT] = drift
    metrics[M_PEAK_TIRE] = acc[A_PEAK_FT]
    metrics[M_PEAK_STRUT] = acc[A_PEAK_FS]
    metrics[M_MAX_STROKE] = acc[A_MAX_STROKE]
    metrics[M_PEAK_ACC] = acc[A_PEAK_ACC]
    metrics[M_PEAK_HUB_ACC] = acc[A_PEAK_HUB]
    metrics[M_F1] = acc[A_F1]
    metrics[M_F3] = acc[A_PEAK_SIG1]
    denominator = acc[A_FS_AT_MAX] * max(acc[A_MAX_STROKE], 0.0)
    metrics[M_EFFICIENCY] = acc[A_WORK_AT_MAX] / denominator if denominator > 0.0 else 0.0


@njit(cache=True, error_model='numpy')
def drop_one(gear, u_init, params, tire_model, tf, dt_out, tol_disp, tol_vel, stop_on_bottom,
             rec_every, rec, metrics):
    """Integrate one drop from touchdown to tf; fill metrics; return the status.

    gear: the G_* tuple; u_init: the nodal displacement at touchdown; params: the law
    parameters (laws.N_PARAMS,). Steps come from the gear's ladder under the error
    tolerances tol_disp (m) and tol_vel (m/s); a ladder of one rung steps uniformly. The
    fuselage displacement is sampled every dt_out for t_b; rec_every > 0 also records every
    rec_every-th sample into rec (sampling.N_REC_FIXED + 3n columns, nodal). A drop whose
    t_b is undecided at its tolerances is integrated again under tighter ones
    (refine_settling).
    """
    u0_hist = np.empty((2, int(round(tf / dt_out)) + 1))
    status = integrate_pass(gear, u_init, params, tire_model, tf, dt_out, tol_disp, tol_vel,
                            stop_on_bottom, rec_every, rec, metrics, u0_hist)
    return refine_settling(status, gear, u_init, params, tire_model, tf, dt_out, tol_disp,
                           tol_vel, stop_on_bottom, rec_every, rec, metrics, u0_hist)


@njit(cache=True, error_model='numpy')
def integrate_pass(gear, u_init, params, tire_model, tf, dt_out, tol_disp, tol_vel,
                   stop_on_bottom, rec_every, rec, metrics, u0_hist):
    """One pass over the drop: _integrate under the given tolerances, then the settling
    margin for needs_refining (inf on a ladder of one rung: there the tolerances do not
    choose the steps)."""
    status = _integrate(gear, u_init, params, tire_model, tf, dt_out, tol_disp, tol_vel,
                        stop_on_bottom, rec_every, rec, metrics, u0_hist,
                        general_tuple(params, gear[G_TABLES]))
    metrics[M_REFINED] = 0.0
    metrics[M_SETTLING_MARGIN] = np.inf
    metrics[M_SETTLING_SHIFT] = 0.0
    if status == OK and gear[G_LADDER_H].shape[0] > 1:
        metrics[M_SETTLING_MARGIN] = settling_margin(u0_hist[H_U0], params[I_BAND],
                                                     int(round(SETTLING_JUMP / dt_out)))
        metrics[M_SETTLING_SHIFT] = settling_shift(u0_hist[H_U0], u0_hist[H_ERROR], dt_out,
                                                   params[I_BAND])
    return status


@njit(cache=True, error_model='numpy')
def needs_refining(status, metrics):
    """t_b is undecided: a peak that decides it is within SETTLING_SAFETY drifts of the band,
    or the error of u0 may move its crossing by more than SETTLING_JUMP."""
    return (status == OK and metrics[M_REFINED] < MAX_REFINEMENTS
            and (metrics[M_SETTLING_MARGIN] < SETTLING_SAFETY * metrics[M_DRIFT]
                 or metrics[M_SETTLING_SHIFT] > SETTLING_JUMP))


@njit(cache=True, error_model='numpy')
def refine_settling(status, gear, u_init, params, tire_model, tf, dt_out, tol_disp, tol_vel,
                    stop_on_bottom, rec_every, rec, metrics, u0_hist):
    """refine_once while t_b is undecided (needs_refining)."""
    while needs_refining(status, metrics):
        status = refine_once(gear, u_init, params, tire_model, tf, dt_out, tol_disp, tol_vel,
                             stop_on_bottom, rec_every, rec, metrics, u0_hist)
    return status


@njit(cache=True, error_model='numpy')
def refine_once(gear, u_init, params, tire_model, tf, dt_out, tol_disp, tol_vel,
                stop_on_bottom, rec_every, rec, metrics, u0_hist):
    """Integrate the drop again, the displacement tolerance REFINE_FACTOR times tighter than
    in the pass before. t_b jumps by half a swing where a late swing peaks at the band edge,
    so there a drift of u0 far below the step tolerance decides it; elsewhere the first
    pass stands. The rate tolerance stays: t_b depends on displacements. The step counts
    add up over the passes."""
    level = metrics[M_REFINED] + 1.0
    counts = (metrics[M_NEWTON_TOTAL], metrics[M_STEPS], metrics[M_REJECTED],
              metrics[M_TRIALS])
    status = integrate_pass(gear, u_init, params, tire_model, tf, dt_out,
                            tol_disp * REFINE_FACTOR ** level, tol_vel, stop_on_bottom,
                            rec_every, rec, metrics, u0_hist)
    metrics[M_REFINED] = level
    metrics[M_NEWTON_TOTAL] += counts[0]
    metrics[M_STEPS] += counts[1]
    metrics[M_REJECTED] += counts[2]
    metrics[M_TRIALS] += counts[3]
    return status


# A drop's motion at a step's start: the time, the observed stroke, tire deflection and
# fuselage displacement with their rates (and u0''), the strut and tire forces, and the
# forces' rates over the last step (the Newton start of the next). The loop's named steps
# take it and give the next one back; inlined, it lives in registers.
Motion = namedtuple('Motion', ['t', 's', 'sd', 'd', 'dd', 'u0', 'v0', 'a0', 'fs', 'ft',
                               'fs_rate', 'ft_rate'])


@njit(cache=True, error_model='numpy', inline='always')
def _drop_arrays(n):
    """A drop's own arrays for n modes: the modal state (N_STATE_ROWS, n), record_row's work
    (6 n), the regimes (events.N_HS) and the accumulators (N_ACC)."""
    return np.empty((N_STATE_ROWS, n)), np.empty(6 * n), np.empty(N_HS), np.empty(N_ACC)


@njit(cache=True, error_model='numpy', inline='always')
def _touchdown(x, hs, gear, u_init, p, tire_model, general):
    """MODEL.md §4's state at touchdown: the modal state x[X_Q:X_QDD + 1] and the regimes
    hs; returns the Motion at t = 0 (its u0'' is _start_accumulators')."""
    modal, to_modal = gear[G_MODAL], gear[G_TO_MODAL]
    n = modal.shape[1]
    for i in range(n):   # q = Phi^T M u in index order: numba's @ would call BLAS
        q = qd = 0.0
        for j in range(n):
            q += to_modal[i, j] * u_init[j]
            qd += to_modal[i, j] * p[I_SINK]
        x[X_Q, i] = q
        x[X_QD, i] = qd
    x[X_QDD] = 0.0
    s, sd, d, dd, u0, v0, _, _ = _observe(modal, x, X_Q)
    hs[HS_STRUT] = strut_regime(s, sd, p)
    initial_state(hs, d, u0, tire_model, p, p[I_SINK], general)
    fs = strut_law(s, sd, int(hs[HS_STRUT]), p, general)[0]
    ft = tire_law(d, dd, True, int(hs[HS_LAW]), hs[HS_C_HERTZ], p, general)[0]
    for i in range(n):
        x[X_QDD, i] = (modal[MODE_GRAVITY, i] - modal[MODE_DAMPING, i] * x[X_QD, i]
                       - modal[MODE_STIFFNESS, i] * x[X_Q, i] - modal[MODE_STROKE, i] * fs
                       - modal[MODE_DEFLECTION, i] * ft)
    if general is not None:
        _lift_acceleration(x, hs, general[0], modal, u0)
    return Motion(0.0, s, sd, d, dd, u0, v0, 0.0, fs, ft, 0.0, 0.0)


@njit(cache=True, error_model='numpy')
def _start(x, hs, acc, gear, u_init, p, tire_model, general, u0_hist, rec_every, rec, work):
    """The drop at touchdown (_touchdown): its first point in the accumulators acc, in
    u0_hist (whose errors it clears) and, with rec_every > 0, in rec. Returns its Motion."""
    modal, stress_misc = gear[G_MODAL], gear[G_STRESS_MISC]
    m = _start_accumulators(acc, x, _touchdown(x, hs, gear, u_init, p, tire_model, general),
                            modal, (stress_misc[0], stress_misc[1], stress_misc[2]))
    u0_hist[H_U0, 0] = m.u0
    u0_hist[H_ERROR] = 0.0
    if rec_every > 0:
        record_row(rec, 0, 0.0, 0.0, 1.0, x, X_Q, X_Q, hs, modal, gear[G_SHAPES], p, work, general)
    return m


@njit(cache=True, error_model='numpy', inline='always')
def _start_accumulators(acc, x, m, modal, stress_misc):
    """acc at the drop's start, with its first point; returns m with u0'' of x."""
    obs = _observe(modal, x, X_Q)
    for i in range(N_ACC):
        acc[i] = 0.0
    acc[A_MAX_STROKE] = -np.inf
    acc[A_PEAK_FT] = -np.inf
    acc[A_PEAK_FS] = -np.inf
    visit(acc, m.s, m.fs, m.ft, obs[6], stress1(stress_misc, obs[7], m.fs, m.ft),
          hub_acceleration(modal, x, X_QDD))
    return Motion(m.t, m.s, m.sd, m.d, m.dd, m.u0, m.v0, obs[6], m.fs, m.ft, m.fs_rate,
                  m.ft_rate)


@njit(cache=True, error_model='numpy')
def _last_step(t, tf, modal, coefs):
    """The step cut to end at tf: its length and the free row (after the ladder's) of its
    stage coefficients."""
    h = tf - t
    row = coefs.shape[0] - 1
    stage_coefficients(modal, h, coefs[row])
    return h, row


@njit(cache=True, error_model='numpy', inline='always')
def _detect(hs, tire_model, p, m, end, h, general):
    """The first switch inside the step from m to the end observation end:
    events.detect_event's (fraction, event, target, column, level)."""
    fuselage = (m.u0, m.v0, m.a0, end[4], end[5], end[6])
    if general is None:
        return detect_event(hs, tire_model, p, m.s, m.sd, m.d, m.dd, end[0], end[1], end[2],
                            end[3], h, fuselage, general)
    return detect_event_inline(hs, tire_model, p, m.s, m.sd, m.d, m.dd, end[0], end[1],
                               end[2], end[3], h, fuselage, general)


@njit(cache=True, error_model='numpy', inline='always')
def _split_at_switch(x, coefs, modal, ladder_h, m, h, theta, col, level, hs, p, scale,
                     general, it, fs_end, ft_end, end, in_a_row):
    """Cut the trial step (its Newton iterations it, end forces and observation end) at
    the switch located at theta of it. Returns (Newton iterations, -1 if they failed; the
    step's length, 0 where the switch is at its start; the trials it took; the end's forces
    and observation; the switches in a row at a step's start)."""
    # A sub-step much shorter than the finest step is not taken: the backward difference
    # divides by h twice, so its acceleration would be round-off.
    if theta * h > SHORTEST_SUBSTEP * ladder_h[0]:
        it, h, located, _, _, fs_end, ft_end = locate_switch(
            x, coefs, ladder_h.shape[0], modal, theta, h, col, level, m.fs, m.ft, m.fs_rate,
            m.ft_rate, hs, p, scale, general)
        if it >= 0:
            end = _observe(modal, x, X_Q1)
        if h <= SHORTEST_SUBSTEP * ladder_h[0]:
            h = 0.0
        return it, h, located, fs_end, ft_end, end, 0
    return it, 0.0, 0, fs_end, ft_end, end, in_a_row + 1


@njit(cache=True, error_model='numpy', inline='always')
def _advance_motion(x, acc, m, h, end, fs_end, ft_end, hub, hs, tire_model, p, stress_misc):
    """Accept the step of length h to the end state x[X_Q1:X_QDD1 + 1] (observed as end,
    forces fs_end, ft_end, the hub's peak |acceleration| hub): its share of the objectives,
    then the end becomes the start; returns the Motion there. Objectives use the step's end
    only: the trapezoidal mid stage rings on the stiff relaxation modes that the BDF stage
    removes."""
    accept_step(acc, h, m.a0, end[6], m.s, end[0], m.fs, fs_end, ft_end,
                stress1(stress_misc, end[7], fs_end, ft_end), hub)
    fs_rate = (fs_end - m.fs) / h
    ft_rate = (ft_end - m.ft) / h
    for i in range(x.shape[1]):
        x[X_Q, i] = x[X_Q1, i]
        x[X_QD, i] = x[X_QD1, i]
        x[X_QDD, i] = x[X_QDD1, i]
    track_episode(hs, m.d, m.dd, end[2], end[3], h, tire_model, p)
    return Motion(m.t + h, end[0], end[1], end[2], end[3], end[4], end[5], end[6], fs_end,
                  ft_end, fs_rate, ft_rate)


@njit(cache=True, error_model='numpy', inline='always')
def _take(x, acc, m, h, end, fs_end, ft_end, hs, k_next, u0_hist, error, rec_every, rec,
          work, dt_out, tire_model, p, modal, shapes, stress_misc, general):
    """Take the step of length h > 0 to the end observation end: the output samples inside
    it (u0 and its local error into u0_hist, recorded rows into rec), then
    _advance_motion. Returns (the Motion at its end, the next output sample)."""
    k_first = k_next
    u0_hist[H_ERROR, min(k_next, u0_hist.shape[1] - 1)] += error
    k_next = sample_fuselage(k_next, u0_hist.shape[1] - 1, dt_out, m.t, h,
                             (m.u0, m.v0, end[4], end[5]), u0_hist)
    if rec_every > 0:
        record_samples(k_first, k_next, rec_every, dt_out, m.t, h, rec, x, hs, modal, shapes,
                       p, work, general)
    hub = hub_step_peak(modal, x, h) if general is not None \
        else hub_acceleration(modal, x, X_QDD1)
    m = _advance_motion(x, acc, m, h, end, fs_end, ft_end, hub, hs, tire_model, p,
                        stress_misc)
    if general is not None:
        track_crush(hs, m.u0, general[0])
    return m, k_next


@njit(cache=True, error_model='numpy', inline='always')
def _switch(x, acc, hs, m, event, target, col, tire_model, p, modal, stress_misc, general,
            metrics):
    """Apply the switch at the step start: the new law at the same state, so the forces
    jump and the acceleration follows (the lift is continuous at its switches); its forces
    count in the peaks, and a lift's switch times in metrics. Returns (tire-law switches
    made, the Motion after it)."""
    if general is not None:
        if event == EV_LIFT:
            _lift_event_time(metrics, m.t, int(hs[HS_LIFT]), target)
    switched = apply_switch(hs, event, target, col, tire_model, p, m.s, m.sd, m.d, m.dd)
    fs = strut_law(m.s, m.sd, int(hs[HS_STRUT]), p, general)[0]
    ft = tire_law(m.d, m.dd, hs[HS_CONTACT] > 0.0, int(hs[HS_LAW]), hs[HS_C_HERTZ], p,
                  general)[0]
    for i in range(x.shape[1]):
        x[X_QDD, i] -= (modal[MODE_STROKE, i] * (fs - m.fs)
                        + modal[MODE_DEFLECTION, i] * (ft - m.ft))
    obs = _observe(modal, x, X_Q)
    visit(acc, m.s, fs, ft, obs[6], stress1(stress_misc, obs[7], fs, ft),
          hub_acceleration(modal, x, X_QDD))
    return switched, Motion(m.t, m.s, m.sd, m.d, m.dd, m.u0, m.v0, obs[6], fs, ft, 0.0, 0.0)


@njit(cache=True, error_model='numpy', inline='always')
def _health(m):
    """OK, or DIVERGED / NONFINITE for a state gone far from touchdown or not finite."""
    if abs(m.u0) < DIVERGED_DISPLACEMENT and abs(m.fs) < 1e300 and abs(m.ft) < 1e300 \
            and abs(m.a0) < 1e300:
        return OK
    finite = np.isfinite(m.u0) and np.isfinite(m.fs) and np.isfinite(m.ft) \
        and np.isfinite(m.a0)
    return DIVERGED if finite else NONFINITE


@njit(cache=True, error_model='numpy')
def _integrate(gear, u_init, params, tire_model, tf, dt_out, tol_disp, tol_vel,
               stop_on_bottom, rec_every, rec, metrics, u0_hist, general):
    """One integration of the drop (drop_one's arguments): u0 and the accepted steps' local
    errors on it into u0_hist, their sum (the drift) into metrics. general is the gear's
    §12 laws (laws.general_tuple), None for a paper gear. Each step: the trial
    (bathe.advance), accept or reject it on its error (_step_end, _next_rung), find a
    switch inside (_detect) and cut the step there (_split_at_switch), take it (_take),
    apply the switch (_switch), check the state (_health), its scalars in one Motion."""
    modal, shapes, ladder_h = gear[G_MODAL], gear[G_SHAPES], gear[G_LADDER_H]
    coefs = gear[G_COEFS].copy()  # its free row is this drop's: drops run in parallel
    stress_misc = (gear[G_STRESS_MISC][0], gear[G_STRESS_MISC][1], gear[G_STRESS_MISC][2])
    p, rungs = parameter_tuple(params), ladder_h.shape[0]
    x, work, hs, acc = _drop_arrays(modal.shape[1])
    metrics[:] = np.nan
    scale = p[I_PRELOAD] + 1.0
    m = _start(x, hs, acc, gear, u_init, p, tire_model, general, u0_hist, rec_every, rec, work)
    bottomed = hs[HS_STRUT] == STRUT_BOTTOM_STOP
    law_switches = events = newton_max = newton_total = steps = rejected = trials = 0
    drift = 0.0
    status = BOTTOMED if bottomed and stop_on_bottom else OK
    k_next, rung, in_a_row = 1, 0, 0     # in_a_row: switches at the very start of a step
    end_tol = 1e-9 * ladder_h[0]
    rung_growth = (ladder_h[1] / ladder_h[0]) ** ERROR_ORDER if rungs > 1 else 1.0
    while status == OK and m.t < tf - end_tol:
        h, row = ladder_h[rung], rung
        if m.t + h > tf - end_tol:
            h, row = _last_step(m.t, tf, modal, coefs)
        if general is None:
            it, _, _, fs_end, ft_end = advance(
                x, coefs, row, modal, (m.fs, m.ft), (m.fs_rate * h, m.ft_rate * h), h,
                (int(hs[HS_STRUT]), hs[HS_CONTACT] > 0.0, int(hs[HS_LAW]), hs[HS_C_HERTZ]), p,
                scale, general, (False, 0.0, 0.0))
        else:
            it, _, _, fs_end, ft_end = advance_in_regime_inline(
                x, coefs, row, modal, m.fs, m.ft, m.fs_rate * h, m.ft_rate * h, h, hs, p,
                scale, general)
        trials += 1
        if it < 0 and rung > 0:       # the force iteration may need a shorter step
            rung, rejected = rung - 1, rejected + 1
            continue
        if it < 0:
            status = NEWTON_FAILED
            break
        ratio, end, fuselage_error = _step_end(modal, x, h, tol_disp, tol_vel)
        if ratio > 1.0 and rung > 0:
            rung, rejected = _next_rung(rung, ratio, rungs, rung_growth), rejected + 1
            continue
        theta, event, target, col, level = _detect(hs, tire_model, p, m, end, h, general)
        if event != EV_NONE and theta < 1.0 - 1e-9 and in_a_row < MAX_SPLITS:
            it, h, located, fs_end, ft_end, end, in_a_row = _split_at_switch(
                x, coefs, modal, ladder_h, m, h, theta, col, level, hs, p, scale, general,
                it, fs_end, ft_end, end, in_a_row)
            trials += located
            if it < 0:
                status = NEWTON_FAILED
                break
        else:
            in_a_row = 0
        newton_max = max(newton_max, it)
        newton_total += it
        steps += 1
        if h > 0.0:
            m, k_next = _take(x, acc, m, h, end, fs_end, ft_end, hs, k_next, u0_hist,
                              fuselage_error, rec_every, rec, work, dt_out, tire_model, p,
                              modal, shapes, stress_misc, general)
            drift += fuselage_error
        if event != EV_NONE:
            events += 1
            switched, m = _switch(x, acc, hs, m, event, target, col, tire_model, p, modal,
                                  stress_misc, general, metrics)
            law_switches += switched
            bottomed = bottomed or hs[HS_STRUT] == STRUT_BOTTOM_STOP
            rung, status = 0, BOTTOMED if bottomed and stop_on_bottom else status
        else:
            rung = _next_rung(rung, ratio, rungs, rung_growth)
        status = _health(m) if status == OK else status
        if status != OK:
            metrics[M_FAIL_TIME] = m.t
    _finish_metrics(metrics, acc, (law_switches, events, newton_max, newton_total, steps,
                                   rejected, trials), drift)
    return _final_status(metrics, status, bottomed, m, u0_hist, dt_out, p)


@njit(cache=True, error_model='numpy')
def _final_status(metrics, status, bottomed, m, u0_hist, dt_out, p):
    """The drop's status (a drop that bottomed on the way is BOTTOMED); when a force
    iteration failed, its time, and a good drop's final displacement and t_b into metrics."""
    if status == NEWTON_FAILED:
        metrics[M_FAIL_TIME] = m.t
    if status == OK and bottomed:
        status = BOTTOMED
    if status != OK:
        return status
    metrics[M_FINAL_U0] = m.u0
    metrics[M_SETTLING] = settling_time(u0_hist[H_U0], dt_out, p[I_BAND])
    return status


@njit(cache=True, error_model='numpy', parallel=True)
def drop_batch(gear, u_inits, params, tire_model, tf, dt_out, tol_disp, tol_vel,
               stop_on_bottom, metrics, status):
    """drop_one for every row of params (B, N_PARAMS) and u_inits (B, n), in parallel.

    The refinements run as passes of their own after the first, so that the few drops
    integrated again (each several times the work of a first pass) are shared out between
    the threads rather than left to the thread whose block they fell in."""
    no_record = np.empty((0, 0))
    n_out = int(round(tf / dt_out)) + 1
    for b in prange(params.shape[0]):
        status[b] = integrate_pass(gear, u_inits[b], params[b], tire_model, tf, dt_out,
                                   tol_disp, tol_vel, stop_on_bottom, 0, no_record, metrics[b],
                                   np.empty((2, n_out)))
    for _ in range(MAX_REFINEMENTS):
        again = np.array([b for b in range(params.shape[0])
                          if needs_refining(status[b], metrics[b])], dtype=np.int64)
        for j in prange(again.shape[0]):
            b = again[j]
            status[b] = refine_once(gear, u_inits[b], params[b], tire_model, tf, dt_out,
                                    tol_disp, tol_vel, stop_on_bottom, 0, no_record,
                                    metrics[b], np.empty((2, n_out)))
