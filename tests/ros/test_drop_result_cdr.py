"""`drop_results_cdr` gives the bytes of the DropResults `drop_result_msg` builds: decoded by
rclpy and, independently, by rosbags, every field equals the message's; the lengths equal
rclpy's serialisation (only padding bytes may differ: rclpy leaves them unset)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from lg_ros.model import METRIC_NAMES

DROP_RESULT = 'lg_interfaces/msg/DropResult'


def batch(rng: np.random.Generator, n: int) -> dict:
    ok = rng.random(n) > 0.2
    objectives = rng.random((n, 4)) * 1e6
    objectives[~ok] = math.nan
    errors = ['' if good else ('bottomed at t = 1.2 s, stroke > s_max' if i % 2 else
                               'diverged (fuselage beyond 100 m) – über') * (1 + i % 3)
              for i, good in enumerate(ok)]
    return dict(drop_ids=list(range(40, 40 + n)), stamp_ns=int(rng.integers(0, 2 ** 40)),
                designs=rng.random((n, 4)), objectives=objectives,
                metrics={name: rng.standard_normal(n) for name in METRIC_NAMES[:-1]},
                ok=ok, bottomed=rng.random(n) > 0.8, errors=errors)


def fields(msg) -> dict:
    """Every field of a DropResult (rclpy's or rosbags'), NaN-safe for comparison."""
    names = ['drop_id', 'model', 'tire_model', 'ok', 'bottomed', 'error', *METRIC_NAMES,
             'drop_mass', 'sink_speed', 'lift_factor', 'gas_volume']
    out = {name: getattr(msg, name) for name in names}
    out['stamp'] = (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id)
    out['design'], out['objectives'] = list(msg.design), list(msg.objectives)
    return {k: repr([float(x) for x in v] if isinstance(v, list) else
                    float(v) if isinstance(v, float) else v) for k, v in out.items()}


@pytest.mark.parametrize('model,tire,condition', [
    ('flexible', 'hybrid', {'drop_mass': 20000.0, 'sink_speed': 2.5, 'lift_factor': 1.0,
                            'gas_volume': 6.5e-3}),
    ('two_mass', 'linear', None),
    ('', 'hertz', {'sink_speed': 3.05}),
])
def test_the_bytes_decode_to_the_messages_drop_result_msg_builds(model, tire, condition):
    from lg_interfaces.msg import DropResult
    from rclpy.serialization import deserialize_message, serialize_message

    from lg_ros.bagtools.typestore import bag_typestore, ensure_type
    from lg_ros.nodes.conversions import drop_result_msg
    from lg_ros.nodes.drop_result_cdr import drop_results_cdr
    store = bag_typestore()
    ensure_type(store, DROP_RESULT)
    rng = np.random.default_rng(len(model) + len(tire))
    b = batch(rng, 64)
    got = drop_results_cdr(model=model, tire_model=tire, condition=condition, **b)
    assert len(got) == 64
    for i, data in enumerate(got):
        want = drop_result_msg(
            drop_id=b['drop_ids'][i], stamp_ns=b['stamp_ns'], model=model, tire_model=tire,
            design=b['designs'][i], objectives=b['objectives'][i],
            metrics={name: values[i] for name, values in b['metrics'].items()}, ok=b['ok'][i],
            bottomed=b['bottomed'][i], error=b['errors'][i], condition=condition)
        assert len(data) == len(serialize_message(want))
        assert fields(deserialize_message(data, DropResult)) == fields(want)
        assert fields(store.deserialize_cdr(data, DROP_RESULT)) == fields(want)


def test_an_empty_batch_is_no_bytes():
    from lg_ros.nodes.drop_result_cdr import drop_results_cdr
    assert drop_results_cdr(drop_ids=[], stamp_ns=0, model='flexible', tire_model='hybrid',
                            designs=np.zeros((0, 4)), objectives=np.zeros((0, 4)), metrics={},
                            ok=[], bottomed=[], errors=[]) == []
