"""The end-to-end run's bag and config/foxglove/lg_ros_layout.json in Foxglove Studio.

Foxglove Studio 1.48 (the open-source web app, `@foxglove/studio-base`'s bundle with React 17
as globals) runs in headless Chromium, opens the `pipeline_run` bag by URL from a local
byte-range server, loads the layout and seeks into the first published drop
(tests/browser/studio_replay.mjs). Every plot panel of the layout must draw data (coloured
pixels in its drawing area, legends excluded), and every 3D panel must paint a scene (pixels
off its background; its grid layers are hidden for the test, as a coloured grid is there
without data). Controls added beside the layout, a plot of a topic the bag lacks and a 3D
panel with no topic shown, must show nothing, so the measures can tell data from an empty
panel. A screenshot is saved as studio-replay.png in the test's tmp_path.
"""
from __future__ import annotations

import json
from datetime import datetime, timezone
from pathlib import Path

import pytest

from support.nodejs import BROWSER_SCRIPTS, run_node

pytestmark = [pytest.mark.browser, pytest.mark.heavy]

LAYOUT = Path(__file__).resolve().parents[2] / 'config' / 'foxglove' / 'lg_ros_layout.json'
TIRE_FORCE = '/landing_gear/tire_force'
PLOT_CONTROL, THREE_D_CONTROL = 'Plot!lg_test_no_data', '3D!lg_test_no_data'
DRAWN_MIN = 20   # as in studio_replay.mjs: an empty panel measures 0


def layout_panels(node) -> list[str]:
    """Panel ids in a layout tree (a mosaic of {first, second} splits)."""
    if isinstance(node, str):
        return [node]
    return layout_panels(node['first']) + layout_panels(node['second'])


def without_grid(config: dict) -> dict:
    """A 3D panel's config with its grid layers hidden."""
    layers = {key: {**layer, 'visible': False} if layer.get('layerId') == 'foxglove.Grid'
              else layer for key, layer in config.get('layers', {}).items()}
    return {**config, 'layers': layers}


def with_controls(layout: dict, three_d: list[str]) -> dict:
    """The layout (3D grids hidden) with the control panels in a column on the right."""
    configs = {panel: without_grid(config) if panel in three_d else config
               for panel, config in layout['configById'].items()}
    configs[PLOT_CONTROL] = {'title': 'control: no data', 'xAxisVal': 'timestamp', 'paths': [
        {'value': '/lg_test/no_such_topic.data', 'enabled': True,
         'timestampMethod': 'receiveTime', 'label': 'nothing'}]}
    controls: str | dict = PLOT_CONTROL
    if three_d:
        hidden = {topic: {**shown, 'visible': False}
                  for topic, shown in configs[three_d[0]].get('topics', {}).items()}
        configs[THREE_D_CONTROL] = {**configs[three_d[0]], 'topics': hidden}
        controls = {'first': PLOT_CONTROL, 'second': THREE_D_CONTROL, 'direction': 'column',
                    'splitPercentage': 50}
    return {**layout, 'configById': configs,
            'layout': {'first': layout['layout'], 'second': controls, 'direction': 'row',
                       'splitPercentage': 85}}


def first_drop_middle(bag_dir: Path) -> str:
    """ISO time halfway through the first published drop (its tire_force stamps)."""
    from rosbags.highlevel import AnyReader

    stamps, drop_id = [], None
    with AnyReader([bag_dir]) as reader:
        connections = [c for c in reader.connections if c.topic == TIRE_FORCE]
        for connection, _, raw in reader.messages(connections=connections):
            msg = reader.deserialize(raw, connection.msgtype)
            drop_id = msg.drop_id if drop_id is None else drop_id
            if msg.drop_id == drop_id:
                stamps.append(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)
    assert stamps, f'{bag_dir} has no {TIRE_FORCE} messages'
    middle_ns = (min(stamps) + max(stamps)) // 2
    when = datetime.fromtimestamp(middle_ns // 10**9, tz=timezone.utc)
    return when.strftime('%Y-%m-%dT%H:%M:%S') + f'.{middle_ns % 10**9:09d}Z'


def test_layout_shows_the_published_drops_in_foxglove_studio(pipeline_run, tmp_path):
    layout = json.loads(LAYOUT.read_text())
    panels = layout_panels(layout['layout'])
    plots = [p for p in panels if p.startswith('Plot!')]
    three_d = [p for p in panels if p.startswith('3D!')]
    assert plots
    test_layout = tmp_path / 'layout.json'
    test_layout.write_text(json.dumps(with_controls(layout, three_d)))
    controls = [PLOT_CONTROL, *([THREE_D_CONTROL] if three_d else [])]
    [mcap] = Path(pipeline_run.bag_dir).glob('*.mcap')
    screenshot = tmp_path / 'studio-replay.png'

    seen = run_node(BROWSER_SCRIPTS / 'studio_replay.mjs', mcap, test_layout, screenshot,
                    first_drop_middle(Path(pipeline_run.bag_dir)), *plots, *three_d, '--', *controls,
                    timeout=240)
    print(f'screenshot: {screenshot}')
    print({panel: (m['drawn'], m['painted']) for panel, m in seen['panels'].items()})

    assert seen['errors'] == []
    shown = seen['panels']
    for panel in plots:
        assert shown[panel]['found'], f'{panel} is not on the page'
        assert shown[panel]['drawn'] >= DRAWN_MIN, (panel, shown[panel])
    for panel in three_d:
        assert shown[panel]['found'], f'{panel} is not on the page'
        assert shown[panel]['painted'] >= DRAWN_MIN, (panel, shown[panel])
    assert shown[PLOT_CONTROL]['found'] and shown[PLOT_CONTROL]['drawn'] < DRAWN_MIN
    if three_d:
        assert shown[THREE_D_CONTROL]['found'], shown[THREE_D_CONTROL]
        assert shown[THREE_D_CONTROL]['painted'] < DRAWN_MIN, shown[THREE_D_CONTROL]
    assert screenshot.stat().st_size > 10_000
