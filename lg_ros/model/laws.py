"""Compiled strut, tire and lift laws (MODEL.md §3, §12) on the packed parameter vector.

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

from numba import njit, types
from numba.extending import overload

# --- per-design parameter row (built by lg_ros.model.packing.pack_parameters) ---
I_PRELOAD = 0      # P0*A, N: the extension stop's preload
I_V0 = 1           # air volume, m^3
I_A = 2            # pneumatic area, m^2
I_GAMMA = 3
I_OIL = 4          # rho_oil*A_hyd^3/(2*(xi*A0)^2), N*s^2/m^2 (no metering pin)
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
# MODEL.md §12's per-drop parameters, after the above in a design's row (at N_PARAMS + slot)
# and, for a general gear only, a tuple of their own (general_tuple): a paper gear's drops
# carry none of them (see strut_law).
I_PABS = 0         # (P0 + p_atm)*A, N: the air spring's absolute preload
I_ATM = 1          # p_atm*A, N
I_OIL_REBOUND = 2  # the oil coefficient while the strut extends (no metering pin)
I_PIN_POINTS = 3   # points of the metering pin (TABLE_PIN), 0 = none
I_OIL_CD = 4       # rho_oil*A_hyd^3/(2*xi^2): over A0(s)^2 with a pin
I_OIL_CD_REBOUND = 5  # the same with xi_rebound, while the pin also sets the recoil area
I_A0 = 6           # the design's orifice area A0, m^2
I_PIN_REBOUND = 7  # 1.0 when the pin also sets the recoil orifice (no A0_rebound)
I_F_SEAL = 8       # seal friction: (f_seal + mu_seal*|Fa|)*tanh(sd/v_friction)
I_MU_SEAL = 9
I_V_FRICTION = 10
I_TIRE_POINTS = 11  # points of the tire table (TABLE_TIRE), 0 = none
I_HONEYCOMB = 12   # 1.0 with lift_model honeycomb
I_CRUSH_FORCE = 13  # honeycomb crush force F_crush, N
I_CRUSH_STIFFNESS = 14  # honeycomb elastic stiffness k_h, N/m
N_GENERAL = 15     # general_tuple lists every slot
N_ROW = N_PARAMS + N_GENERAL

# The gear's tables (lg_ros.model.drop.law_tables): rows of (x, y, slope) points.
TABLE_PIN, TABLE_TIRE = 0, 1   # metering pin (s, Apin); tire (d, F, PCHIP slope)

STRUT_EXTENSION_STOP, STRUT_FREE, STRUT_BOTTOM_STOP, STRUT_STOP_RELEASED = 0, 1, 2, 3
LAW_NONE, LAW_LINEAR, LAW_HERTZ, LAW_TABLE = 0, 1, 2, 3   # LAW_NONE: not in contact (recorded)
# The honeycomb lift (MODEL.md §12): crushing at F_crush, elastic, or free of the mass.
LIFT_CONSTANT, LIFT_CRUSHING, LIFT_ELASTIC, LIFT_FREE = 0, 1, 2, 3


@njit(cache=True, error_model='numpy')
def parameter_tuple(p):
    """The paper's parameters of a design's row (N_ROW,) as a tuple. The laws index either;
    a tuple is passed by value, so the many per-step calls that take it cost no reference
    counting."""
    return (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11], p[12],
            p[13], p[14], p[15], p[16], p[17], p[18])


def general_tuple(row, tables):
    """A general gear's laws (tables given): its §12 parameters of a design's row as a
    tuple, with a copy of the tables; None for a paper gear (tables None), whose laws need
    neither. Chosen by the type of tables when compiled, so each gear's code holds one of
    them. The copy is the drop's own: the laws count the tables' references atomically, and
    on one shared array the threads' counts fight over its cache line (about a tenth of a
    general gear's batch on 2 threads)."""
    raise NotImplementedError('general_tuple is for compiled code')


@overload(general_tuple, jit_options={'cache': True})
def _general_tuple(row, tables):
    if isinstance(tables, types.NoneType):
        return lambda row, tables: None

    def general(row, tables):
        g = row[N_PARAMS:]
        return ((g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7], g[8], g[9], g[10], g[11],
                 g[12], g[13], g[14]), tables.copy())
    return general


@njit(cache=True, error_model='numpy', inline='always')
def _pin_area(s, p, gp, tables):
    """Apin(s) and its slope: linear between the pin's points, constant beyond its ends.
    The stroke is clipped to [0, s_max], where the loader checks that A0(s) > 0."""
    clipped = min(max(s, 0.0), p[I_SMAX])
    last = int(gp[I_PIN_POINTS]) - 1
    pin = tables[TABLE_PIN]
    if clipped <= pin[0, 0]:
        return pin[0, 1], 0.0
    if clipped >= pin[last, 0]:
        return pin[last, 1], 0.0
    k = 0
    while clipped > pin[k + 1, 0]:
        k += 1
    slope = (pin[k + 1, 1] - pin[k, 1]) / (pin[k + 1, 0] - pin[k, 0])
    return (pin[k, 1] + slope * (clipped - pin[k, 0]),
            slope if clipped == s else 0.0)


@njit(cache=True, error_model='numpy', inline='always')
def _oil_coefficient(s, sd, p, gp, tables):
    """The orifice law's rho_oil*A_hyd^3/(2*(Cd*An(s))^2) for the flow direction of sd, and
    its derivative in s (non-zero only where a metering pin sets the area)."""
    if gp[I_PIN_POINTS] == 0.0 or (sd < 0.0 and gp[I_PIN_REBOUND] == 0.0):
        return (p[I_OIL] if sd >= 0.0 else gp[I_OIL_REBOUND]), 0.0
    pin, pin_slope = _pin_area(s, p, gp, tables)
    area = gp[I_A0] - pin
    coefficient = (gp[I_OIL_CD] if sd >= 0.0 else gp[I_OIL_CD_REBOUND]) / (area * area)
    return coefficient, 2.0 * coefficient * pin_slope / area


@njit(cache=True, error_model='numpy', inline='always')
def _seal(fa, dfa_s, sd, gp):
    """Seal friction (f_seal + mu_seal*|Fa|)*tanh(sd/v_friction) and its partials."""
    if gp[I_F_SEAL] == 0.0 and gp[I_MU_SEAL] == 0.0:
        return 0.0, 0.0, 0.0
    th = math.tanh(sd / gp[I_V_FRICTION])
    normal = gp[I_F_SEAL] + gp[I_MU_SEAL] * abs(fa)
    sign = 1.0 if fa >= 0.0 else -1.0
    return (normal * th, gp[I_MU_SEAL] * sign * dfa_s * th,
            normal * (1.0 - th * th) / gp[I_V_FRICTION])


@njit(cache=True, error_model='numpy', inline='always')
def _general_strut(s, sd, p, general):
    """MODEL.md §12 between the stops: (Fs, dFs/ds, dFs/dsd) of the polytropic air spring on
    absolute pressure, the orifice with its metering pin and recoil valve, and the friction
    with its seal term (the bottoming stop aside)."""
    gp, tables = general
    smax = p[I_SMAX]
    sc = s if s < smax else smax
    gap = p[I_V0] - p[I_A] * sc
    fa_absolute = gp[I_PABS] * math.exp(p[I_GAMMA] * math.log(p[I_V0] / gap))
    df_s = fa_absolute * p[I_GAMMA] * p[I_A] / gap if s < smax else 0.0
    fa = fa_absolute - gp[I_ATM]
    seal, seal_s, seal_sd = _seal(fa, df_s, sd, gp)
    asd = abs(sd)
    oil, doil_s = _oil_coefficient(s, sd, p, gp, tables)
    quad = oil + p[I_KN]
    return (fa + (quad * asd + p[I_KM]) * sd + seal, df_s + doil_s * sd * asd + seal_s,
            2.0 * quad * asd + p[I_KM] + seal_sd)


@njit(cache=True, error_model='numpy')
def strut_law(s, sd, regime, p, general):
    """Fs and its partials (dFs/ds, dFs/dsd).

    The stops are unilateral (they only push): their spring-damper force is clamped at
    zero, so the damper cannot pull the strut as it leaves a stop. On the extension stop
    the regime says which branch holds (the integrator locates the change).

    general is None for a gear that uses no law of MODEL.md §12 (its defaults): numba then
    compiles §3's law alone, exactly as the paper's gear always ran, and a general gear
    (general_tuple) runs _general_strut, which equals it there to round-off.
    """
    if regime == STRUT_EXTENSION_STOP:
        return p[I_PRELOAD] + p[I_KSTOP] * s + p[I_CSTOP] * sd, p[I_KSTOP], p[I_CSTOP]
    if regime == STRUT_STOP_RELEASED:
        return p[I_PRELOAD], 0.0, 0.0
    smax = p[I_SMAX]
    if general is None:
        sc = s if s < smax else smax
        gap = p[I_V0] - p[I_A] * sc
        fa = p[I_PRELOAD] * math.exp(p[I_GAMMA] * math.log(p[I_V0] / gap))
        df_s = fa * p[I_GAMMA] * p[I_A] / gap if s < smax else 0.0
        asd = abs(sd)
        quad = p[I_OIL] + p[I_KN]
        f = fa + (quad * asd + p[I_KM]) * sd
        df_sd = 2.0 * quad * asd + p[I_KM]
    else:
        f, df_s, df_sd = _general_strut(s, sd, p, general)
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
def strut_parts(s, sd, regime, p, general):
    """The air, oil and friction parts (Fa, Fl, Ff) of Fs; the rest of Fs is the stops'."""
    if regime == STRUT_EXTENSION_STOP or regime == STRUT_STOP_RELEASED:
        return p[I_PRELOAD], 0.0, 0.0
    sc = min(s, p[I_SMAX])
    if general is None:
        fa = p[I_PRELOAD] * (p[I_V0] / (p[I_V0] - p[I_A] * sc)) ** p[I_GAMMA]
        return fa, p[I_OIL] * sd * abs(sd), p[I_KM] * sd + p[I_KN] * sd * abs(sd)
    gp, tables = general
    fa = gp[I_PABS] * (p[I_V0] / (p[I_V0] - p[I_A] * sc)) ** p[I_GAMMA] - gp[I_ATM]
    friction = p[I_KM] * sd + p[I_KN] * sd * abs(sd) + _seal(fa, 0.0, sd, gp)[0]
    return fa, _oil_coefficient(s, sd, p, gp, tables)[0] * sd * abs(sd), friction


@njit(cache=True, error_model='numpy', inline='always')
def _tire_table(d, tire, points):
    """The table tire's Fd(d) and its slope: the PCHIP of the points, continued linearly
    with its end slope beyond the last one (MODEL.md §12)."""
    last = points - 1
    if d >= tire[last, 0]:
        return tire[last, 1] + tire[last, 2] * (d - tire[last, 0]), tire[last, 2]
    k = 0
    while d > tire[k + 1, 0]:
        k += 1
    h = tire[k + 1, 0] - tire[k, 0]
    t = (d - tire[k, 0]) / h
    t2 = t * t
    f0, f1 = tire[k, 1], tire[k + 1, 1]
    m0, m1 = h * tire[k, 2], h * tire[k + 1, 2]
    value = ((2 * t2 * t - 3 * t2 + 1) * f0 + (t2 * t - 2 * t2 + t) * m0
             + (3 * t2 - 2 * t2 * t) * f1 + (t2 * t - t2) * m1)
    slope = ((6 * t2 - 6 * t) * f0 + (3 * t2 - 4 * t + 1) * m0 + (6 * t - 6 * t2) * f1
             + (3 * t2 - 2 * t) * m1) / h
    return value, slope


@njit(cache=True, error_model='numpy')
def tire_law(d, dd, contact, law, c_hertz, p, general):
    """Ft >= 0 and its partials (dFt/dd, dFt/ddd) for the law in use; general as
    strut_law's."""
    if not contact:
        return 0.0, 0.0, 0.0
    if law == LAW_LINEAR:
        f = p[I_K2] * d + p[I_C2] * dd
        if f <= 0.0:
            return 0.0, 0.0, 0.0
        return f, p[I_K2], p[I_C2]
    if d <= 0.0:
        return 0.0, 0.0, 0.0
    if general is not None:      # a general gear (MODEL.md §12): it may have a table tire
        if law == LAW_TABLE:
            gp, tables = general
            spring, stiffness = _tire_table(d, tables[TABLE_TIRE], int(gp[I_TIRE_POINTS]))
            f = spring + p[I_C2] * dd
            if f <= 0.0:
                return 0.0, 0.0, 0.0
            return f, stiffness, p[I_C2]
    e = p[I_EXP]
    root = math.sqrt(d)
    spring_by_d = p[I_KH] * root if e == 1.5 else p[I_KH] * d ** (e - 1.0)
    spring = spring_by_d * d
    damp = 1.0 + c_hertz * dd
    f = spring * damp
    if f <= 0.0:
        return 0.0, 0.0, 0.0
    return f, e * spring_by_d * damp, spring * c_hertz


def inline_copy(function):
    """The compiled `function` again, inlined where it is called.

    A general gear's calls carry its law tables, an array, and a compiled call counts an
    array's references atomically: in the Newton loop and the step that was about a third
    of a general gear's step. Its path therefore calls inlined copies of the functions on
    it (`if general is None:` picks at compile time). A paper gear keeps the calls: inlined,
    LLVM fuses its multiply-adds otherwise, and its drops are to stay bit for bit."""
    return njit(cache=True, error_model='numpy', inline='always')(function.py_func)


strut_law_inline = inline_copy(strut_law)
tire_law_inline = inline_copy(tire_law)


@njit(cache=True, error_model='numpy', inline='always')
def lift_law(regime, crush, u0, gp):
    """The honeycomb lift as L = lift0 + stiffness*u0 in its regime (MODEL.md §12), with
    crush the offset c: F_crush while crushing, k_h*(u0 - c) elastic, 0 free."""
    if regime == LIFT_CRUSHING:
        return gp[I_CRUSH_FORCE], 0.0
    if regime == LIFT_ELASTIC:
        return -gp[I_CRUSH_STIFFNESS] * crush, gp[I_CRUSH_STIFFNESS]
    return 0.0, 0.0
