"""The lg_ros pipeline for a ROS 2 install (launch_ros): recorder, simulator, optimiser.

    ros2 launch lg_ros pipeline.launch.py run_name:=my_run
    ros2 launch lg_ros pipeline.launch.py run_name:=paper scm_config:=/path/to/scm.yaml

With autostart (the default here) the optimiser starts SCM as soon as it is up; the
simulator holds its first publication until the recorder is subscribed
(min_subscribers: 1), so no sample is lost. `lg pipeline` does the same without
ros2launch, sending the Optimise goal itself.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

NAMESPACE = 'landing_gear'


def generate_launch_description() -> LaunchDescription:
    config = PathJoinSubstitution([FindPackageShare('lg_ros'), 'config'])
    run_name = LaunchConfiguration('run_name')
    bags_dir = LaunchConfiguration('bags_dir')
    return LaunchDescription([
        DeclareLaunchArgument('run_name', default_value='launch_run',
                              description='bag directory name under bags_dir'),
        DeclareLaunchArgument('bags_dir', default_value='bags'),
        DeclareLaunchArgument('scm_config', default_value='',
                              description="SCM config YAML; '' = the paper's settings"),
        DeclareLaunchArgument('autostart', default_value='true',
                              description='optimise at start-up (else send an Optimise goal)'),
        Node(package='lg_ros', executable='recorder_node', name='recorder',
             namespace=NAMESPACE, output='screen',
             parameters=[PathJoinSubstitution([config, 'recorder.yaml']),
                         {'run_name': run_name, 'bags_dir': bags_dir}]),
        Node(package='lg_ros', executable='simulator_node', name='simulator',
             namespace=NAMESPACE, output='screen',
             parameters=[PathJoinSubstitution([config, 'gear.yaml']),
                         PathJoinSubstitution([config, 'simulator.yaml']),
                         {'min_subscribers': 1}]),
        Node(package='lg_ros', executable='optimiser_node', name='optimiser',
             namespace=NAMESPACE, output='screen',
             parameters=[PathJoinSubstitution([config, 'optimiser.yaml']),
                         {'run_name': run_name, 'bags_dir': bags_dir,
                          'scm_config': LaunchConfiguration('scm_config'),
                          'autostart': LaunchConfiguration('autostart')}]),
    ])
