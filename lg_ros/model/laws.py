"""Compiled strut and tire force laws (MODEL.md §3) on the packed parameter vector.

Strut regimes: on the extension stop (s <= 0) pushing or released, free (0 < s <= s_max)
and the bottoming stop (s > s_max). The extension stop is unilateral, min(0, k_stop*s +
c_stop*sd): its two branches are separate regimes, and the integrator locates where
k_stop*s + c_stop*sd crosses 0 like any other switch. Inside a step the law then stays
smooth; a kink there would let the trapezoidal stage ring up, since that rule is not
contractive on a clamped stiff damper. Each law is also evaluated a little outside its
regime during Newton iterations, so it is written to stay finite there.
"""
from __future__ import annotations

import math

from numba import njit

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
N_PARAMS = 19              # parameter_tuple lists every slot

STRUT_EXTENSION_STOP, STRUT_FREE, STRUT_BOTTOM_STOP, STRUT_STOP_RELEASED = 0, 1, 2, 3
LAW_NONE, LAW_LINEAR, LAW_HERTZ = 0, 1, 2   # LAW_NONE: not in contact (recorded only)


@njit(cache=True, error_model='numpy')
def parameter_tuple(p):
    """The parameter vector (N_PARAMS,) as a tuple. The laws index either; a tuple is passed
    by value, so the many per-step calls that take it cost no reference counting."""
    return (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11], p[12],
            p[13], p[14], p[15], p[16], p[17], p[18])


@njit(cache=True, error_model='numpy')
def strut_law(s, sd, regime, p):
    """Fs and its partials (dFs/ds, dFs/dsd).

    The stops are unilateral (they only push): their spring-damper force is clamped at
    zero, so the damper cannot pull the strut as it leaves a stop. On the extension stop
    the regime says which branch holds (the integrator locates the change).
    """
    if regime == STRUT_EXTENSION_STOP:
        return p[I_PRELOAD] + p[I_KSTOP] * s + p[I_CSTOP] * sd, p[I_KSTOP], p[I_CSTOP]
    if regime == STRUT_STOP_RELEASED:
        return p[I_PRELOAD], 0.0, 0.0
    smax = p[I_SMAX]
    sc = s if s < smax else smax
    gap = p[I_V0] - p[I_A] * sc
    fa = p[I_PRELOAD] * math.exp(p[I_GAMMA] * math.log(p[I_V0] / gap))
    df_s = fa * p[I_GAMMA] * p[I_A] / gap if s < smax else 0.0
    asd = abs(sd)
    quad = p[I_OIL] + p[I_KN]
    f = fa + (quad * asd + p[I_KM]) * sd
    df_sd = 2.0 * quad * asd + p[I_KM]
    if regime == STRUT_BOTTOM_STOP:
        contact = p[I_KSTOP] * (s - smax) + p[I_CSTOP] * sd
        if contact > 0.0:
            f += contact
            df_s += p[I_KSTOP]
            df_sd += p[I_CSTOP]
    return f, df_s, df_sd


@njit(cache=True, error_model='numpy')
def extension_stop_contact(s, sd, p):
    """k_stop*s + c_stop*sd: the extension stop pushes while this is negative."""
    return p[I_KSTOP] * s + p[I_CSTOP] * sd


@njit(cache=True, error_model='numpy')
def strut_parts(s, sd, regime, p):
    """The air, oil and friction parts (Fa, Fl, Ff) of Fs; the rest of Fs is the stops'."""
    if regime == STRUT_EXTENSION_STOP or regime == STRUT_STOP_RELEASED:
        return p[I_PRELOAD], 0.0, 0.0
    sc = min(s, p[I_SMAX])
    fa = p[I_PRELOAD] * (p[I_V0] / (p[I_V0] - p[I_A] * sc)) ** p[I_GAMMA]
    return fa, p[I_OIL] * sd * abs(sd), p[I_KM] * sd + p[I_KN] * sd * abs(sd)


@njit(cache=True, error_model='numpy')
def tire_law(d, dd, contact, law, c_hertz, p):
    """Ft >= 0 and its partials (dFt/dd, dFt/ddd) for the law in use."""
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
    root = math.sqrt(d)
    spring_by_d = p[I_KH] * root if e == 1.5 else p[I_KH] * d ** (e - 1.0)
    spring = spring_by_d * d
    damp = 1.0 + c_hertz * dd
    f = spring * damp
    if f <= 0.0:
        return 0.0, 0.0, 0.0
    return f, e * spring_by_d * damp, spring * c_hertz
