"""t_b from the sampled fuselage displacement (MODEL.md §6), and how near it is to jumping.

t_b is the first time after which u0 stays within band*|u0(Tf)| of u0(Tf). Where a late
swing peaks right at the band edge, an error of u0 far below the integrator's step tolerance
moves it by half a swing; settling_margin measures how near the deciding peaks are, so that
the integrator can tell when to integrate a drop again (integrator.refine_settling). Where
the last crossing of the band edge is shallow, the error of u0 moves t_b smoothly, by that
error over the crossing's slope; settling_shift estimates how far.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, error_model='numpy')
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


@njit(cache=True, error_model='numpy')
def settling_margin(u0, band_fraction, min_jump):
    """How far (m) from the band edge the deviation peaks lie that would move t_b by more
    than min_jump samples if they crossed it: each local maximum inside the band after t_b
    (t_b would move to it) and the highest sample of the last excursion out of the band
    (t_b would move back to the excursion before). inf if there is none."""
    last = u0.shape[0] - 1
    final = u0[last]
    band = band_fraction * abs(final)
    k = last - 1
    while k >= 0 and abs(u0[k] - final) <= band:
        k -= 1
    margin = np.inf
    for i in range(max(k + 2, 1) + min_jump, last):
        dev = abs(u0[i] - final)
        if dev > abs(u0[i - 1] - final) and dev >= abs(u0[i + 1] - final):
            margin = min(margin, band - dev)
    if k < 0:
        return margin
    end = k
    peak = 0.0
    while k >= 0 and abs(u0[k] - final) > band:
        peak = max(peak, abs(u0[k] - final))
        k -= 1
    while k >= 0 and abs(u0[k] - final) <= band:
        k -= 1
    if end - k > min_jump:
        margin = min(margin, peak - band)
    return margin


@njit(cache=True, error_model='numpy')
def settling_shift(u0, u0_error, dt, band_fraction):
    """How far (s) the error of u0 may move t_b: the estimated error of the deviation
    u0 - u0(Tf) at the crossing that decides t_b, over the deviation's slope there. 0 where
    u0 never leaves the band.

    u0_error[k] is the sum of the local errors on u0 of the steps that start after sample
    k - 1, up to sample k. An error made while the swing about u0(Tf) is larger than the
    band decays with the swing: at the crossing, where the swing has come down to the band,
    it is band/A of what it was, A the largest deviation from then on. Made inside the band,
    it counts whole, since it moves the centre u0(Tf). The plain sum of the local errors (the
    drift) overestimates the deviation's error at the crossing about sixfold (median, 768
    drops against 1e-10 m tolerance runs); this estimate about 1.1-2x, at worst half of it.
    """
    last = u0.shape[0] - 1
    final = u0[last]
    band = band_fraction * abs(final)
    largest = 0.0
    weight = 1.0
    error = 0.0
    slope = 0.0
    for k in range(last, -1, -1):
        dev = abs(u0[k] - final)
        if dev > largest:
            largest = dev
            weight = band / largest if largest > band else 1.0
        if slope == 0.0 and dev > band:
            slope = (dev - abs(u0[k + 1] - final)) / dt
        error += weight * u0_error[k]
    return error / slope if slope > 0.0 else 0.0
