"""`--foxglove-port N` / `--foxglove-host H` on a node's command line, as ROS parameters.

`simulator_node --foxglove-port 8765` then means `--ros-args -p foxglove_port:=8765`, so
the live view is one flag away without knowing ROS's parameter syntax.
"""
from __future__ import annotations

from lg_ros.errors import ConfigError

_FLAGS = {'--foxglove-port': 'foxglove_port', '--foxglove-host': 'foxglove_host'}


def foxglove_args(argv: list[str]) -> list[str]:
    """argv with the live-view flags (before any --ros-args) moved into ROS parameters."""
    end = argv.index('--ros-args') if '--ros-args' in argv else len(argv)
    head, tail, params = [], argv[end:], []
    i = 0
    while i < end:
        arg = argv[i]
        flag, _, value = arg.partition('=')
        if flag in _FLAGS:
            if not value:
                if i + 1 >= end:
                    raise ConfigError(f'{flag} needs a value')
                i += 1
                value = argv[i]
            if flag == '--foxglove-port' and not value.isdigit():
                raise ConfigError(f'--foxglove-port must be a port number, not {value!r}')
            params += ['-p', f'{_FLAGS[flag]}:={value}']
        else:
            head.append(arg)
        i += 1
    if not params:
        return list(argv)
    return head + (tail + params if tail else ['--ros-args', *params])
