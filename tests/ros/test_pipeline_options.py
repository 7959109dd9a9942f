"""`lg pipeline` settings: an SCM file given on top of config/pipeline.yaml is the SCM run."""
from __future__ import annotations

from pathlib import Path

import pytest

from lg_ros.cli.pipeline import PipelineOptions
from lg_ros.errors import ConfigError

REPO = Path(__file__).resolve().parents[2]
PIPELINE = REPO / 'config' / 'pipeline.yaml'


def test_an_scm_file_replaces_the_inline_quick_settings() -> None:
    default = PipelineOptions.from_config(PIPELINE)
    assert default.scm_config is None and default.scm['divisions'] == 3
    paper = PipelineOptions.from_config(PIPELINE, scm_config=REPO / 'config' / 'scm.yaml')
    assert paper.scm_config == (REPO / 'config' / 'scm.yaml').resolve() and paper.scm == {}
    both = PipelineOptions.from_config(PIPELINE, scm_config=REPO / 'config' / 'scm.yaml',
                                       scm={'levels': 0})
    assert both.scm == {'levels': 0}


def test_bad_inline_scm_settings_fail_before_any_node_starts(tmp_path) -> None:
    bad = tmp_path / 'pipeline.yaml'
    bad.write_text(PIPELINE.read_text().replace('divisions: 3', 'divisions: -3'))
    with pytest.raises(ConfigError, match='divisions'):
        PipelineOptions.from_config(bad)
