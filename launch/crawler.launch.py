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

"""Launch the crawler's four nodes with one params file (native ROS 2 installs)."""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node

EXECUTABLES = ('recorder', 'estimator', 'simulator', 'gait_generator')


def generate_launch_description():
    default_params = os.path.join(get_package_share_directory('crawler_ros'), 'config',
                                  'crawler.yaml')
    params = LaunchConfiguration('params_file')
    fast = LaunchConfiguration('fast')
    record = LaunchConfiguration('record')
    # In fast mode the simulator owns time (/clock); the readers follow it.
    sim_time = PythonExpression(["'", fast, "'.lower() == 'true'"])
    nodes = []
    for name in EXECUTABLES:
        overrides = [{'sim.fast': PythonExpression(["'", fast, "'.lower() == 'true'"])}]
        if name in ('estimator', 'recorder'):
            overrides.append({'use_sim_time': sim_time})
        nodes.append(Node(package='crawler_ros', executable=name, namespace='crawler',
                          parameters=[params] + overrides, output='screen',
                          condition=IfCondition(record) if name == 'recorder' else None))
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=default_params,
                              description='ROS 2 params file for every node'),
        DeclareLaunchArgument('fast', default_value='false',
                              description='sim time as fast as the simulator keeps up'),
        DeclareLaunchArgument('record', default_value='true',
                              description='record every topic to a bag'),
        *nodes,
    ])
