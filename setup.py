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

"""Build script of the crawler_ros ament_python package."""

from glob import glob
import os

from setuptools import find_packages, setup

package_name = 'crawler_ros'
# The node executables (`ros2 run crawler_ros <node>`) and the `crawler` command.
nodes = ['gait_generator', 'simulator', 'estimator', 'recorder', 'emulator', 'designer']
console_scripts = ['crawler = crawler_ros.cli:main'] + [
    f'{node} = crawler_ros.nodes.{node}:main' for node in nodes]

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        (os.path.join('share', package_name, 'config'),
         glob('config/*.yaml') + glob('config/*.xml')),
        (os.path.join('share', package_name, 'launch'), glob('launch/*.launch.py')),
        (os.path.join('share', package_name, 'rviz'), glob('rviz/*.rviz')),
        (os.path.join('share', package_name, 'rosbag2'), glob('rosbag2/*.yaml')),
        (os.path.join('share', package_name, 'rosdep'), glob('rosdep/*.yaml')),
        (os.path.join('share', package_name, 'urdf'), glob('urdf/*.xacro')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='crawler_ros maintainers',
    maintainer_email='crawler_ros@example.com',
    description='1D crawling robots on directional friction substrates: core and ROS 2 nodes.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={'console_scripts': console_scripts},
)
