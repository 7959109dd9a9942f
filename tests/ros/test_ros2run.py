"""`ros2 run lg_ros <exe>` compatibility, checked the way ros2run looks executables up
(there is no ros2cli here): the ament index, <prefix>/lib/lg_ros/<exe>, --ros-args.
Needs the installed package (`installed` runs `make install`)."""
from __future__ import annotations

import os
import py_compile
import subprocess
import sys
from pathlib import Path

import pytest

from support import REPO
from support.ros_nodes import node_env

EXECUTABLES = ('simulator_node', 'optimiser_node', 'recorder_node', 'watchdog_node')


def test_package_prefix_resolves_through_the_ament_index(installed):
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    prefix = Path(get_package_prefix('lg_ros'))
    assert prefix == Path(sys.prefix)
    share = Path(get_package_share_directory('lg_ros'))
    for path in ('package.xml', 'config/gear.yaml', 'config/pipeline.yaml',
                 'config/simulator.yaml', 'launch/pipeline.launch.py'):
        assert (share / path).is_file(), path


@pytest.mark.parametrize('exe', EXECUTABLES)
def test_executables_are_installed_in_lib_lg_ros(installed, exe):
    from ament_index_python.packages import get_package_prefix
    path = Path(get_package_prefix('lg_ros')) / 'lib' / 'lg_ros' / exe
    assert path.is_file() and os.access(path, os.X_OK)


def test_installed_simulator_starts_with_a_params_file(installed, ros, tmp_path):
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    from lg_interfaces.srv import EvaluateDesigns
    exe = Path(get_package_prefix('lg_ros')) / 'lib' / 'lg_ros' / 'simulator_node'
    config = Path(get_package_share_directory('lg_ros')) / 'config'
    env = node_env()
    env.pop('PYTHONPATH')  # the installed copy, not the source tree
    log = open(tmp_path / 'sim.log', 'w')
    proc = subprocess.Popen(
        [str(exe), '--ros-args', '--params-file', str(config / 'gear.yaml'),
         '--params-file', str(config / 'simulator.yaml'), '-r', '__node:=ros2run_sim',
         '-p', 'M:=2500.0'], env=env, stdout=log, stderr=subprocess.STDOUT, cwd=tmp_path)
    try:
        client = ros.client(EvaluateDesigns, '/landing_gear/ros2run_sim/evaluate', timeout=120)
        response = ros.call(client, EvaluateDesigns.Request(designs=[], n_designs=0))
        assert list(response.ok) == []
    finally:
        proc.send_signal(2)
        code = proc.wait(timeout=60)
        log.close()
    assert code == 0, (tmp_path / 'sim.log').read_text()


def test_bad_gear_parameter_is_one_line_and_exit_2(installed, tmp_path):
    from ament_index_python.packages import get_package_prefix
    exe = Path(get_package_prefix('lg_ros')) / 'lib' / 'lg_ros' / 'simulator_node'
    env = node_env()
    env.pop('PYTHONPATH')
    done = subprocess.run([str(exe), '--ros-args', '-p', 'M:=3000'], env=env, cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    # The gear keys are typed: rclpy refuses the integer, and the line says what to write.
    assert done.stderr.count('\n') == 1 and done.stderr.startswith(
        "simulator_node: error: parameter M: Trying to set parameter 'M' to '3000' of type "
        "'INTEGER', expecting type 'DOUBLE' (write a number with a decimal point"), done.stderr


def test_launch_file_compiles_and_names_installed_executables(tmp_path):
    launch = REPO / 'launch' / 'pipeline.launch.py'
    py_compile.compile(str(launch), cfile=str(tmp_path / 'launch.pyc'), doraise=True)
    text = launch.read_text()
    for exe in EXECUTABLES:
        assert f"executable='{exe}'" in text, exe
