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

"""The installed URDF: the segments as prismatic joints named as the joint states name them."""

import importlib.util
import os
import xml.etree.ElementTree as ElementTree

from ament_index_python.packages import get_package_share_directory
import pytest

PATH = os.path.join(get_package_share_directory('crawler_ros'), 'urdf', 'crawler.urdf.xacro')
XACRO = '{http://www.ros.org/wiki/xacro}'


def test_the_xacro_is_installed_and_well_formed():
    root = ElementTree.parse(PATH).getroot()
    assert root.tag == 'robot' and root.get('name') == 'crawler'
    arguments = {a.get('name'): a.get('default') for a in root.iter(XACRO + 'arg')}
    assert arguments == {'segments': '1', 'length': '1.0'}
    joint = next(root.iter('joint'))
    # the simulator's JointState names are segment_0 .. segment_{N-1}
    assert joint.get('name') == 'segment_${i}' and joint.get('type') == 'prismatic'
    assert joint.find('axis').get('xyz') == '1 0 0'


@pytest.mark.skipif(importlib.util.find_spec('xacro') is None,
                    reason='xacro is not importable (package.xml: test_depend)')
@pytest.mark.parametrize('segments', [1, 3])
def test_xacro_expands_to_a_chain_from_base_link(segments):
    from xacro import process_file
    document = process_file(PATH, mappings={'segments': str(segments), 'length': '0.5'})
    robot = ElementTree.fromstring(document.toxml())
    joints = robot.findall('joint')
    assert [j.get('name') for j in joints] == [f'segment_{i}' for i in range(segments)]
    chain = [(j.find('parent').get('link'), j.find('child').get('link')) for j in joints]
    assert chain == [('base_link' if i == 0 else f'node_{i}', f'node_{i + 1}')
                     for i in range(segments)]
    assert {lk.get('name') for lk in robot.findall('link')} == {'base_link'} | {
        f'node_{i + 1}' for i in range(segments)}
