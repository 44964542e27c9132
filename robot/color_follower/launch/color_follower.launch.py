"""
Launch the color follower: config/params.yaml first, then any argument given on the line.

    ros2 launch color_follower color_follower.launch.py target_color:=blue stop_area:=12000
"""

import os

from ament_index_python.packages import get_package_share_directory
from colorlab import FollowerConfig
from colorlab.config import launch_overrides, read_params_file
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

# The common parameters get launch arguments; every other one is set in params.yaml.
COMMON = ('target_color', 'linear_speed', 'angular_gain', 'min_area', 'stop_area',
          'max_angular_speed', 'image_center_tolerance', 'image_flip', 'publish_debug',
          'image_topic', 'cmd_vel_topic')


def _node(context):
    values = {name: LaunchConfiguration(name).perform(context) for name in COMMON}
    params_file = LaunchConfiguration('params_file').perform(context)
    # checked against the params file the node will read, not against the defaults
    changed = launch_overrides(values, base=read_params_file(params_file))
    return [Node(
        package='color_follower',
        executable='color_follower_node',
        name='color_follower_node',
        output='screen',
        parameters=[params_file, changed],
    )]


def generate_launch_description():
    share = get_package_share_directory('color_follower')
    args = [DeclareLaunchArgument(
        'params_file', default_value=os.path.join(share, 'config', 'params.yaml'),
        description='parameters file (what the calibration widget writes)')]
    for name in COMMON:
        spec = FollowerConfig.spec(name)
        args.append(DeclareLaunchArgument(
            name, default_value='',
            description=f'{spec.description}; allowed {spec.allowed()}; '
                        f'empty = params_file (default {spec.default})'))
    return LaunchDescription([*args, OpaqueFunction(function=_node)])
