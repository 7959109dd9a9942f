"""Fault and fuzz tests: `pipeline` starts `lg pipeline` runs (support.lg_pipeline)."""
from __future__ import annotations

import pytest

from support.lg_pipeline import RUN, SCM, Pipeline


@pytest.fixture
def pipeline(tmp_path):
    """pipeline(*args, run_name=..., scm_yaml=..., **pipeline.yaml settings) -> Pipeline,
    interrupted at teardown if it still runs."""
    started: list[Pipeline] = []

    def start(*args, run_name: str = RUN, scm_yaml: str = SCM, cpus: set[int] | None = None,
              **settings) -> Pipeline:
        started.append(Pipeline(tmp_path, run_name, *args, scm_yaml=scm_yaml, cpus=cpus,
                                **settings))
        return started[-1]

    yield start
    for p in started:
        p.close()

