# Copyright 2026 crawler_ros maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Launch one crawler on a native ROS 2 install: its four nodes, optionally rviz2.

What runs, in which order, with which parameters and remaps comes from the installed
`crawler_ros.system.plan()`, the description `crawler run` starts from too. Arguments:
namespace, use_sim_time, params_file, log_level, fast, record, rviz, robot_odom,
robot_commands, adapt, objective (see docs/interfaces.md). Example:
`ros2 launch crawler_ros crawler.launch.py namespace:=r1`.
"""

import os

from ament_index_python.packages import get_package_share_directory
from crawler_ros import system
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, SetEnvironmentVariable
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _crawler(context, *args, **kwargs):
    """Resolve the arguments and turn the system's plan into Node actions."""
    share = get_package_share_directory(system.PACKAGE)
    value = {name: LaunchConfiguration(name).perform(context)
             for name, _, _ in system.LAUNCH_ARGUMENTS}
    params = value['params_file'] or os.path.join(share, 'config', 'crawler.yaml')
    processes = system.plan(params, value['namespace'], fast=value['fast'],
                            record=value['record'], use_sim_time=value['use_sim_time'],
                            log_level=value['log_level'], robot_odom=value['robot_odom'],
                            robot_commands=value['robot_commands'], adapt=value['adapt'],
                            objective=value['objective'])
    # nodes are listed in start order; the gait generator itself waits for its readers
    actions = [Node(package=system.PACKAGE, executable=p.executable, namespace=p.namespace,
                    parameters=[p.params_file, p.overrides], remappings=p.remappings,
                    ros_arguments=['--log-level', p.log_level], output='screen')
               for p in processes]
    viewer_sim_time = system.flag(value['fast']) or (
        value['use_sim_time'] != '' and system.flag(value['use_sim_time']))
    actions.append(Node(package='rviz2', executable='rviz2', output='screen',
                        arguments=['-d', os.path.join(share, *system.RVIZ_CONFIG)],
                        parameters=[{'use_sim_time': viewer_sim_time}],
                        condition=IfCondition(LaunchConfiguration('rviz'))))
    return actions


def generate_launch_description():
    # the Fast DDS profile (docs/reliability.md, Discovery); one chosen already is kept
    profile = os.path.join(get_package_share_directory(system.PACKAGE), 'config', 'fastdds.xml')
    return LaunchDescription([
        *[SetEnvironmentVariable(name, os.environ.get(name, profile))
          for name in ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')],
        *[DeclareLaunchArgument(name, default_value=default, description=description)
          for name, default, description in system.LAUNCH_ARGUMENTS],
        OpaqueFunction(function=_crawler),
    ])
