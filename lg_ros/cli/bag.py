"""`lg bag info <dir>`: what a bag holds; `lg bag repair <dir>`: make a bag whose recorder was
killed readable again."""
from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser('bag', help='inspect and repair rosbag2 MCAP bags')
    actions = parser.add_subparsers(dest='bag_command', required=True,
                                    parser_class=type(parser))
    repair = actions.add_parser(
        'repair', help='rebuild the index, summary and metadata.yaml of a killed recording',
        description='Copy every complete record of a truncated .mcap into a new indexed file '
                    'and regenerate metadata.yaml. Originals are kept as <name>.corrupt.')
    repair.add_argument('bag', type=Path, help='rosbag2 directory (metadata.yaml + .mcap)')
    repair.add_argument('--force', action='store_true',
                        help='rewrite even a bag that looks intact')
    repair.set_defaults(run=run)
    info = actions.add_parser(
        'info', help="what a bag holds, as `ros2 bag info` prints it",
        description='Files, size, time span and message count of a bag, and per topic its '
                    'type, count and serialisation, from its metadata (no message is read).')
    info.add_argument('bag', type=Path, help='rosbag2 directory, or the .mcap in it')
    info.add_argument('--qos', action='store_true',
                      help='also the QoS that each topic\'s publishers offered')
    info.set_defaults(run=run_info)


def run_info(args: argparse.Namespace) -> int:
    from lg_ros.bagtools import summarise_bag

    print('\n'.join(summarise_bag(args.bag).lines(qos=args.qos)))
    return 0


def run(args: argparse.Namespace) -> int:
    from lg_ros.bagtools import repair_bag

    report = repair_bag(args.bag, force=args.force)
    print('\n'.join(report.lines()))
    return 0
