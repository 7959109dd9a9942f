"""The live-view flags become ROS parameters; other arguments pass through untouched."""
import pytest

from lg_ros.errors import ConfigError
from lg_ros.live.args import foxglove_args


def test_no_flags_is_unchanged():
    argv = ['simulator_node', '--ros-args', '-p', 'x:=1']
    assert foxglove_args(argv) == argv


@pytest.mark.parametrize('argv', [['node', '--foxglove-port', '8765'],
                                  ['node', '--foxglove-port=8765']])
def test_port_becomes_a_parameter(argv):
    assert foxglove_args(argv) == ['node', '--ros-args', '-p', 'foxglove_port:=8765']


def test_flags_join_existing_ros_args():
    argv = ['node', '--foxglove-port', '9000', '--foxglove-host', '0.0.0.0',
            '--ros-args', '--params-file', 'gear.yaml']
    assert foxglove_args(argv) == ['node', '--ros-args', '--params-file', 'gear.yaml',
                                   '-p', 'foxglove_port:=9000', '-p', 'foxglove_host:=0.0.0.0']


def test_flags_after_ros_args_are_left_to_ros():
    argv = ['node', '--ros-args', '-p', 'a:=1', '--foxglove-port', '1']
    assert foxglove_args(argv) == argv


@pytest.mark.parametrize('argv', [['node', '--foxglove-port'], ['node', '--foxglove-port', 'x']])
def test_bad_flag_is_a_config_error(argv):
    with pytest.raises(ConfigError, match='--foxglove-port'):
        foxglove_args(argv)
