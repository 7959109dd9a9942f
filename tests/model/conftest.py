"""Shared gear fixtures for the model tests."""
from __future__ import annotations

import pytest

from lg_ros.model import DESIGN_V0, GearParams, load_gear_params


@pytest.fixture(scope='session')
def baseline() -> GearParams:
    """The packaged config/gear.yaml (Table 1, completed)."""
    return load_gear_params()


@pytest.fixture(scope='session')
def box_gear(baseline: GearParams) -> GearParams:
    """The gear of the optimisation: V0 = 6.5e-3 m^3 (Table 3)."""
    return baseline.replace(V0=DESIGN_V0)

