"""The append-only checkpoint file: one record per batch, torn and corrupt tails."""
from __future__ import annotations

import numpy as np
import pytest

from lg_ros.errors import ConfigError
from lg_ros.scm import optimise
from lg_ros.scm.checkpoint import Checkpoint, read

from support.scm_problems import TwoPoints

SETTINGS = dict(divisions=10, levels=1, batch_size=16)


def _run(tmp_path, problem=None):
    problem = TwoPoints() if problem is None else problem
    path = tmp_path / 'run.ckpt'
    return problem, path, optimise(problem, checkpoint=str(path), **SETTINGS)


def test_every_batch_appends_its_own_rows_in_evaluation_order(tmp_path) -> None:
    problem, path, result = _run(tmp_path)
    contents = read(path)
    evaluated = np.concatenate(problem.calls)
    assert len(problem.calls) > 3
    assert np.array_equal(contents.X, evaluated) and len(contents.X) == result.n_evaluations
    assert contents.ok.all() and contents.level == 2     # levels 0 and 1, then the polish
    # one record per batch: the file holds each design once, not a rewrite per batch
    row_bytes = 8 * (2 + 2) + 1
    assert path.stat().st_size == 84 + len(problem.calls) * 20 + len(evaluated) * row_bytes


def test_a_torn_last_record_is_dropped_and_cut_off_by_the_next_run(tmp_path) -> None:
    problem, path, reference = _run(tmp_path)
    whole = path.read_bytes()
    last_batch = len(problem.calls[-1])
    path.write_bytes(whole[:-7])                    # killed while appending the last batch
    torn = read(path)
    assert len(torn.X) == reference.n_evaluations - last_batch
    again = TwoPoints()
    resumed = optimise(again, checkpoint=str(path), **SETTINGS)
    assert [len(c) for c in again.calls] == [last_batch]   # only the batch in flight
    assert np.array_equal(resumed.pareto_x, reference.pareto_x)
    assert path.read_bytes() == whole


def test_a_corrupt_record_ends_what_is_read(tmp_path) -> None:
    problem, path, _ = _run(tmp_path)
    data = bytearray(path.read_bytes())
    second = 84 + 20 + len(problem.calls[0]) * 33      # the second record's header
    data[second + 20 + 5] ^= 0x40                      # one bit of its first design
    path.write_bytes(bytes(data))
    assert np.array_equal(read(path).X, problem.calls[0])


def test_another_runs_file_and_other_files_are_refused(tmp_path) -> None:
    _, path, _ = _run(tmp_path)
    with pytest.raises(ConfigError, match='different settings'):
        Checkpoint(path, 'f' * 64).load()
    np.savez(tmp_path / 'format1.npz', X=np.zeros((50, 4)), F=np.zeros((50, 4)))
    with pytest.raises(ConfigError, match='format unknown, this version reads 2'):
        read(tmp_path / 'format1.npz')             # the npz checkpoints of format 1
    for junk in (b'', path.read_bytes()[:50]):
        (tmp_path / 'junk').write_bytes(junk)
        with pytest.raises(ConfigError, match='not a readable SCM checkpoint'):
            read(tmp_path / 'junk')
