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
The installed launch file and `crawler run` start the same system (crawler_ros.system).

launch and launch_ros are not installable here: the launch file runs against stand-ins
that keep what launch_ros.actions.Node and the others are given, with the API's names.
The Node actions it makes are compared with the command lines `crawler run` starts.
"""

import importlib.util
import os
import sys
import types

from ament_index_python.packages import get_package_prefix, get_package_share_directory
from crawler_ros import harness, system
from crawler_ros.core.params import ParamError
import pytest

SHARE = get_package_share_directory('crawler_ros')
LIB = os.path.join(get_package_prefix('crawler_ros'), 'lib', 'crawler_ros')


class Action:
    """A stand-in action: its positional and keyword arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


class LaunchConfiguration(Action):

    def perform(self, context):
        return context.launch_configurations[self.args[0]]


class IfCondition(Action):

    def evaluate(self, context):
        return system.flag(self.args[0].perform(context))


@pytest.fixture
def launch_file(monkeypatch):
    modules = {
        'launch': {'LaunchDescription': Action},
        'launch.actions': {'DeclareLaunchArgument': type('DeclareLaunchArgument', (Action,), {}),
                           'OpaqueFunction': type('OpaqueFunction', (Action,), {}),
                           'SetEnvironmentVariable': type('SetEnvironmentVariable', (Action,),
                                                          {})},
        'launch.conditions': {'IfCondition': IfCondition},
        'launch.substitutions': {'LaunchConfiguration': LaunchConfiguration},
        'launch_ros': {},
        'launch_ros.actions': {'Node': type('Node', (Action,), {})},
    }
    for name, names in modules.items():
        module = types.ModuleType(name)
        module.__dict__.update(names)
        monkeypatch.setitem(sys.modules, name, module)
    path = os.path.join(SHARE, 'launch', 'crawler.launch.py')
    spec = importlib.util.spec_from_file_location('crawler_launch', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def launched(launch_file, **arguments):
    """Run the launch description with `arguments`: (declared defaults, Node actions)."""
    description = launch_file.generate_launch_description()
    entities = description.args[0]
    declared = {e.kwargs.get('name', e.args[0]): e.kwargs['default_value'] for e in entities
                if type(e).__name__ == 'DeclareLaunchArgument'}
    context = types.SimpleNamespace(launch_configurations=dict(declared, **arguments))
    opaque = [e for e in entities if type(e).__name__ == 'OpaqueFunction']
    assert len(opaque) == 1
    nodes = opaque[0].kwargs['function'](context)
    kept = [n for n in nodes if 'condition' not in n.kwargs
            or n.kwargs['condition'].evaluate(context)]
    return declared, kept


def test_the_launch_file_declares_every_argument(launch_file):
    declared, _ = launched(launch_file)
    assert sorted(declared) == sorted(['namespace', 'use_sim_time', 'params_file',
                                       'log_level', 'fast', 'record', 'rviz', 'robot_odom',
                                       'robot_commands', 'adapt', 'objective'])
    assert declared['namespace'] == 'crawler' and declared['rviz'] == 'false'


def test_the_launch_file_points_fast_dds_to_the_shipped_profile(launch_file, monkeypatch):
    for name in ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE'):
        monkeypatch.delenv(name, raising=False)
    entities = launch_file.generate_launch_description().args[0]
    chosen = {e.args[0]: e.args[1] for e in entities
              if type(e).__name__ == 'SetEnvironmentVariable'}
    profile = os.path.join(SHARE, 'config', 'fastdds.xml')
    assert chosen == {'FASTRTPS_DEFAULT_PROFILES_FILE': profile,
                      'FASTDDS_DEFAULT_PROFILES_FILE': profile}
    assert os.path.isfile(profile)


def as_command(node) -> list:
    """Return the command line launch_ros would run for a Node, in `crawler run`'s form."""
    kw = node.kwargs
    path, overrides = kw['parameters']
    args = ['-r', f'__ns:={kw["namespace"]}']
    for source, target in kw['remappings']:
        args += ['-r', f'{source}:={target}']
    args += ['--params-file', path]
    args += [a for k, v in overrides.items() for a in ('-p', f'{k}:={str(v).lower()}')]
    return [os.path.join(LIB, kw['executable']), '--ros-args', *args, *kw['ros_arguments']]


@pytest.mark.parametrize('fast', ['false', 'true'])
@pytest.mark.parametrize('namespace', ['crawler', 'r1'])
def test_launch_and_crawler_run_start_the_same_processes(launch_file, fast, namespace):
    params = '/tmp/params.yaml'
    _, nodes = launched(launch_file, fast=fast, namespace=namespace, params_file=params,
                        log_level='warn')
    run = [harness.command(p) for p in system.plan(params, namespace, fast=fast,
                                                   log_level='warn')]
    assert [as_command(n) for n in nodes] == run
    # start order: the setpoints' source last; every node's executable is installed
    assert [n.kwargs['executable'] for n in nodes] == [
        'recorder', 'estimator', 'simulator', 'gait_generator']
    for node in nodes:
        assert node.kwargs['namespace'] == '/' + namespace
        assert os.access(os.path.join(LIB, node.kwargs['executable']), os.X_OK)
        overrides = node.kwargs['parameters'][1]
        assert overrides['sim.fast'] == (fast == 'true')
        # fast mode: every node uses sim time but the clock's source
        assert overrides['use_sim_time'] == (fast == 'true'
                                             and node.kwargs['executable'] != 'simulator')


def test_launch_with_a_robot_starts_what_crawler_run_starts(launch_file, tmp_path):
    params = str(tmp_path / 'params.yaml')
    with open(params, 'w') as stream:
        stream.write('/**:\n  ros__parameters:\n    recorder:\n      topics: /imu /tf\n')
    _, nodes = launched(launch_file, params_file=params, robot_odom='/robot/odom',
                        robot_commands='/forward_position_controller/commands')
    run = [harness.command(p) for p in system.plan(
        params, robot_odom='/robot/odom', robot_commands='/forward_position_controller/commands')]
    assert [as_command(n) for n in nodes] == run
    remaps = {n.kwargs['executable']: dict(n.kwargs['remappings']) for n in nodes}
    assert remaps['estimator'] == {'odom': '/robot/odom'}
    assert remaps['simulator']['odom'] == 'twin/odom' and remaps['simulator']['__node'] == 'twin'
    assert remaps['gait_generator'] == {'commands': '/forward_position_controller/commands'}
    # the params file's own topics are kept, the robot's added to them
    recorder = next(n for n in nodes if n.kwargs['executable'] == 'recorder')
    assert recorder.kwargs['parameters'][1]['recorder.topics'] == (
        '/imu /tf /robot/odom /forward_position_controller/commands')
    with pytest.raises(ParamError):
        launched(launch_file, robot_odom='/robot/odom', fast='true')


def test_adapt_starts_the_designer_in_launch_and_crawler_run_alike(launch_file, tmp_path):
    from crawler_ros import inputs, run
    params = str(tmp_path / 'params.yaml')
    with open(params, 'w') as stream:
        stream.write('/**:\n  ros__parameters:\n    recorder:\n      topics: /imu\n')
    _, plain = launched(launch_file, params_file=params, robot_odom='/robot/odom')
    assert 'designer' not in [n.kwargs['executable'] for n in plain]
    _, nodes = launched(launch_file, params_file=params, robot_odom='/robot/odom',
                        adapt='true', objective='efficiency')
    request = run.RunRequest(inputs.resolve_params(params), robot_odom='/robot/odom',
                             bag=str(tmp_path / 'bag'), adapt=True, objective='efficiency')
    plan = run.plan_for(request, run.run_params(request), params)
    assert [as_command(n) for n in nodes] == [harness.command(p) for p in plan]
    designer = next(n for n in nodes if n.kwargs['executable'] == 'designer')
    assert designer.kwargs['parameters'][1]['designer.objective'] == 'efficiency'
    with pytest.raises(ParamError, match='adapt runs in real time'):
        launched(launch_file, adapt='true', fast='true')
    with pytest.raises(ParamError, match='objective must be one of'):
        launched(launch_file, adapt='true', objective='fastest')


@pytest.mark.parametrize('output', [None, 'forward_command', 'joint_trajectory', 'all'])
def test_launch_and_crawler_run_give_the_same_plan_for_the_same_inputs(
        launch_file, tmp_path, output):
    from crawler_ros import inputs, run
    params = str(tmp_path / 'params.yaml')
    with open(params, 'w') as stream:
        stream.write('/**:\n  ros__parameters:\n    recorder:\n      topics: /imu\n'
                     + (f'    commands:\n      output: {output}\n' if output else ''))
    robot = {'robot_odom': '/robot/odom', 'robot_commands': '/arm/commands'}
    _, nodes = launched(launch_file, params_file=params, log_level='warn', **robot)
    # `crawler run --params F --robot-odom ... --robot-commands ... --log-level warn`
    request = run.RunRequest(inputs.resolve_params(params), log_level='warn',
                             bag=str(tmp_path / 'bag'), **robot)
    plan = run.plan_for(request, run.run_params(request), params)
    assert [as_command(n) for n in nodes] == [harness.command(p) for p in plan]
    gait = next(n for n in nodes if n.kwargs['executable'] == 'gait_generator')
    # the params file's joint_trajectory (or all) is kept, not forced to forward_command
    trajectory = output in ('joint_trajectory', 'all')
    assert gait.kwargs['parameters'][1]['commands.output'] == (
        output if trajectory else 'forward_command')
    assert dict(gait.kwargs['remappings']) == {
        'joint_trajectory' if trajectory else 'commands': '/arm/commands'}


def test_launch_arguments_record_rviz_and_the_default_params(launch_file):
    _, nodes = launched(launch_file, record='false')
    assert 'recorder' not in [n.kwargs['executable'] for n in nodes]
    assert nodes[0].kwargs['parameters'][0] == os.path.join(SHARE, 'config', 'crawler.yaml')
    _, nodes = launched(launch_file, rviz='true', fast='true')
    rviz = nodes[-1]
    assert rviz.kwargs['executable'] == 'rviz2'
    assert rviz.kwargs['arguments'] == ['-d', os.path.join(SHARE, 'rviz', 'crawler.rviz')]
    assert rviz.kwargs['parameters'] == [{'use_sim_time': True}]
    _, nodes = launched(launch_file, use_sim_time='true')
    assert all(n.kwargs['parameters'][1]['use_sim_time'] for n in nodes)


def test_bad_launch_arguments_are_one_line_errors(launch_file):
    for bad in ({'namespace': '1r'}, {'fast': 'maybe'}, {'log_level': 'loud'}):
        with pytest.raises(ParamError) as error:
            launched(launch_file, **bad)
        assert '\n' not in str(error.value)
