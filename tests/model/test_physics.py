"""Physics checks that can fail: structure, energy, statics, model convergence, hybrid law."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from lg_ros.model import MODELS, GearParams, simulate_drop
from lg_ros.model.structure import ELEMENT_MASS, ELEMENT_STIFFNESS, NODE_STRAIN, build_structure


@pytest.mark.parametrize('model', MODELS)
def test_mass_matrix_sums_to_total_mass(baseline: GearParams, model: str) -> None:
    st = build_structure(baseline, model)
    total = baseline.M + baseline.m1 + baseline.m2 + baseline.m_wheel
    assert st.mass.sum() == pytest.approx(total, rel=1e-12)
    assert np.allclose(st.mass, st.mass.T)
    assert np.all(np.linalg.eigvalsh(st.mass) > 0)
    # Gravity (appendix lumping) carries the same weight, minus the lift.
    assert st.gravity.sum() == pytest.approx(total * baseline.g - baseline.lift, rel=1e-12)


def test_stiffness_has_a_rigid_body_null_space(baseline: GearParams) -> None:
    st = build_structure(baseline, 'flexible')
    for matrix in (st.stiffness, st.damping):
        assert np.allclose(matrix, matrix.T)
        for rod in range(2):           # each rod translates rigidly without strain
            mode = np.zeros(8)
            mode[4 * rod:4 * rod + 4] = 1.0
            assert np.abs(matrix @ mode).max() <= 1e-9 * np.abs(matrix).max()
        assert np.linalg.matrix_rank(matrix) == 6      # and nothing else is free
        assert np.linalg.eigvalsh(matrix).min() > -1e-6 * np.abs(matrix).max()
    assert ELEMENT_MASS.sum() == pytest.approx(1.0)
    assert np.allclose(ELEMENT_STIFFNESS.sum(axis=1), 0.0)
    # The cubic shape functions reproduce a linear field: du/dxi = 1 at every node.
    assert np.allclose(NODE_STRAIN @ np.array([0, 1 / 3, 2 / 3, 1]), 1.0)


def _energy(p: GearParams, model: str, r) -> tuple[np.ndarray, np.ndarray]:
    """Total and kinetic energy along a drop with a conservative gear and a linear tire."""
    st = build_structure(p, model)
    idx = list(range(8)) if model == 'flexible' else [0, 4]
    u, v = r.nodal_displacement[:, idx], r.nodal_velocity[:, idx]
    kinetic = 0.5 * np.einsum('ti,ij,tj->t', v, st.mass, v)
    elastic = 0.5 * np.einsum('ti,ij,tj->t', u, st.stiffness, u) - u @ st.gravity
    s, d = r.stroke, r.tire_deflection
    assert s.max() < p.s_max
    air = p.P0 * p.V0 ** p.gamma / (p.gamma - 1) * (
        (p.V0 - p.A * np.clip(s, 0, None)) ** (1 - p.gamma) - p.V0 ** (1 - p.gamma))
    strut = np.where(s <= 0, p.P0 * p.A * s + 0.5 * p.k_stop * s ** 2, air)
    tire = np.where(d > 0, 0.5 * p.k2 * d ** 2, 0.0)
    return kinetic + elastic + strut + tire, kinetic


@pytest.fixture(scope='module')
def conservative(baseline: GearParams) -> GearParams:
    """Rod damping, oil, friction, stop dampers and tire damping off; stop springs stay."""
    return baseline.replace(zeta_rod=0.0, km=0.0, kn=0.0, rho_oil=0.0, c2=0.0, c_stop=0.0,
                            Tf=1.0)


@pytest.mark.parametrize('model, step', [('two_mass', None), ('flexible', 2.5e-5)])
def test_energy_is_conserved_without_dissipation(conservative: GearParams, model: str,
                                                 step: float | None) -> None:
    # Over 1 s the gear bounces off the tire and slams its extension stop, which sets the
    # undamped rods ringing at kHz; the flexible model needs steps that resolve the ringing,
    # since the default 1 ms steps are L-stable and damp what they cannot resolve.
    r = simulate_drop(conservative, model=model, tire_model='linear', step=step)
    assert r.ok
    assert r.tire_deflection.min() < 0 and r.stroke[100:].min() < 0   # flight and stop slam
    total, kinetic = _energy(conservative, model, r)
    assert np.abs(total - total[0]).max() <= 1e-3 * kinetic[0]


def test_flexible_energy_with_default_steps_until_the_stop_slam(conservative: GearParams
                                                                 ) -> None:
    r = simulate_drop(conservative, model='flexible', tire_model='linear')
    total, kinetic = _energy(conservative, 'flexible', r)
    before_slam = r.t < r.t[100 + np.argmax(r.stroke[100:] <= 0)]
    assert before_slam.sum() > 300
    assert np.abs(total[before_slam] - total[0]).max() <= 1e-3 * kinetic[0]


@pytest.mark.parametrize('model', MODELS)
@pytest.mark.parametrize('tire', ['linear', 'hertz', 'hybrid'])
def test_final_state_is_the_static_equilibrium(baseline: GearParams, model: str,
                                               tire: str) -> None:
    p = baseline.replace(Tf=15.0)
    r = simulate_drop(p, model=model, tire_model=tire)
    assert r.ok
    above_strut = (p.M + p.m1) * p.g - p.lift            # weight on the air spring
    on_tire = p.total_mass * p.g - p.lift
    stroke = brentq(lambda s: p.P0 * p.A * (p.V0 / (p.V0 - p.A * s)) ** p.gamma - above_strut,
                    0.0, p.s_max)
    if tire == 'hertz':
        deflection = brentq(lambda d: p.hertz_stiffness * d ** p.e - on_tire, 0.0, 1.0)
    else:                                                # hybrid ends on the linear law
        deflection = on_tire / p.k2
    assert r.stroke[-1] == pytest.approx(stroke, rel=1e-4)
    assert r.tire_deflection[-1] == pytest.approx(deflection, rel=1e-4)
    assert r.tire_force[-1] == pytest.approx(on_tire, rel=1e-4)


def test_flexible_converges_to_two_mass_as_rods_stiffen(baseline: GearParams) -> None:
    rigid = simulate_drop(baseline, model='two_mass', tire_model='linear')
    keys = ('peak_tire_force', 'max_stroke', 'efficiency', 'final_displacement')
    gaps = []
    for scale in (1.0, 10.0, 100.0):
        flexible = simulate_drop(baseline.replace(E_rod=baseline.E_rod * scale),
                                 model='flexible', tire_model='linear')
        gaps.append(max(abs(flexible.metrics[k] / rigid.metrics[k] - 1) for k in keys)
                    + abs(flexible.objectives[2] / rigid.objectives[2] - 1))
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] < 1e-3


def test_hybrid_switches_exactly_once_on_a_drop_without_bounce(baseline: GearParams) -> None:
    r = simulate_drop(baseline, model='flexible', tire_model='hybrid')
    assert r.ok and r.tire_deflection[1:].min() > 0      # no bounce: always in contact
    assert r.law_switches == 1
    assert np.count_nonzero(np.diff(r.tire_law)) == 1
    assert r.tire_mode_names[r.tire_mode[1]] == 'hertz'
    assert r.tire_mode_names[r.tire_mode[-1]] == 'linear'
    switch = np.argmax(np.diff(r.tire_law) != 0) + 1
    # It ends the first impact episode: after the first maximum of d, at the next minimum.
    assert r.t[np.argmax(r.tire_deflection)] < r.t[switch]
    d = r.tire_deflection
    risen = d[switch] - d[np.argmax(d):switch].min()
    assert baseline.switch_hysteresis - 1e-4 <= risen < baseline.switch_hysteresis + 5e-4
    hertz = simulate_drop(baseline, model='flexible', tire_model='hertz')
    assert hertz.law_switches == 0 and set(hertz.tire_mode[1:]) == {2}


@pytest.mark.parametrize('end, flew', [(-0.95e-3, 1.0), (-0.3e-3, 0.0)])
def test_a_flight_counts_by_its_lowest_point_inside_a_step(end: float, flew: float) -> None:
    """MODEL.md §3: a touchdown starts a new impact episode only after d <= -h. A 25.6 ms
    step of a flight can have both ends above -h and its lowest point below it (a seed-9
    random design then re-touched down on the linear law: F1 1.5 % and t_b 0.3 s off)."""
    from lg_ros.model.events import HS_CONTACT, HS_FLEW, N_HS, TIRE_HYBRID, track_episode
    from lg_ros.model.laws import I_HYST, N_PARAMS
    p = tuple(1e-3 if i == I_HYST else 0.0 for i in range(N_PARAMS))
    hs = np.zeros(N_HS)
    hs[HS_CONTACT] = 0.0
    # from -0.9 mm falling at 0.05 m/s to -0.95 mm rising: the cubic dips to about -1.2 mm;
    # from -0.2 mm at 0.01 m/s to -0.3 mm it stays above -0.4 mm
    rate = 0.05 if flew else 0.01
    track_episode(hs, -0.9e-3 if flew else -0.2e-3, -rate, end, rate, 25.6e-3, TIRE_HYBRID, p)
    assert hs[HS_FLEW] == flew


@pytest.mark.parametrize('model', MODELS)
def test_structure_matches_the_references_own_build(baseline: GearParams, model: str) -> None:
    """structure.py against the Radau reference's Gauss-integrated build of MODEL.md §2."""
    from support.radau_reference import _Linear
    from lg_ros.model.structure import initial_displacement
    p = baseline.replace(lift_factor=0.3)
    st, own = build_structure(p, model), _Linear(p, model)
    for ours, theirs in ((st.mass, own.mass), (st.damping, own.damping),
                         (st.stiffness, own.stiffness), (st.gravity, own.gravity),
                         (st.coupling, own.b), (initial_displacement(p, model), own.u_init)):
        assert np.allclose(ours, theirs, rtol=1e-12, atol=1e-12 * np.abs(theirs).max())
    rng = np.random.default_rng(1)
    u, a, fs = rng.normal(size=(st.n, 5)) * 1e-3, rng.normal(size=(st.n, 5)), rng.normal(size=5)
    ours = st.stress1_u @ u + st.stress1_a @ a + st.stress1_g[0] * fs + st.stress1_0
    assert np.allclose(ours, own.stress1(u, a, fs), rtol=1e-10)


@pytest.mark.parametrize('model', MODELS)
def test_modal_form_diagonalises_the_structure(baseline: GearParams, model: str) -> None:
    """The integrator's modes: M-orthonormal, and M, C, K all diagonal in them."""
    from lg_ros.model.structure import modal_form
    st = build_structure(baseline, model)
    form = modal_form(st)
    phi = form.shapes
    assert np.allclose(phi.T @ st.mass @ phi, np.eye(st.n), atol=1e-12)
    assert np.allclose(form.to_modal @ phi, np.eye(st.n), atol=1e-12)
    for matrix, diagonal in ((st.damping, form.damping), (st.stiffness, form.stiffness)):
        scale = max(np.abs(matrix).max(), 1.0)
        assert np.allclose(phi.T @ matrix @ phi, np.diag(diagonal), atol=1e-9 * scale)
    assert np.allclose(phi @ form.gravity, np.linalg.solve(st.mass, st.gravity))
    assert np.allclose(form.coupling, phi.T @ st.coupling)


def test_modal_form_refuses_a_non_classical_damping(baseline: GearParams) -> None:
    from dataclasses import replace
    from lg_ros.model.structure import modal_form
    st = build_structure(baseline, 'flexible')
    damping = st.damping.copy()
    damping[0, 0] += 1e3 * np.abs(damping).max()      # a dashpot on the fuselage node only
    with pytest.raises(ValueError, match='not classically damped'):
        modal_form(replace(st, damping=damping))
