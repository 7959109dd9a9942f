"""A drop's objectives from the integrator's own steps (MODEL.md §6), not from its output
samples: F1 and the efficiency's work as trapezoids over the accepted steps, and the peaks
(forces, stroke, |u0''|, the rod-1 stress, the hub's acceleration) at their ends and at
the switches. They add up in one accumulator array per drop, slots A_*.
"""
from __future__ import annotations

from numba import njit

from lg_ros.model.bathe import MODE_HUB, X_QD, X_QD1, X_QDD, X_QDD1, modal_row_dot

# accumulator slots (objectives on the integrator's own step ends)
A_F1, A_WORK, A_FS_RUNNING, A_MAX_STROKE, A_WORK_AT_MAX, A_FS_AT_MAX = 0, 1, 2, 3, 4, 5
A_PEAK_FT, A_PEAK_FS, A_PEAK_ACC, A_PEAK_SIG1, A_PEAK_HUB = 6, 7, 8, 9, 10
N_ACC = 11


@njit(cache=True, error_model='numpy')
def stress1(stress_misc, stress_modal, fs, ft):
    """The rod-1 mean stress from its modal part (_observe) and the forces."""
    return stress_misc[2] + stress_misc[0] * fs + stress_misc[1] * ft + stress_modal


@njit(cache=True, error_model='numpy')
def hub_acceleration(modal, x, row):
    """The hub's (tire node's) acceleration of the modal accelerations x[row]."""
    return modal_row_dot(modal, MODE_HUB, x, row)


@njit(cache=True, error_model='numpy')
def hub_step_peak(modal, x, h):
    """The hub's largest |acceleration| over the step x[X_Q] -> x[X_Q1] of length h: the
    acceleration that the cubic Hermite interpolant of its velocity implies is a quadratic
    in the step fraction, with the right ends and mean; its extremum inside the step counts
    (the hub's acceleration peaks between step ends, where the step error, controlled on s,
    d and u0, does not see it). A general gear's drops take it, where the hub's peak is a
    measured quantity (MODEL.md §12); a paper gear's take the step ends' values: its four
    dot products per step cost the paper's SCM about 7 %."""
    v0 = a0 = v1 = a1 = 0.0
    for i in range(x.shape[1]):
        row = modal[MODE_HUB, i]
        v0 += row * x[X_QD, i]
        a0 += row * x[X_QDD, i]
        v1 += row * x[X_QD1, i]
        a1 += row * x[X_QDD1, i]
    mean = (v1 - v0) / h
    slope = 6.0 * mean - 4.0 * a0 - 2.0 * a1       # a(th) = a0 + slope th + curve th^2
    curve = 3.0 * a0 + 3.0 * a1 - 6.0 * mean
    peak = abs(a1)
    if curve != 0.0:
        th = -slope / (2.0 * curve)
        if 0.0 < th < 1.0:
            peak = max(peak, abs(a0 + slope * th + curve * th * th))
    return peak


@njit(cache=True, error_model='numpy')
def visit(acc, s, fs, ft, a0, sig1, hub):
    """Peaks and the efficiency bookkeeping at one point of the drop."""
    if fs > acc[A_FS_RUNNING]:
        acc[A_FS_RUNNING] = fs
    if s > acc[A_MAX_STROKE]:
        acc[A_MAX_STROKE] = s
        acc[A_WORK_AT_MAX] = acc[A_WORK]
        acc[A_FS_AT_MAX] = acc[A_FS_RUNNING]
    acc[A_PEAK_FT] = max(acc[A_PEAK_FT], ft)
    acc[A_PEAK_FS] = max(acc[A_PEAK_FS], fs)
    acc[A_PEAK_ACC] = max(acc[A_PEAK_ACC], abs(a0))
    acc[A_PEAK_SIG1] = max(acc[A_PEAK_SIG1], abs(sig1))
    acc[A_PEAK_HUB] = max(acc[A_PEAK_HUB], abs(hub))


@njit(cache=True, error_model='numpy')
def accept_step(acc, h, a0_old, a0_new, s_old, s_new, fs_old, fs_new, ft_new, sig1,
                hub):
    """An accepted step of length h: trapezoids of a^2 dt and of Fs ds (both clipped at 0)
    over it, then visit of its end."""
    acc[A_F1] += 0.5 * h * (a0_old * a0_old + a0_new * a0_new)
    acc[A_WORK] += 0.5 * (max(fs_old, 0.0) + max(fs_new, 0.0)) * (max(s_new, 0.0)
                                                                   - max(s_old, 0.0))
    visit(acc, s_new, fs_new, ft_new, a0_new, sig1, hub)
