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
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node

EXECUTABLES = ('recorder', 'estimator', 'simulator', 'gait_generator')


def robot_overrides(name: str, record) -> dict:
    """Node arguments with robot_odom set (as `crawler run --robot-odom`, robot.py)."""
    robot = LaunchConfiguration('robot_odom')

    def pick(with_robot: str, without: str):
        return PythonExpression(["'", with_robot, "' if '", robot, "' else '", without, "'"])
    if name == 'estimator':
        return {'remappings': [('odom', PythonExpression(["'", robot, "' or 'odom'"]))]}
    if name == 'simulator':  # the twin
        return {'name': pick('twin', 'simulator'),
                'remappings': [(topic, pick(f'twin/{topic}', topic))
                               for topic in ('odom', 'joint_states', 'markers')]}
    if name == 'gait_generator':  # the twin, the robot and the recorder matched first
        return {'parameters': [{'gait.wait_readers': PythonExpression(
            ["(2 + ('", record, "'.lower() == 'true')) if '", robot, "' else 1"])}]}
    return {}


def generate_launch_description():
    default_params = os.path.join(get_package_share_directory('crawler_ros'), 'config',
                                  'crawler.yaml')
    params = LaunchConfiguration('params_file')
    fast = LaunchConfiguration('fast')
    record = LaunchConfiguration('record')
    # In fast mode the simulator owns time (/clock); the readers follow it.
    sim_time = PythonExpression(["'", fast, "'.lower() == 'true'"])
    commands = LaunchConfiguration('robot_commands')
    to_robot = PythonExpression(["'", commands, "' != ''"])
    nodes = []
    for name in EXECUTABLES:
        overrides = [{'sim.fast': PythonExpression(["'", fast, "'.lower() == 'true'"])}]
        if name in ('estimator', 'recorder'):
            overrides.append({'use_sim_time': sim_time})
        extra = robot_overrides(name, record)
        condition = (IfCondition(record) if name == 'recorder' else
                     UnlessCondition(to_robot) if name == 'gait_generator' else None)
        nodes.append(Node(package='crawler_ros', executable=name, namespace='crawler',
                          parameters=[params] + overrides + extra.pop('parameters', []),
                          output='screen', condition=condition, **extra))
    # robot_commands: the generator that also sends to a forward_command_controller
    nodes.append(Node(package='crawler_ros', executable='gait_generator', namespace='crawler',
                      parameters=[params, overrides[0], {'commands.output': 'forward_command'},
                                  *robot_overrides('gait_generator', record)['parameters']],
                      remappings=[('commands', commands)], output='screen',
                      condition=IfCondition(to_robot)))
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=default_params,
                              description='ROS 2 params file for every node'),
        DeclareLaunchArgument('fast', default_value='false',
                              description='sim time as fast as the simulator keeps up'),
        DeclareLaunchArgument('record', default_value='true',
                              description='record every topic to a bag'),
        DeclareLaunchArgument('robot_odom', default_value='',
                              description="a real robot's odometry topic: the estimator reads "
                              'it, the simulator runs beside it as the twin (twin/odom)'),
        DeclareLaunchArgument('robot_commands', default_value='',
                              description='with robot_odom: send the stroke as a '
                              'forward_command_controller command on this topic'),
        *nodes,
    ])
