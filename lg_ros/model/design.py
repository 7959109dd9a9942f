"""The design variables q = [P0, A0, k2, c2] and the Table-3 box (MODEL.md §7).

One definition for the optimiser, the ROS nodes and the CLI.
"""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from lg_ros.errors import DesignError

DESIGN_NAMES: tuple[str, str, str, str] = ('P0', 'A0', 'k2', 'c2')
DESIGN_UNITS: tuple[str, str, str, str] = ('Pa', 'm^2', 'N/m', 'N*s/m')
DESIGN_LOWER = np.array([1e6, 5e-4, 1e6, 2e4])     # Table 3
DESIGN_UPPER = np.array([5e6, 1e-3, 5e6, 5e4])     # Table 3
DESIGN_V0 = 6.5e-3                                  # m^3, V0 during optimisation (Table 3)
PAPER_OPTIMUM = np.array([1.13e6, 5.17e-4, 1.13e6, 2.7e4])  # the paper's selected knee point
for _a in (DESIGN_LOWER, DESIGN_UPPER, PAPER_OPTIMUM):
    _a.setflags(write=False)


def _design_error(row: Any, lower: np.ndarray | None, upper: np.ndarray | None) -> str:
    try:
        values = np.asarray(row, dtype=float)
    except (TypeError, ValueError):
        return f'design {row!r} is not a list of 4 numbers'
    if values.shape != (4,):
        return f'design must have 4 values (P0, A0, k2, c2), got shape {values.shape}'
    for name, value in zip(DESIGN_NAMES, values):
        if not math.isfinite(value):
            return f'{name} = {value} is not finite'
        if value <= 0:
            return f'{name} = {value:g} must be positive'
    if lower is not None and upper is not None:
        for name, unit, value, lo, hi in zip(DESIGN_NAMES, DESIGN_UNITS, values, lower, upper):
            if not lo <= value <= hi:
                return f'{name} = {value:g} {unit} is outside [{lo:g}, {hi:g}]'
    return ''


def validate_designs(designs: Any, lower: Sequence[float] | None = None,
                     upper: Sequence[float] | None = None, *, bounded: bool = True) -> list[str]:
    """One error string per design ('' when fine): shape, NaN/inf, non-positive, bounds.

    `lower`/`upper` default to the Table-3 box; `bounded=False` checks only that each design
    is four finite positive numbers (what a drop needs to be physical).
    """
    if bounded:
        lower = DESIGN_LOWER if lower is None else np.asarray(lower, dtype=float)
        upper = DESIGN_UPPER if upper is None else np.asarray(upper, dtype=float)
    else:
        lower = upper = None
    if isinstance(designs, np.ndarray) and designs.dtype == object:
        designs = list(designs)
    if isinstance(designs, np.ndarray) and designs.ndim == 1 and designs.size == 4:
        rows: Sequence[Any] = [designs]
    elif isinstance(designs, np.ndarray) and designs.ndim == 2:
        if designs.shape[1] == 4 and designs.dtype.kind in 'fiu':
            return _numeric_errors(designs, lower, upper)
        rows = list(designs)
    elif isinstance(designs, np.ndarray):
        return [f'designs must be a (B, 4) array, got shape {designs.shape}']
    else:
        try:
            rows = list(designs)
        except TypeError:
            return [f'designs must be a (B, 4) array, got {type(designs).__name__}']
    return [_design_error(row, lower, upper) for row in rows]


def _numeric_errors(designs: np.ndarray, lower, upper) -> list[str]:
    """validate_designs of a numeric (B, 4) array: the rows are checked at once, and only
    the failing ones one by one for their message (an SCM batch is thousands of rows)."""
    values = designs.astype(float, copy=False)
    with np.errstate(invalid='ignore'):
        fine = np.isfinite(values) & (values > 0)
        if lower is not None and upper is not None:
            fine &= (values >= lower) & (values <= upper)
    errors = [''] * len(values)
    for i in np.flatnonzero(~fine.all(axis=1)):
        errors[i] = _design_error(values[i], lower, upper)
    return errors


def check_design(design: Any, lower: Sequence[float] | None = None,
                 upper: Sequence[float] | None = None, *, bounded: bool = False) -> np.ndarray:
    """One design as a float array (4,), or DesignError with the reason."""
    error = _design_error(design, None, None)
    if not error and bounded:
        error = validate_designs([design], lower, upper)[0]
    if error:
        raise DesignError(error)
    return np.asarray(design, dtype=float)


def draw_designs(count: int, rng: np.random.Generator | int,
                 lower: Sequence[float] = DESIGN_LOWER,
                 upper: Sequence[float] = DESIGN_UPPER) -> np.ndarray:
    """count designs (count, 4) drawn uniformly from the box [lower, upper] (by default
    Table 3's), from rng or from a Generator seeded with it. Every random design of the
    benches and tests comes from here, so one seed names the same designs in all of them."""
    if not isinstance(rng, np.random.Generator):
        rng = np.random.default_rng(rng)
    low = np.asarray(lower, dtype=float)
    return low + rng.random((count, 4)) * (np.asarray(upper, dtype=float) - low)


def parse_design(text: str) -> np.ndarray:
    """'P0,A0,k2,c2' (as typed on a command line) -> design array, or DesignError."""
    parts = [p.strip() for p in text.split(',')]
    if len(parts) != 4:
        raise DesignError(f'--design needs 4 comma-separated values P0,A0,k2,c2, got {text!r}')
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise DesignError(f'--design values must be numbers, got {text!r}') from None
    return check_design(values)
