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

"""The install is what `ros2 run` and `ros2 launch` expect, found through the ament index."""

from importlib.metadata import distribution
import os
import subprocess

from ament_index_python.packages import get_package_prefix
from ament_index_python.packages import get_package_share_directory
import crawler_ros
import pytest
import yaml

PACKAGE = 'crawler_ros'
SOURCE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NODES = ['gait_generator', 'simulator', 'estimator', 'recorder', 'emulator', 'designer']


def console_scripts() -> list:
    """Return the executables that setup.py declared when the package was built."""
    entry_points = distribution(PACKAGE).entry_points
    return sorted(ep.name for ep in entry_points if ep.group == 'console_scripts')


@pytest.fixture(scope='module')
def prefix() -> str:
    return get_package_prefix(PACKAGE)


def test_tests_use_the_install(prefix):
    module = os.path.realpath(crawler_ros.__file__)
    assert module.startswith(os.path.realpath(prefix) + os.sep), \
        f'crawler_ros imported from {module}, not from the install {prefix}'


def test_console_scripts_match_the_sources():
    # setup.py declares a node only once its module exists; `crawler` always.
    expected = ['crawler'] + [
        node for node in NODES
        if os.path.exists(os.path.join(SOURCE, PACKAGE, 'nodes', f'{node}.py'))
    ]
    assert console_scripts() == sorted(expected)


@pytest.mark.parametrize('name', console_scripts())
def test_executable_where_ros2_run_looks(prefix, name):
    path = os.path.join(prefix, 'lib', PACKAGE, name)
    assert os.path.isfile(path), path
    assert os.access(path, os.X_OK), path


def test_crawler_help(prefix, tmp_path):
    # cwd outside the repo: the script must run from the install alone.
    result = subprocess.run(
        [os.path.join(prefix, 'lib', PACKAGE, 'crawler'), '--help'],
        cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert 'usage' in result.stdout.lower(), result.stdout


def test_share_files_installed():
    share = get_package_share_directory(PACKAGE)
    assert os.path.isfile(os.path.join(share, 'package.xml'))
    config = os.path.join(share, 'config', 'crawler.yaml')
    with open(config) as stream:
        document = yaml.safe_load(stream)
    assert isinstance(document['/**']['ros__parameters'], dict)


def test_rviz_config_installed():
    # what the launch file's rviz:=true hands to rviz2 (docs/interfaces.md, "RViz")
    path = os.path.join(get_package_share_directory(PACKAGE), 'rviz', 'crawler.rviz')
    with open(path) as stream:
        manager = yaml.safe_load(stream)['Visualization Manager']
    assert manager['Global Options']['Fixed Frame'] == 'odom'
    displays = {d['Class']: d for d in manager['Displays']}
    assert displays['rviz_default_plugins/MarkerArray']['Topic']['Value'] == '/crawler/markers'
    assert displays['rviz_default_plugins/Odometry']['Topic']['Value'] == '/crawler/odom'
    assert 'rviz_default_plugins/TF' in displays
    # volatile readers: a transient-local one would be sent the 10 000 odometry of history
    assert {d['Topic']['Durability Policy'] for d in displays.values() if 'Topic' in d} == {
        'Volatile'}


def test_rosbag2_qos_overrides_installed():
    # `ros2 bag record --qos-profile-overrides-path` (docs/interfaces.md, "QoS and native tools")
    from crawler_ros.nodes.qos import PROGRESS_QOS, STATE_QOS
    path = os.path.join(get_package_share_directory(PACKAGE), 'rosbag2', 'qos_overrides.yaml')
    with open(path) as stream:
        overrides = yaml.safe_load(stream)
    for name in ('setpoints', 'joint_states', 'odom', 'progress'):
        qos = overrides[f'/crawler/{name}']
        assert (qos['reliability'], qos['durability'], qos['history']) == (
            'reliable', 'volatile', 'keep_last'), name
    # as deep as what the streams' publishers hold: a burst fits
    assert overrides['/crawler/odom']['depth'] >= STATE_QOS.depth
    assert overrides['/crawler/progress']['depth'] >= PROGRESS_QOS.depth
    # the latched descriptions keep rosbag2's adaptation (transient local)
    assert '/crawler/gait' not in overrides and '/crawler/config' not in overrides
