"""optimise(): batching, the cache, failed designs, determinism, checkpoints, progress."""
import dataclasses
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from lg_ros.deferred import Deferred
from lg_ros.errors import ConfigError
from lg_ros.scm import PERIODIC, SINK, optimise
from lg_ros.scm.checkpoint import read as read_checkpoint
from lg_ros.scm.pareto import dominated_by

from support import TESTS, child_pythonpath
from support.scm_problems import TwoPoints


@pytest.mark.parametrize('polish', [False, True])
def test_every_design_is_evaluated_once_and_only_in_batches(polish):
    p = TwoPoints()
    r = optimise(p, 10, levels=2, polish=polish)
    rows = np.concatenate(p.calls)
    assert len({row.tobytes() for row in rows}) == len(rows) == r.n_evaluations
    assert r.n_cache_hits > 0 and r.n_evaluated_here == r.n_evaluations and r.n_resumed == 0
    if not polish:
        # a handful of calls for ~1300 designs: centres, probes and Armijo trials per batch
        assert len(p.calls) <= 4 * len(r.history) * 2
        assert all(len(c) > 1 for c in p.calls)
    else:   # one call per lock-step stage of all walks: far fewer calls than designs
        assert len(p.calls) < r.polish.evaluations / 5


def test_result_shapes_history_and_classification():
    p = TwoPoints()
    r = optimise(p, (10, 8), levels=1)
    assert r.cells_per_level[0] == 80 and len(r.history) == len(r.levels) == 2
    assert r.history[1].divisions == (30, 24)
    lv = r.levels[0]
    assert lv.cells.size == 80 and set(np.unique(lv.kind)) <= {0, 1, 2}
    assert r.history[0].periodic == np.count_nonzero(lv.kind == PERIODIC)
    # level 1 studied exactly the children of level 0's periodic cells (plus expansions)
    assert r.history[1].cells_mapped - r.history[1].expansion_cells == 9 * r.history[0].periodic
    # the cell set is the non-dominated part of the last level's periodic centres, checked
    # pair by pair here rather than with the library's own filter
    last = r.levels[-1]
    cand = np.flatnonzero(last.kind == PERIODIC)
    F = last.centre_f[cand]
    kept = [i for i in range(len(F))
            if not any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in range(len(F)))]
    np.testing.assert_array_equal(r.cell_x, last.centre_x[cand[kept]])
    assert np.all(r.pareto_x >= p.lower) and np.all(r.pareto_x <= p.upper)


def test_levels_zero_is_the_coarse_grid_only():
    r = optimise(TwoPoints(), 10, levels=0)
    assert len(r.history) == 1 and r.history[0].divisions == (10, 10)


class FailingRegion(TwoPoints):
    """Designs with x0 in (0.35, 0.55) fail: part of the Pareto segment is infeasible."""

    def evaluate(self, X):
        F, ok = super().evaluate(X)
        bad = (X[:, 0] > 0.35) & (X[:, 0] < 0.55)
        F[bad] = np.nan
        return F, ok & ~bad


def test_failed_designs_are_never_pareto_points():
    p = FailingRegion()
    r = optimise(p, 10, levels=1)
    assert len(r.pareto_x) > 0
    assert not np.any((r.pareto_x[:, 0] > 0.35) & (r.pareto_x[:, 0] < 0.55))
    assert np.all(np.isfinite(r.pareto_f))
    # cells whose centre failed map to the sink
    lv = r.levels[0]
    failed = ~lv.centre_ok
    assert failed.any() and np.all(lv.image[failed] == SINK)


def test_two_runs_are_identical():
    a = optimise(TwoPoints(a=(0.1, 0.2, 0.3), b=(0.9, 0.6, 0.7)), 8, levels=1)
    b = optimise(TwoPoints(a=(0.1, 0.2, 0.3), b=(0.9, 0.6, 0.7)), 8, levels=1)
    assert np.array_equal(a.pareto_x, b.pareto_x) and np.array_equal(a.pareto_f, b.pareto_f)
    assert a.n_evaluations == b.n_evaluations and a.n_cache_hits == b.n_cache_hits


def test_batch_size_does_not_change_the_answer():
    a = optimise(TwoPoints(), 10, levels=1, batch_size=7)
    b = optimise(TwoPoints(), 10, levels=1, batch_size=5000)
    assert np.array_equal(a.pareto_x, b.pareto_x) and a.n_evaluations == b.n_evaluations


def test_progress_reports_every_batch():
    everything = []
    optimise(TwoPoints(), 10, levels=1, batch_size=16, progress=everything.append)
    seen = [s for s in everything if s.stage == 'map']
    polish = [s for s in everything if s.stage == 'polish']
    assert polish and everything[-len(polish):] == polish       # the polish comes last
    assert all(s.level == 1 and s.cells_done <= s.cells_total for s in polish)
    assert [s.cells_done for s in polish] == sorted(s.cells_done for s in polish)
    assert seen[0].level == 0 and seen[0].cells_done == 0 and seen[0].cells_total == 100
    assert seen[1].cells_done == 16 and seen[0].n_levels == 2
    assert [s.cells_done for s in seen if s.level == 1][0] == 0
    assert [s.cells_done for s in seen if s.level == 0][-1] == 100
    assert seen[-1].level == 1 and seen[-1].cells_done == seen[-1].cells_total
    evals = [s.evaluations for s in seen]
    assert evals == sorted(evals) and evals[-1] > 0


def test_checkpoint_resume_in_process_and_refusal(tmp_path):
    ck = tmp_path / 'run.ckpt'
    first = optimise(TwoPoints(), 10, levels=1, checkpoint=str(ck))
    assert ck.exists() and not (tmp_path / 'run.ckpt.tmp').exists()
    p = TwoPoints()
    again = optimise(p, 10, levels=1, checkpoint=str(ck))
    assert p.calls == [] and again.n_resumed == first.n_evaluations
    assert np.array_equal(again.pareto_x, first.pareto_x)
    assert again.n_cache_hits == first.n_cache_hits
    with pytest.raises(ConfigError, match='different settings'):
        optimise(TwoPoints(), 10, levels=2, checkpoint=str(ck))
    with pytest.raises(ConfigError, match='different settings'):
        optimise(TwoPoints(a=(0.1, 0.1)), 10, levels=1, checkpoint=str(ck))
    (tmp_path / 'junk.npz').write_bytes(b'not a checkpoint')
    with pytest.raises(ConfigError, match='not a readable'):
        optimise(TwoPoints(), 10, checkpoint=str(tmp_path / 'junk.npz'))


def _batches(log: Path) -> list[set[bytes]]:
    out = []
    for line in log.read_text().splitlines():
        if line.strip():
            v = np.array([float.fromhex(t) for t in line.split()]).reshape(-1, 3)
            out.append({row.tobytes() for row in v})
    return out


class Interrupted(Exception):
    pass


class DiesAfter(TwoPoints):
    """TwoPoints whose process "dies" in its n-th batch, after n - 1 were checkpointed."""

    def __init__(self, n_batches: int) -> None:
        super().__init__()
        self.left = n_batches

    def evaluate(self, X):
        self.left -= 1
        if self.left < 0:
            raise Interrupted
        return super().evaluate(X)


@pytest.mark.parametrize('batches_before_kill', [1, 4, 9])
def test_a_resumed_run_counts_evaluations_and_hits_like_an_undisturbed_one(
        tmp_path, batches_before_kill):
    def counts(problem, checkpoint=None):
        seen = []
        result = optimise(problem, 10, levels=1, batch_size=16, checkpoint=checkpoint,
                          progress=lambda s: seen.append((s.evaluations, s.cache_hits)))
        return result, seen

    reference, expected = counts(TwoPoints())
    ck = tmp_path / 'run.ckpt'
    with pytest.raises(Interrupted):
        counts(DiesAfter(batches_before_kill), str(ck))
    saved = len(read_checkpoint(ck).X)
    p = DiesAfter(10 ** 9)                   # the same problem type: the checkpoint fits
    resumed, seen = counts(p, str(ck))
    # every progress report of the replay equals the undisturbed run's at the same step
    assert seen == expected and min(h for _, h in seen) >= 0
    assert (resumed.n_evaluations, resumed.n_cache_hits) == (reference.n_evaluations,
                                                             reference.n_cache_hits)
    assert [h.evaluations for h in resumed.history] == [h.evaluations for h in reference.history]
    assert resumed.n_resumed == saved and resumed.n_evaluated_here == reference.n_evaluations - saved
    # the batch the kill interrupted is the first one simulated again
    assert resumed.n_in_flight == len(p.calls[0]) > 0 and reference.n_in_flight == 0


class InBackground:
    """A problem that also evaluates in the background (`Problem.submit`): the work waits
    for `result()`, as a remote simulator's answers come later."""

    def __init__(self, *args) -> None:
        super().__init__(*args)
        self.submitted: list[np.ndarray] = []

    def submit(self, X):
        X = np.array(X)
        self.submitted.append(X)
        return Deferred(lambda: self.evaluate(X))


class Submitting(InBackground, TwoPoints):
    pass


def _without_times(reports):
    return [dataclasses.replace(r, elapsed=0.0) for r in reports]


def test_prefetching_changes_when_designs_are_asked_for_and_nothing_else():
    plain, early = TwoPoints(), Submitting()
    seen_plain, seen_early = [], []
    a = optimise(plain, 10, levels=1, batch_size=16, progress=seen_plain.append)
    b = optimise(early, 10, levels=1, batch_size=16, progress=seen_early.append)
    # every level but its last batch prefetches the next batch's centres
    assert len(early.submitted) >= 5
    centres = {row.tobytes() for lv in b.levels for row in lv.centre_x}
    assert all(row.tobytes() in centres for X in early.submitted for row in X)
    evaluated = [row.tobytes() for X in early.calls for row in X]
    assert len(set(evaluated)) == len(evaluated) == b.n_evaluations
    assert set(evaluated) == {row.tobytes() for X in plain.calls for row in X}
    assert np.array_equal(a.pareto_x, b.pareto_x) and np.array_equal(a.pareto_f, b.pareto_f)
    assert (a.n_evaluations, a.n_cache_hits) == (b.n_evaluations, b.n_cache_hits)
    assert _without_times(seen_plain) == _without_times(seen_early)
    assert ([dataclasses.replace(h, wall_time=0.0) for h in a.history]
            == [dataclasses.replace(h, wall_time=0.0) for h in b.history])


class SubmittingDiesAfter(InBackground, DiesAfter):
    """DiesAfter with a prefetch perhaps in flight when it dies."""


@pytest.mark.parametrize('batches_before_kill', [2, 5])
def test_a_prefetching_run_resumes_to_the_same_answer(tmp_path, batches_before_kill):
    reference = optimise(TwoPoints(), 10, levels=1, batch_size=16)
    ck = tmp_path / 'run.ckpt'
    with pytest.raises(Interrupted):
        optimise(SubmittingDiesAfter(batches_before_kill), 10, levels=1, batch_size=16,
                 checkpoint=str(ck))
    resumed = optimise(SubmittingDiesAfter(10 ** 9), 10, levels=1, batch_size=16,
                       checkpoint=str(ck))   # the same problem type: the checkpoint fits
    assert resumed.n_resumed > 0
    assert np.array_equal(resumed.pareto_x, reference.pareto_x)
    assert (resumed.n_evaluations, resumed.n_cache_hits) == (reference.n_evaluations,
                                                             reference.n_cache_hits)


@pytest.mark.parametrize('kill_after_level1_lines', [0, 3])
def test_sigkill_mid_level_then_resume_gives_the_same_set(tmp_path, kill_after_level1_lines):
    ck, log1, log2 = tmp_path / 'ck.ckpt', tmp_path / 'log1.txt', tmp_path / 'log2.txt'
    env = dict(os.environ, PYTHONPATH=child_pythonpath())
    driver = [sys.executable, str(TESTS / 'support' / 'resume_driver.py'), str(ck)]
    proc = subprocess.Popen(driver + [str(log1), str(tmp_path / 'r1.npz')], env=env,
                            stdout=subprocess.PIPE, text=True)
    seen = 0
    deadline = time.monotonic() + 120
    for line in proc.stdout:                       # kill once level 1 is under way
        if line.startswith('level 1'):
            seen += 1
            if seen > kill_after_level1_lines:
                break
        assert time.monotonic() < deadline
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL and not (tmp_path / 'r1.npz').exists()
    checkpointed = {row.tobytes() for row in read_checkpoint(ck).X}
    first = _batches(log1)
    assert checkpointed and checkpointed <= set().union(*first)

    subprocess.run(driver + [str(log2), str(tmp_path / 'r2.npz')], env=env, check=True,
                   stdout=subprocess.DEVNULL, timeout=300)
    resumed = np.load(tmp_path / 'r2.npz')
    from support.resume_driver import SETTINGS
    reference = optimise(TwoPoints(a=(0.2, 0.3, 0.4), b=(0.8, 0.7, 0.5)), **SETTINGS)
    assert np.array_equal(resumed['pareto_x'], reference.pareto_x)
    assert np.array_equal(resumed['pareto_f'], reference.pareto_f)
    assert int(resumed['n_evaluations']) == reference.n_evaluations
    assert int(resumed['n_cache_hits']) == reference.n_cache_hits
    second = set().union(*_batches(log2))
    # nothing checkpointed is evaluated again; the resumed run does exactly the rest
    assert not (second & checkpointed)
    assert len(second) + len(checkpointed) == reference.n_evaluations
    # the only designs evaluated twice are those of the batch in flight at the kill
    in_flight = set().union(*first) - checkpointed
    assert in_flight <= first[-1]
    assert second & set().union(*first) == in_flight


def test_a_run_killed_in_the_polish_resumes_exactly(tmp_path):
    reference_problem, stages = TwoPoints(), []
    reference = optimise(reference_problem, 10, levels=1, batch_size=16,
                         progress=lambda s: stages.append((s.stage, len(reference_problem.calls))))
    mapping_batches = max(n for stage, n in stages if stage == 'map')
    assert len(reference_problem.calls) > mapping_batches + 3     # the polish has batches
    ck = tmp_path / 'run.ckpt'
    with pytest.raises(Interrupted):
        optimise(DiesAfter(mapping_batches + 3), 10, levels=1, batch_size=16,
                 checkpoint=str(ck))
    resumed = optimise(DiesAfter(10 ** 9), 10, levels=1, batch_size=16, checkpoint=str(ck))
    assert np.array_equal(resumed.pareto_x, reference.pareto_x)
    assert np.array_equal(resumed.pareto_f, reference.pareto_f)
    assert (resumed.n_evaluations, resumed.n_cache_hits) == (reference.n_evaluations,
                                                             reference.n_cache_hits)
    assert resumed.polish == dataclasses.replace(reference.polish,
                                                 wall_time=resumed.polish.wall_time)


def test_polish_refines_the_cell_set_within_its_budget():
    p = TwoPoints()
    off = optimise(p, 10, levels=1, polish=False)
    assert off.polish is None
    assert np.array_equal(off.pareto_x, off.cell_x) and np.array_equal(off.pareto_f, off.cell_f)
    on = optimise(TwoPoints(), 10, levels=1)
    np.testing.assert_array_equal(on.cell_x, off.cell_x)        # the paper's set is kept
    assert on.n_evaluations == off.n_evaluations + on.polish.evaluations
    assert on.polish.evaluations <= on.polish.budget == off.n_evaluations   # the default
    # the Pareto set is the segment ab: the polished points lie on it, the centres do not
    u = (p.b - p.a) / np.linalg.norm(p.b - p.a)

    def off_segment(X):
        d = X - p.a
        return np.linalg.norm(d - np.outer(d @ u, u), axis=1)
    near, far = off_segment(on.pareto_x), off_segment(off.cell_x)
    assert np.median(near) < np.median(far) / 3
    assert len(on.pareto_x) > 5 * len(off.cell_x)
    # without exploration every polished point is at most as far off as the worst centre;
    # exploration may add non-dominated designs where the front is still sparse
    local = optimise(TwoPoints(), 10, levels=1, polish_explore=0.0)
    assert local.polish.explored == 0 < on.polish.explored
    assert off_segment(local.pareto_x).max() <= far.max()
    assert np.all((on.pareto_x >= 0) & (on.pareto_x <= 1))
    small = optimise(TwoPoints(), 10, levels=1, polish_budget=100)
    assert small.polish.evaluations <= 100 == small.polish.budget
    with pytest.raises(ValueError, match='polish'):
        optimise(TwoPoints(), 10, polish_fd_step=1.5)
    with pytest.raises(ValueError, match='polish_explore'):
        optimise(TwoPoints(), 10, polish_explore=0.5)


class HiddenWell:
    """ZDT1-like, f1 = x1, f2 = g (1 - sqrt(x1)), with g = 1 + x2 except in a band of x2
    narrower than a cell (no cell centre of a 30-cell grid inside) where g = 0.5: the
    Pareto set is the band, which the cell map cannot see and descent cannot reach."""

    lower, upper = np.zeros(2), np.ones(2)
    band = (0.625, 0.645)

    def evaluate(self, X):
        inside = (X[:, 1] > self.band[0]) & (X[:, 1] < self.band[1])
        g = np.where(inside, 0.5, 1.0 + X[:, 1])
        return np.c_[X[:, 0], g * (1.0 - np.sqrt(X[:, 0]))], np.ones(len(X), bool)


def test_exploration_finds_a_better_region_smaller_than_a_cell():
    well = HiddenWell()
    local = optimise(well, 10, levels=1, polish_explore=0.0)
    explored = optimise(well, 10, levels=1)
    in_band = lambda X: (X[:, 1] > well.band[0]) & (X[:, 1] < well.band[1])  # noqa: E731
    assert not in_band(local.pareto_x).any()      # the cells and descent stay at x2 = 0
    found = explored.pareto_f[in_band(explored.pareto_x)]
    assert len(found)                             # ... exploration lands in the band
    assert dominated_by(found, local.pareto_f).any()   # ... and beats part of that front
    assert explored.n_evaluations == local.n_evaluations     # for the same budget
