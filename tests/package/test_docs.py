"""The README and docs/ name only what exists: every relative link (and its #anchor), every
flag of an `lg` command, a bench script or a node executable, every ROS parameter set on a
node's command line, and every parameter in docs/ros.md's tables. The flags are read from
each command's own `--help`."""
from __future__ import annotations

import re
import sys
import subprocess
from functools import cache
from pathlib import Path

import pytest

from support import REPO
from support.cli import lg

PAGES = [REPO / 'README.md', *sorted((REPO / 'docs').glob('*.md'))]
MANUAL = ('model', 'optimise', 'ros', 'foxglove', 'reliability', 'performance', 'validation')
_LINK = re.compile(r'(?<!\\)\[[^\]]*\]\(([^)\s]+)\)')
_FLAG = re.compile(r'(?<![\w-])--[a-z][a-z0-9-]*')
_FENCE = re.compile(r'^(?:    |\t)')          # an indented code block's line
_SPAN = re.compile(r'`([^`\n]+)`')
# ros2/rclpy's own arguments, which every node takes
ROS_FLAGS = {'--ros-args', '--params-file', '--log-level', '--remap', '--param',
             '--enclave'}
NODES = ('simulator_node', 'optimiser_node', 'recorder_node', 'watchdog_node')


def code_of(page: Path) -> list[str]:
    """The page's code: indented blocks (continued lines joined) and inline spans."""
    lines, block = [], []
    for line in page.read_text().splitlines():
        if _FENCE.match(line) and line.strip():
            block.append(line.strip())
            continue
        lines += _joined(block)
        block = []
        lines += _SPAN.findall(line)
    return lines + _joined(block)


def _joined(block: list[str]) -> list[str]:
    commands, current = [], ''
    for line in block:
        current += line[:-1] + ' ' if line.endswith('\\') else line
        if not line.endswith('\\'):
            commands.append(current)
            current = ''
    return commands + ([current] if current else [])


def commands(page: Path, program: str) -> list[list[str]]:
    """Every use of `program` in the page's code, as words up to a comment or a pipe."""
    found = []
    for line in code_of(page):
        for match in re.finditer(rf'(?:^|[\s/$(]){re.escape(program)}(?=\s|$)', line):
            words = line[match.end():].split('#', 1)[0].split('|', 1)[0].split()
            found.append(words)
    return found


@cache
def help_flags(*command: str) -> frozenset[str]:
    if command[0] == 'lg':
        done = lg(*command[1:], '--help', timeout=120)
    else:
        done = subprocess.run([sys.executable, *command, '--help'], cwd=REPO, text=True,
                              capture_output=True, timeout=120)
    assert done.returncode == 0, f'{" ".join(command)} --help failed:\n{done.stderr}'
    return frozenset(_FLAG.findall(done.stdout))


def lg_subcommands() -> dict[str, frozenset[str]]:
    """Each `lg` sub-command and the actions below it (`lg bag info`), from the parser."""
    import argparse

    from lg_ros.cli import build_parser

    def actions(parser: argparse.ArgumentParser) -> frozenset[str]:
        return frozenset(name for action in parser._actions
                         if isinstance(action, argparse._SubParsersAction)
                         for name in action.choices)
    top = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {name: actions(parser) for name, parser in top.choices.items()}


def github_anchor(heading: str) -> str:
    text = re.sub(r'[`*_]', '', heading.strip().lower())
    return re.sub(r'[^\w\- ]', '', text).replace(' ', '-')


def anchors(page: Path) -> set[str]:
    return {github_anchor(m.group(1)) for m in re.finditer(r'^#+\s+(.*)$', page.read_text(),
                                                           re.M)}


@pytest.mark.parametrize('page', PAGES, ids=lambda p: p.name)
def test_every_relative_link_and_anchor_exists(page):
    broken = []
    for target in _LINK.findall(page.read_text()):
        if re.match(r'[a-z]+:', target):
            continue                          # http(s), mailto: not checked offline
        path, _, anchor = target.partition('#')
        resolved = (page.parent / path).resolve() if path else page
        if not resolved.exists():
            broken.append(target)
        elif anchor and resolved.suffix == '.md' and anchor not in anchors(resolved):
            broken.append(target)
    assert not broken, f'{page.name}: broken links {broken}'


def test_the_readme_is_short_and_links_every_page_of_the_manual():
    readme = (REPO / 'README.md').read_text()
    assert readme.count('\n') <= 250
    for name in MANUAL:
        assert (REPO / 'docs' / f'{name}.md').is_file(), name
        assert f'](docs/{name}.md)' in readme, f'README does not link docs/{name}.md'


@pytest.mark.parametrize('page', PAGES, ids=lambda p: p.name)
def test_every_lg_command_and_flag_named_exists(page):
    subcommands = lg_subcommands()
    wrong = []
    for words in commands(page, 'lg'):
        if not words or words[0].startswith(('-', '<')) or words[0].endswith(':'):
            continue                          # `lg` alone, a placeholder, a log line's prefix
        if words[0] not in subcommands:
            wrong.append(f'lg {words[0]}: no such command')
            continue
        command = words[:1]
        if subcommands[words[0]]:             # `lg bag info`: the action names its flags
            if len(words) < 2 or words[1] not in subcommands[words[0]]:
                wrong.append(f'lg {" ".join(words[:2])}: no such command')
                continue
            command = words[:2]
        known = help_flags('lg', *command)
        wrong += [f'lg {" ".join(command)} {flag}' for flag in _flags(words) if flag not in known]
    assert not wrong, f'{page.name}: {wrong}'


@pytest.mark.parametrize('page', PAGES, ids=lambda p: p.name)
def test_every_bench_script_flag_named_exists(page):
    wrong = []
    for script in sorted((REPO / 'bench').glob('*.py')):
        for words in commands(page, f'bench/{script.name}'):
            known = help_flags(f'bench/{script.name}')
            wrong += [f'{script.name} {flag}' for flag in _flags(words) if flag not in known]
    assert not wrong, f'{page.name}: {wrong}'


@pytest.mark.parametrize('page', PAGES, ids=lambda p: p.name)
def test_every_node_flag_and_parameter_named_exists(page):
    from lg_ros.live.args import _FLAGS as LIVE_FLAGS
    wrong = []
    for node in NODES:
        declared = node_parameters(node) | {'use_sim_time'}      # rclpy's own
        for words in commands(page, node):
            allowed = ROS_FLAGS | (set(LIVE_FLAGS) if node == 'simulator_node' else set())
            wrong += [f'{node} {flag}' for flag in _flags(words) if flag not in allowed]
            wrong += [f'{node} -p {name}' for name in _ros_params(words)
                      if name not in declared]
    assert not wrong, f'{page.name}: {wrong}'


def test_docs_ros_md_tables_hold_every_parameter_of_every_node():
    """Both ways: a parameter in a table exists, and every one a node declares (the gear
    keys apart, which docs/model.md and gear_keys.py list) is in its node's table."""
    tables = parameter_tables(REPO / 'docs' / 'ros.md')
    assert set(tables) == set(NODES)
    for node, documented in tables.items():
        declared = node_parameters(node)
        missing = declared - gear_keys() - documented
        assert documented <= declared and not missing, (
            f'{node}: documented, not declared {sorted(documented - declared)}; '
            f'declared, not documented {sorted(missing)}')


def test_the_checks_find_what_is_wrong(tmp_path):
    """The checkers themselves, on a page of their own."""
    page = tmp_path / 'page.md'
    page.write_text('See [x](missing.md) and [y](#nowhere).\n\n# A heading\n\n'
                    '    lg optimise --config a.yaml \\\n        --no-such-flag 1\n\n'
                    'and `lg pipeline --quick` beside `lg frobnicate`.\n')
    assert commands(page, 'lg') == [['optimise', '--config', 'a.yaml', '--no-such-flag', '1'],
                                    ['pipeline', '--quick'], ['frobnicate']]
    assert _LINK.findall(page.read_text()) == ['missing.md', '#nowhere']
    assert anchors(page) == {'a-heading'}
    assert '--no-such-flag' not in help_flags('lg', 'optimise')
    assert '--quick' in help_flags('lg', 'pipeline')


def _flags(words: list[str]) -> list[str]:
    return [w.split('=', 1)[0] for w in words if _FLAG.fullmatch(w.split('=', 1)[0])]


def _ros_params(words: list[str]) -> list[str]:
    return [value.split(':=', 1)[0] for flag, value in zip(words, words[1:])
            if flag == '-p' and ':=' in value]


@cache
def node_parameters(node: str) -> frozenset[str]:
    """Every parameter the node declares (the simulator's gear keys included)."""
    import importlib
    module = importlib.import_module(f'lg_ros.nodes.{node}')
    if node != 'simulator_node':
        return frozenset(p.name for p in module.PARAMS)
    from lg_ros.model import load_gear_params
    from lg_ros.nodes.gear_parameters import gear_file_param
    params = [gear_file_param(), *module._parameters(load_gear_params())]
    return frozenset(p.name for p in params)


@cache
def gear_keys() -> frozenset[str]:
    from lg_ros.nodes.gear_parameters import GEAR_KEY_NAMES
    return frozenset(GEAR_KEY_NAMES)


def parameter_tables(page: Path) -> dict[str, set[str]]:
    """{node: parameter names} from the tables under each '### `<node>`' heading."""
    tables, node = {}, None
    for line in page.read_text().splitlines():
        if heading := re.match(r'^###\s+`(\w+)`', line):
            node = heading.group(1) if heading.group(1) in NODES else None
        elif line.startswith('## '):
            node = None
        elif node and (row := re.match(r'^\|\s*`(\w+)`\s*\|', line)):
            tables.setdefault(node, set()).add(row.group(1))
    return tables
