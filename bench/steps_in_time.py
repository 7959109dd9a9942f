"""Where in simulated time a drop's steps fall, and what stopping a drop early could save.

The same 512 random Table-3 designs as bench_drops.py, for flexible + hybrid and two_mass +
linear. Each drop's first pass (integrator.integrate_pass, no t_b refinement) is
integrated to a series of end times T; its accepted steps up to T are the steps of the
full drop up to T (only its last step is cut to land on T). The table gives the mean steps
before each T and the share of drops already settled (t_b <= T).

The last lines bound what stopping a drop early could give: no stop can come before t_b,
since t_b is the last time u0 leaves its band. Stopping every drop at its own t_b (or a
margin after it) with the steps it took until then is the most an early stop could give,
before the cost of proving that the stop is safe. The refinements (drops integrated again
for t_b) are counted apart: a stopped drop would stop in them too.

    .venv/bin/python bench/steps_in_time.py [--designs 512] [--seed 0]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / 'bench')]   # this checkout's lg_ros; bench/

from loadavg import load_tag  # noqa: E402  (bench/)

CASES = (('flexible', 'hybrid'), ('two_mass', 'linear'))
END_TIMES = (0.1, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0)
STOP_MARGINS = (0.0, 0.5, 1.0)     # s after t_b


class FirstPass:
    """The first pass of one design's drop to any end time (integrator.integrate_pass)."""

    def __init__(self, params, model: str, tire: str, design: np.ndarray) -> None:
        from lg_ros.model import drop as drop_api
        from lg_ros.model import integrator as core
        from lg_ros.model.packing import compiled_gear, design_rows
        self.core, self.drop_api = core, drop_api
        self.gear = compiled_gear(params, model, drop_api.step_ladder()).gear
        self.row = design_rows(params, design[None, :])[0]
        self.u_init = np.zeros(self.gear[core.G_MODAL].shape[1])
        self.u_init[:4 if self.u_init.size == 8 else 1] = -design[0] * params.A / params.k_stop
        self.tire = drop_api._TIRE_CODES[tire]

    def steps(self, tf: float) -> tuple[int, np.ndarray]:
        """(status, metrics) of the first pass to tf."""
        core, api = self.core, self.drop_api
        metrics = np.empty(core.N_METRICS)
        u0_hist = np.empty((2, int(round(tf / api.STEP)) + 1))
        status = core.integrate_pass(self.gear, self.u_init, self.row, self.tire, tf, api.STEP,
                                     api.TOL_DISPLACEMENT, api.TOL_VELOCITY, True, 0,
                                     np.empty((0, 0)), metrics, u0_hist)
        return status, metrics


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--designs', type=int, default=512)
    parser.add_argument('--seed', type=int, default=0)
    args = parser.parse_args()

    from lg_ros.model import DESIGN_V0, draw_designs, load_gear_params
    from lg_ros.model import drop as drop_api
    from lg_ros.model import integrator as core
    params = load_gear_params().replace(V0=DESIGN_V0)
    designs = draw_designs(args.designs, args.seed)
    print(f'{args.designs} random Table-3 designs (seed {args.seed}), Tf = {params.Tf:g} s, '
          f'first passes only {load_tag()}')
    for model, tire in CASES:
        full = np.empty((args.designs, core.N_METRICS))
        status = np.empty(args.designs, dtype=np.int64)
        drop_api._run_batch(params, model, designs, tire, full, status)
        ok = status == core.OK
        drops = [FirstPass(params, model, tire, d) for d in designs[ok]]
        settling = full[ok, core.M_SETTLING]
        by_time = np.array([[d.steps(t)[1][core.M_STEPS] for t in END_TIMES] for d in drops])
        first = by_time[:, -1]
        once = full[ok, core.M_REFINED] == 0
        if not np.array_equal(first[once], full[ok, core.M_STEPS][once]):
            sys.exit('steps_in_time: the first passes do not reproduce the batch\'s steps')
        print(f'\n{model} + {tire}: {ok.sum()} good drops, {first.mean():.0f} steps per first '
              f'pass, {full[ok, core.M_STEPS].mean():.0f} with the refinements '
              f'({np.mean(full[ok, core.M_REFINED] > 0):.1%} of the drops integrated again) '
              f'{load_tag()}')
        print('| T [s] | steps before T (mean) | share of the first pass | drops settled by T |')
        print('|---:|---:|---:|---:|')
        for j, t in enumerate(END_TIMES):
            print(f'| {t:g} | {by_time[:, j].mean():.0f} | {by_time[:, j].sum() / first.sum():.1%}'
                  f' | {np.mean(settling <= t):.1%} |')
        for margin in STOP_MARGINS:
            stops = np.minimum(settling + margin, params.Tf)
            kept = np.array([d.steps(max(t, drop_api.STEP))[1][core.M_STEPS]
                             for d, t in zip(drops, stops)])
            print(f'stopped at t_b + {margin:g} s (mean {stops.mean():.2f} s): '
                  f'{kept.mean():.0f} steps, {1 - kept.sum() / first.sum():.1%} fewer, '
                  f'{first.sum() / kept.sum():.2f}x the drops per second at most')
    print(f'\n{load_tag()}')


if __name__ == '__main__':
    main()
