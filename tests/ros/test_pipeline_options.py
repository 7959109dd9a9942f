"""`lg pipeline` settings: config/pipeline.yaml runs the paper's SCM file by default; `--quick`
takes its quick settings, and an SCM file given on top replaces either."""
from __future__ import annotations

import pytest

from lg_ros.errors import ConfigError
from lg_ros.pipeline import PipelineOptions, RestartPolicy
from support import REPO

PIPELINE = REPO / 'config' / 'pipeline.yaml'
PAPER = (REPO / 'config' / 'scm.yaml').resolve()


def test_the_default_is_the_paper_resolution_and_quick_the_inline_settings() -> None:
    default = PipelineOptions.from_config(PIPELINE)
    assert default.scm_config == PAPER and default.scm == {}
    quick = PipelineOptions.from_config(PIPELINE, quick=True)
    assert quick.scm_config is None and quick.scm['divisions'] == 3


def test_an_scm_file_replaces_the_inline_quick_settings() -> None:
    other = REPO / 'tests' / 'ros' / 'scm_quick.yaml'
    given = PipelineOptions.from_config(PIPELINE, quick=True, scm_config=other)
    assert given.scm_config == other.resolve() and given.scm == {}
    both = PipelineOptions.from_config(PIPELINE, scm_config=PAPER, scm={'levels': 0})
    assert both.scm == {'levels': 0}


def test_bad_inline_scm_settings_fail_before_any_node_starts(tmp_path) -> None:
    bad = tmp_path / 'pipeline.yaml'
    bad.write_text(PIPELINE.read_text().replace('divisions: 3', 'divisions: -3')
                   .replace('scm_config: scm.yaml', f'scm_config: {PAPER}'))
    PipelineOptions.from_config(bad)                       # the paper file is fine
    with pytest.raises(ConfigError, match='divisions'):
        PipelineOptions.from_config(bad, quick=True)


def test_restart_policy_from_the_file_and_bad_values_refused(tmp_path) -> None:
    assert PipelineOptions.from_config(PIPELINE).restart == RestartPolicy(5, 300.0, 0.5, 8.0)
    bad = tmp_path / 'pipeline.yaml'
    bad.write_text(PIPELINE.read_text().replace('scm_config: scm.yaml', f'scm_config: {PAPER}')
                   .replace('max_restarts: 5', 'max_restarts: -1'))
    with pytest.raises(ConfigError, match='max_restarts'):
        PipelineOptions.from_config(bad)
    bad.write_text(bad.read_text().replace('max_restarts: -1', 'retries: 3'))
    with pytest.raises(ConfigError, match="unknown restart key 'retries'"):
        PipelineOptions.from_config(bad)


def test_hang_timeout_from_the_file_or_the_flag_zero_for_off_and_too_short_refused() -> None:
    assert PipelineOptions.from_config(PIPELINE).hang_timeout == 10.0
    assert PipelineOptions.from_config(PIPELINE, hang_timeout=0.0).hang_timeout == 0.0
    assert PipelineOptions.from_config(PIPELINE, hang_timeout=3.0).hang_timeout == 3.0
    for bad in (2.5, -1.0, float('inf'), float('nan')):
        with pytest.raises(ConfigError, match=r'hang_timeout must be 0 \(off\) or a time >= 3 s'):
            PipelineOptions.from_config(PIPELINE, hang_timeout=bad)


def test_landing_cases_from_the_file_or_the_flag_and_bad_ones_fail_first(tmp_path) -> None:
    from lg_ros.nodes.optimiser_node import _load_cases
    cs25 = REPO / 'config' / 'cases' / 'cs25.yaml'
    assert PipelineOptions.from_config(PIPELINE).cases is None
    assert PipelineOptions.from_config(PIPELINE, cases=cs25).cases == cs25.resolve()
    config = tmp_path / 'pipeline.yaml'
    config.write_text(PIPELINE.read_text().replace("cases: ''", f"cases: {cs25}")
                      .replace('scm_config: scm.yaml', f'scm_config: {PAPER}'))
    assert PipelineOptions.from_config(config).cases == cs25.resolve()
    bad = tmp_path / 'bad.yaml'
    bad.write_text('cases:\n  a: {mass_factor: 1.0, sink_speed: 3.0, role: ultimate}\n')
    with pytest.raises(ConfigError, match='case a: role'):
        PipelineOptions.from_config(PIPELINE, cases=bad)
    # the Optimise goal: inline YAML first, else the path, else none
    assert _load_cases('', '') is None
    assert _load_cases(str(cs25), '').names == _load_cases('', cs25.read_text()).names
    with pytest.raises(ConfigError, match="goal's cases_yaml: case a: role"):
        _load_cases(str(cs25), bad.read_text())


def test_a_stop_outlasts_the_recorders_longest_drain() -> None:
    """A node is escalated to SIGTERM only after a recorder draining for all of its
    drain_timeout has closed its bag and waited for its last report to be acknowledged, in
    `lg pipeline` (stop_timeout) and in the tests."""
    import yaml
    from lg_ros.nodes.diagnostics import FINAL_REPORT_TIMEOUT
    from lg_ros.nodes.recorder_node import PARAMS
    from lg_ros.pipeline.processes import STOP_TIMEOUT
    drain = next(p.default for p in PARAMS if p.name == 'drain_timeout')
    shipped = yaml.safe_load((REPO / 'config' / 'recorder.yaml').read_text())
    assert shipped['/**']['ros__parameters']['drain_timeout'] == drain
    pipeline = yaml.safe_load((REPO / 'config' / 'pipeline.yaml').read_text())
    longest = drain + FINAL_REPORT_TIMEOUT
    assert STOP_TIMEOUT > longest and pipeline['stop_timeout'] > longest
    assert PipelineOptions().stop_timeout == STOP_TIMEOUT
