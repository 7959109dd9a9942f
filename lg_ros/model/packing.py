"""The Python side of the compiled integrator: a gear packed into its arrays and tuples.

`pack_parameters` gives the per-drop parameter vector (laws.I_*), `design_rows` the same
for a batch of designs on one gear, and `compiled_gear` the design-independent gear tuple
(integrator.G_*: the structure's modes, the stage coefficients of every step size, the law
tables), built once per gear and model.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.interpolate

from lg_ros.fixed_linalg import matmul
from lg_ros.model import bathe
from lg_ros.model import integrator as core
from lg_ros.model import laws
from lg_ros.model.params import GearParams
from lg_ros.model.structure import Structure, build_structure, modal_form

# What the gear tuple depends on beside the model: the structure (masses, rods, gravity
# and the constant lift), the law tables and the drop's length. Gears that agree on these
# share one compiled gear, whatever their per-drop parameters.
_G = laws.N_PARAMS    # where a row's §12 slots begin

STRUCTURE_KEYS: tuple[str, ...] = ('E_rod', 'rho_rod', 'l1', 'A1', 'l2', 'A2', 'zeta_rod', 'M',
                                   'm_wheel', 'g', 'lift_factor', 'upper_mass', 'lower_mass',
                                   'metering_pin', 'tire_table', 'tire_table_scale', 'Tf')


def _oil_coefficient(p: GearParams, discharge: float, area: Any) -> Any:
    """rho_oil*A_hyd^3/(2*(Cd*An)^2), the orifice law's coefficient (MODEL.md §12). The
    square is a product: a float's ** 2 goes through C's pow(), which can differ from an
    array's ** 2 in the last bit, and a design must pack alike alone and in a batch."""
    effective = discharge * area
    return p.rho_oil * p.hydraulic_area ** 3 / (2.0 * (effective * effective))


def pack_parameters(p: GearParams) -> np.ndarray:
    """The integrator's parameter row (laws.N_ROW,) of one gear, design included: the
    paper's laws' slots, then MODEL.md §12's (read only for a general gear)."""
    xi_rebound = p.xi if p.xi_rebound is None else p.xi_rebound
    v = np.empty(laws.N_ROW)
    v[laws.I_PRELOAD] = p.P0 * p.A
    v[laws.I_V0] = p.V0
    v[laws.I_A] = p.A
    v[laws.I_GAMMA] = p.gamma
    v[laws.I_OIL] = _oil_coefficient(p, p.xi, p.A0)
    v[laws.I_KM] = p.km
    v[laws.I_KN] = p.kn
    v[laws.I_KSTOP] = p.k_stop
    v[laws.I_CSTOP] = p.c_stop
    v[laws.I_SMAX] = p.s_max
    v[laws.I_K2] = p.k2
    v[laws.I_C2] = p.c2
    v[laws.I_KH] = p.hertz_stiffness
    v[laws.I_EXP] = p.e
    v[laws.I_LN] = 3.0 * (1.0 - p.eps ** 2) / 4.0
    v[laws.I_HYST] = p.switch_hysteresis
    v[laws.I_VIMP_MIN] = p.v_imp_min
    v[laws.I_SINK] = p.v0
    v[laws.I_BAND] = p.settle_band
    v[_G + laws.I_PABS] = (p.P0 + p.p_atm) * p.A
    v[_G + laws.I_ATM] = p.p_atm * p.A
    v[_G + laws.I_OIL_REBOUND] = _oil_coefficient(p, xi_rebound, _rebound_area(p, p.A0))
    v[_G + laws.I_PIN_POINTS] = 0.0 if p.metering_pin is None else len(p.metering_pin)
    v[_G + laws.I_OIL_CD] = _oil_coefficient(p, p.xi, 1.0)
    v[_G + laws.I_OIL_CD_REBOUND] = _oil_coefficient(p, xi_rebound, 1.0)
    v[_G + laws.I_A0] = p.A0
    v[_G + laws.I_PIN_REBOUND] = 1.0 if p.A0_rebound is None else 0.0
    v[_G + laws.I_F_SEAL] = p.f_seal
    v[_G + laws.I_MU_SEAL] = p.mu_seal
    v[_G + laws.I_V_FRICTION] = p.v_friction
    v[_G + laws.I_TIRE_POINTS] = 0.0 if p.tire_table is None else len(p.tire_table)
    honeycomb = p.lift_model == 'honeycomb'
    v[_G + laws.I_HONEYCOMB] = 1.0 if honeycomb else 0.0
    v[_G + laws.I_CRUSH_FORCE] = p.honeycomb_force if honeycomb else 0.0
    v[_G + laws.I_CRUSH_STIFFNESS] = p.honeycomb_stiffness if honeycomb else 1.0
    return v


def _rebound_area(p: GearParams, A0: Any) -> Any:
    """The recoil orifice's area without a metering pin: A0_rebound, or the design's A0."""
    return A0 if p.A0_rebound is None else p.A0_rebound


def design_rows(p: GearParams, designs: np.ndarray) -> np.ndarray:
    """Parameter rows (B, laws.N_ROW) for designs (B, 4) on gear p."""
    base = pack_parameters(p)
    rows = np.repeat(base[None, :], designs.shape[0], axis=0)
    P0, A0, k2, c2 = designs.T
    xi_rebound = p.xi if p.xi_rebound is None else p.xi_rebound
    rows[:, laws.I_PRELOAD] = P0 * p.A
    rows[:, _G + laws.I_PABS] = (P0 + p.p_atm) * p.A
    rows[:, laws.I_OIL] = _oil_coefficient(p, p.xi, A0)
    rows[:, _G + laws.I_OIL_REBOUND] = _oil_coefficient(p, xi_rebound, _rebound_area(p, A0))
    rows[:, _G + laws.I_A0] = A0
    rows[:, laws.I_K2] = k2
    rows[:, laws.I_C2] = c2
    return rows


def uses_general_laws(p: GearParams) -> bool:
    """Whether the gear uses a law of MODEL.md §12 beyond §3's: only then does the compiled
    core take law tables (and compile the general laws in); the two-mass model's measured
    masses change the structure, not the laws."""
    return (p.p_atm != 0.0 or p.A_hyd is not None or p.metering_pin is not None
            or p.xi_rebound is not None or p.A0_rebound is not None or p.f_seal != 0.0
            or p.mu_seal != 0.0 or p.tire_table is not None or p.lift_model != 'constant')


def law_tables(p: GearParams) -> np.ndarray | None:
    """The integrator's tables (2, K, 3): the metering pin's points (s, Apin) and the tire's
    (d, F times tire_table_scale, the PCHIP's slope there, which also continues the curve
    beyond its last point). None for a gear that uses no general law (uses_general_laws)."""
    if not uses_general_laws(p):
        return None
    pin = () if p.metering_pin is None else p.metering_pin
    tire = () if p.tire_table is None else p.tire_table
    tables = np.zeros((2, max(len(pin), len(tire), 1), 3))
    for i, (stroke, area) in enumerate(pin):
        tables[laws.TABLE_PIN, i, :2] = stroke, area
    if tire:
        points = np.array(tire) * [1.0, p.tire_table_scale]
        slopes = scipy.interpolate.PchipInterpolator(points[:, 0], points[:, 1]).derivative()
        tables[laws.TABLE_TIRE, :len(tire), :2] = points
        tables[laws.TABLE_TIRE, :len(tire), 2] = slopes(points[:, 0])
    return tables


@dataclass(frozen=True)
class CompiledGear:
    """Everything the integrator needs about one gear and model, design aside: the
    integrator's gear tuple (core.G_*), with the stage coefficients of every step size."""
    structure: Structure
    gear: tuple


def compiled_gear(p: GearParams, model: str, steps: np.ndarray) -> CompiledGear:
    st = build_structure(p, model)
    form = modal_form(st)
    modal = np.empty((bathe.N_MODE_ROWS, st.n))
    modal[bathe.MODE_HUB] = form.shapes[-1]
    modal[bathe.MODE_DAMPING] = form.damping
    modal[bathe.MODE_STIFFNESS] = form.stiffness
    modal[bathe.MODE_GRAVITY] = form.gravity
    modal[bathe.MODE_STROKE] = form.coupling[:, 0]
    modal[bathe.MODE_DEFLECTION] = form.coupling[:, 1]
    modal[bathe.MODE_FUSELAGE] = form.shapes[0]
    modal[bathe.MODE_STRESS_U] = matmul(form.shapes.T, st.stress1_u)
    modal[bathe.MODE_STRESS_A] = matmul(form.shapes.T, st.stress1_a)
    gear = (modal, np.ascontiguousarray(form.shapes), np.ascontiguousarray(form.to_modal),
            np.array([st.stress1_g[0], st.stress1_g[1], st.stress1_0]),
            core.ladder_coefficients(modal, steps), steps, law_tables(p))
    return CompiledGear(st, gear)


def structure_key(p: GearParams) -> tuple:
    """The values of STRUCTURE_KEYS: gears with equal keys share a compiled gear."""
    return tuple(getattr(p, name) for name in STRUCTURE_KEYS)
