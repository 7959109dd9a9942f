"""t_b where it is undecided (MODEL.md §6): the band margin and the crossing's shift that ask
for a refinement, and the refinement itself against the Radau reference."""
from __future__ import annotations

import math

import numpy as np
import pytest

from lg_ros.model import drop as drop_api
from lg_ros.model import evaluate_designs, integrator, simulate_drop
from lg_ros.model.settling import settling_margin, settling_shift

from support.accuracy_cases import GUARD, REFERENCE_RTOL, random_designs
from support.radau_reference import reference_drop

BAND = 0.02          # settle band fraction; the signals below settle at u0 = 1, band 0.02
JUMP = 5             # samples


def _drop(*bumps: tuple[float, float]) -> np.ndarray:
    """u0 sampled every 1 ms for 5 s: 1 + 0.05 (out of the band) until 1 s, then 1 plus
    smooth bumps of (height, centre s), 50 ms wide."""
    t = np.arange(5001) * 1e-3
    u0 = 1.0 + np.where(t < 1.0, 0.05, 0.0)
    for height, centre in bumps:
        u0 += height * np.exp(-((t - centre) / 0.05) ** 2)
    u0[-1] = 1.0
    return u0


def test_a_late_peak_just_inside_the_band_is_the_margin() -> None:
    margin = settling_margin(_drop((0.0195, 3.0)), BAND, JUMP)
    assert math.isclose(margin, 0.0005, rel_tol=1e-3)


def test_a_last_excursion_just_outside_the_band_is_the_margin() -> None:
    margin = settling_margin(_drop((0.0203, 3.0)), BAND, JUMP)
    assert math.isclose(margin, 0.0003, rel_tol=1e-3)


def test_a_clear_settling_has_a_wide_margin() -> None:
    # t_b at 1 s, the later bump well inside: the bump's distance, not the 0.05 excursion's
    assert math.isclose(settling_margin(_drop((0.01, 3.0)), BAND, JUMP), 0.01,
                        rel_tol=1e-3)
    assert settling_margin(np.ones(5001), BAND, JUMP) == math.inf


def test_peaks_that_would_move_t_b_a_few_samples_do_not_count() -> None:
    # a wiggle 3 samples after the crossing moves t_b by 3 ms at most if it crosses, so the
    # margin is the excursion's (0.05 - 0.02)
    u0 = _drop()
    u0[1003] = 1.0 + 0.0199
    u0[1002] = u0[1004] = 1.0 + 0.019
    assert math.isclose(settling_margin(u0, BAND, JUMP), 0.03, rel_tol=1e-6)
    assert math.isclose(settling_margin(u0, BAND, 0), 0.0001, rel_tol=1e-6)


def _swing() -> np.ndarray:
    """u0 sampled every 1 ms for 5 s, settling at 1 (band 0.02): a deviation of 0.2 that
    falls linearly to 0 at 4 s, crossing the band edge at 3.6 s with a slope of 0.05 /s."""
    t = np.arange(5001) * 1e-3
    return 1.0 + 0.2 * np.clip(1.0 - t / 4.0, 0.0, None)


def test_an_error_inside_the_band_moves_the_crossing_by_itself_over_the_slope() -> None:
    errors = np.zeros(5001)
    errors[4500] = 1e-5
    assert math.isclose(settling_shift(_swing(), errors, 1e-3, BAND), 1e-5 / 0.05,
                        rel_tol=1e-6)


def test_an_error_made_on_a_larger_swing_counts_as_much_less_as_the_swing_is_larger() -> None:
    # at 1 s the deviation ahead is at most 0.15, 7.5 times the band
    errors = np.zeros(5001)
    errors[1000] = 1e-5
    assert math.isclose(settling_shift(_swing(), errors, 1e-3, BAND),
                        1e-5 * (0.02 / 0.15) / 0.05, rel_tol=1e-6)
    assert settling_shift(np.ones(5001), errors, 1e-3, BAND) == 0.0


@pytest.mark.parametrize('seed, index, tire', [
    # Its late swings peak within 1 % of the band edge: at the step tolerance alone t_b came
    # out 0.24 s late, a swing later than the reference's.
    (2026, 13, 'hertz'),
    # Its last crossing of the band edge is shallow (2.8e-4 m/s), with no peak near the edge:
    # at the step tolerance alone t_b came out 6.3 ms late, past the 5 ms guard.
    (8, 17, 'hybrid')], ids=['peak-at-the-edge', 'shallow-crossing'])
def test_an_undecided_settling_time_is_refined_to_the_reference(baseline, seed, index,
                                                                tire) -> None:
    name, params, design = random_designs(baseline, index + 1, seed)[index]
    metrics = np.empty((1, integrator.N_METRICS))
    status = np.empty(1, dtype=np.int64)
    drop_api._run_batch(params, 'two_mass', design[None], tire, metrics, status)
    assert status[0] == integrator.OK and metrics[0, integrator.M_REFINED] >= 1

    ev = evaluate_designs(params, [design], 'two_mass', tire)
    ref = reference_drop(params, design, 'two_mass', tire, REFERENCE_RTOL)
    assert abs(ev.metrics['settling_time'][0] - ref.objectives[3]) <= GUARD['settling_time']
    r = simulate_drop(params, design, 'two_mass', tire)
    assert np.array_equal(r.objectives, ev.objectives[0])
    assert all(np.array_equal(r.metrics[k], ev.metrics[k][0], equal_nan=True) for k in r.metrics)
