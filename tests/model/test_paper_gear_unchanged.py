"""The paper gear stays bit for bit (issue 25): MODEL.md §12's defaults give back §3, so the
108 acceptance drops and the paper-resolution Pareto set are those recorded in
tests/model/data/paper_gear_golden.json (support.paper_goldens says when they may change)."""
from __future__ import annotations

import pytest

from support import paper_goldens

pytestmark = pytest.mark.heavy

GOLDEN = paper_goldens.load()
SAME_CPU = GOLDEN['cpu'] == paper_goldens.cpu()
# On another CPU the modal passes sum in another order (AVX-512 against AVX2 lanes), and the
# rods' kHz ringing carries those last bits into the flexible model's peak acceleration:
# 2.4e-9 relative between znver4 and znver3 on corner13++-+ flexible linear, all else under
# 1e-9. 1e-7 is forty times that, and far below what a change of a law or of the step
# control moves a drop by.
OTHER_CPU_RELATIVE = 1e-7


def test_the_108_acceptance_drops_are_unchanged() -> None:
    now = paper_goldens.acceptance_drops()
    assert set(now) == set(GOLDEN['drops'])
    for case, values in GOLDEN['drops'].items():
        if SAME_CPU:
            assert now[case] == values, case
        else:
            assert [float.fromhex(v) for v in now[case]] == pytest.approx(
                [float.fromhex(v) for v in values], rel=OTHER_CPU_RELATIVE, nan_ok=True), case


@pytest.mark.skipif(not SAME_CPU, reason='the golden Pareto set is that of another CPU: a '
                    'cell on an edge may go the other way (support.paper_goldens)')
@pytest.mark.timeout(1500)
def test_the_paper_pareto_set_is_unchanged() -> None:
    assert paper_goldens.paper_pareto_set() == GOLDEN['pareto']
