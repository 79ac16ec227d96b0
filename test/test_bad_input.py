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
Bad input, the whole matrix: each case a one-line reason, nothing changed, no traceback.

Parameters are tried on the nodes in-process (live: `set_parameters`, as `ros2 param set`;
at start-up: parameter overrides, as `-p` or a params file) and on the node processes;
every `crawler` verb gets missing and nonsensical arguments.
"""

import math
import os
import subprocess

from ament_index_python.packages import get_package_prefix
from crawler_ros.nodes.estimator import Estimator
from crawler_ros.nodes.gait_generator import GaitGenerator
from crawler_ros.nodes.simulator import Simulator
import pytest
import rclpy
from rclpy.parameter import Parameter

LIB = os.path.join(get_package_prefix('crawler_ros'), 'lib', 'crawler_ros')

# (node class, parameter changes, words the reason must contain)
BAD_PARAMETERS = [
    (Simulator, {'friction.tau_minus': -1.0}, 'friction.tau_minus'),
    (Simulator, {'friction.mu_plus': -0.5}, 'friction.mu_plus'),
    (Simulator, {'friction.tau_minus': 0.0, 'friction.tau_plus': 0.0}, 'all zero'),
    (Simulator, {'friction.tau_plus': math.nan}, 'friction.tau_plus'),
    (Simulator, {'friction.mu_minus': math.inf}, 'friction.mu_minus'),
    (Simulator, {'friction.tau_minus': 3}, 'type'),                     # an integer
    (Estimator, {'friction.tau_minus': -1.0}, 'friction.tau_minus'),
    (Estimator, {'friction.mu_minus': math.nan}, 'friction.mu_minus'),
    (GaitGenerator, {'body.length': 0.0}, 'body.length'),
    (GaitGenerator, {'body.length': -1.0}, 'body.length'),
    (GaitGenerator, {'gait.period': 0.0}, 'gait.period'),
    (GaitGenerator, {'gait.period': -2.0}, 'gait.period'),
    (GaitGenerator, {'gait.period': math.inf}, 'gait.period'),
    (GaitGenerator, {'gait.rate': math.nan}, 'gait.rate'),
    (GaitGenerator, {'gait.amplitude': -1.5}, 'L + delta must be > 0'),
    (GaitGenerator, {'gait.type': 'hopping'}, 'gait.type'),
    (GaitGenerator, {'gait.period': 1}, 'type'),                        # an integer
    (GaitGenerator, {'gait.cycles': 2.5}, 'type'),                      # a double
    (GaitGenerator, {'gait.type': 'square_wave', 'body.segments': 10,
                     'gait.wave_width': 1.0}, 'delta must be < L'),
    (GaitGenerator, {'gait.type': 'square_wave', 'body.segments': 10,
                     'gait.wave_epsilon': -1.0}, 'wave_epsilon'),
    (GaitGenerator, {'gait.type': 'square_wave', 'body.segments': 10,
                     'gait.wave_epsilon': -3.0}, 'wave_epsilon'),
    (GaitGenerator, {'gait.type': 'square_wave', 'body.segments': 10,
                     'gait.wave_epsilon': 0.0}, 'wave_epsilon'),
    (GaitGenerator, {'gait.type': 'composite_stride', 'body.segments': 2,
                     'gait.stride_h': 1.0}, 'stride_h'),
    (GaitGenerator, {'gait.type': 'composite_stride', 'body.segments': 2,
                     'gait.stride_h': 0.5}, 'stride_h'),
    (GaitGenerator, {'gait.type': 'constant_length'}, 'body.segments = 2'),
]


@pytest.fixture
def context():
    context = rclpy.context.Context()
    rclpy.init(context=context)
    yield context
    rclpy.try_shutdown(context=context)


def overrides(values):
    return [Parameter(name, value=value) for name, value in values.items()]


def one_line(text):
    assert text and '\n' not in text.strip() and 'Traceback' not in text, text
    return text


def split(change):
    """Read-only parameters (body.segments) go in at start-up, the rest live."""
    base = {k: v for k, v in change.items() if k == 'body.segments' and isinstance(v, int)}
    base.update({'gait.type': change['gait.type']} if base and 'gait.type' in change else {})
    return base, {k: v for k, v in change.items() if k not in base}


@pytest.mark.parametrize('node_class, change, words', BAD_PARAMETERS)
def test_live_change_is_rejected_and_the_old_values_kept(context, node_class, change, words):
    base, change = split(change)
    node = node_class(context=context, parameter_overrides=overrides(base))
    try:
        before = {name: node.get_parameter(name).value for name in change}
        results = node.set_parameters_atomically(overrides(change))
        assert not results.successful
        assert words in one_line(results.reason), results.reason
        after = {name: node.get_parameter(name).value for name in change}
        assert after == before
    finally:
        node.destroy_node()


def test_a_nodes_settings_follow_an_accepted_change_and_keep_through_a_rejected_one(context):
    node = Estimator(context=context, parameter_overrides=overrides(
        {'estimator.tolerance': 0.05, 'estimator.clock_offset': 0.25}))
    try:
        # read once at start, as the node reads them: the offset in ns
        assert (node.settings.tolerance, node.settings.clock_offset_ns) == (0.05, 250_000_000)
        assert node.set_parameters_atomically(overrides({'estimator.tolerance': 0.2,
                                                         'friction.tau_minus': 2.0})).successful
        assert node.settings.tolerance == 0.2 and node.settings.friction.tau_minus == 2.0
        assert node.friction.tau_minus == 2.0   # its own law, no /crawler/config heard
        assert not node.set_parameters_atomically(overrides({'estimator.tolerance': 0.3,
                                                             'friction.tau_minus': -1.0})
                                                  ).successful
        assert node.settings.tolerance == 0.2 and node.settings.friction.tau_minus == 2.0
    finally:
        node.destroy_node()


@pytest.mark.parametrize('node_class, change, words', BAD_PARAMETERS)
def test_start_up_with_it_fails_in_one_line(context, node_class, change, words):
    with pytest.raises(SystemExit) as error:
        node_class(context=context, parameter_overrides=overrides(change))
    assert words in one_line(str(error.value.code)), error.value.code


@pytest.mark.parametrize('node, args, words', [
    ('simulator', ['-p', 'friction.tau_minus:=-1.0'], 'friction.tau_minus'),
    ('simulator', ['-p', 'friction.tau_minus:=3'], 'friction.tau_minus'),
    ('gait_generator', ['-p', 'gait.type:=hopping'], 'gait.type'),
    ('gait_generator', ['-p', 'body.segments:=0'], 'body.segments'),
    ('estimator', ['-p', 'friction.mu_plus:=.nan'], 'friction.mu_plus'),
    ('recorder', ['-p', 'recorder.storage:=zip'], 'recorder.storage'),
    ('recorder', ['-p', 'recorder.max_bag_size:=-5'], 'recorder.max_bag_size'),
    ('recorder', ['-p', 'recorder.max_bag_duration:=1.5'], 'recorder.max_bag_duration'),
])
def test_a_node_process_started_with_it_exits_2_in_one_line(node, args, words):
    done = subprocess.run([os.path.join(LIB, node), '--ros-args', *args],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, (done.stdout, done.stderr)
    assert 'Traceback' not in done.stdout + done.stderr
    lines = [line for line in (done.stdout + done.stderr).splitlines() if words in line]
    assert len(lines) == 1, (done.stdout, done.stderr)


def test_a_params_file_with_a_bad_value_is_rejected_at_start_up(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('/**:\n  ros__parameters:\n    friction:\n      tau_plus: -2.0\n')
    done = subprocess.run([os.path.join(LIB, 'simulator'), '--ros-args', '--params-file',
                           str(path)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and 'Traceback' not in done.stdout + done.stderr
    assert 'friction.tau_plus' in done.stdout + done.stderr


@pytest.mark.parametrize('args', [
    [],
    ['fly'],
    ['simulate', '--cycles', 'many'],
    ['simulate', '--cycles', '-3'],
    ['simulate', '--set'],
    ['simulate', '--params'],
    ['run', '--cycles', '0'],
    ['run', '--timeout', 'soon'],
    ['run', '--set', 'gait.type=hopping'],
    ['run', '--max-bag-size', '-1'],
    ['run', '--max-bag-duration', 'soon'],
    ['run', '--robot-odom', '/robot/odom', '--fast'],
    ['run', '--robot-commands', '/forward_position_controller/commands'],
    ['bag'],
    ['bag', 'info'],
    ['bag', 'info', '/nonexistent/bag'],
    ['bag', 'repair', '/nonexistent/bag'],
    ['bag', 'play', '/nonexistent/bag'],
    ['bag', 'play', '/nonexistent/bag', '--rate', '-1'],
    ['bag', 'replay'],
    ['bag', 'replay', '/nonexistent/bag'],
    ['report'],
    ['report', '/nonexistent/bag'],
    ['paper', '--quick', '--out'],
    ['bench', '--repeats'],
])
def test_every_verb_on_nonsense_exits_2_in_one_line(args, tmp_path):
    done = subprocess.run([os.path.join(LIB, 'crawler'), *args], capture_output=True,
                          text=True, timeout=60, env=dict(os.environ, TMPDIR=str(tmp_path)))
    assert done.returncode == 2, (args, done.stdout, done.stderr)
    assert 'Traceback' not in done.stderr
    errors = [line for line in done.stderr.splitlines() if 'error' in line]
    assert len(errors) == 1, (args, done.stderr)
    assert list(tmp_path.iterdir()) == [], 'bad input leaves nothing behind'


def test_paper_into_a_file_instead_of_a_directory(tmp_path):
    target = tmp_path / 'a_file'
    target.write_text('')
    done = subprocess.run([os.path.join(LIB, 'crawler'), 'paper', '--quick', '--out',
                           str(target)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and 'Traceback' not in done.stderr, done.stderr
    assert str(target) in one_line(done.stderr)


@pytest.mark.parametrize('text, words', [
    ('gait: [unclosed\n', 'not valid YAML (line 2)'),
    ('- just\n- a list\n', 'params file'),
    ('gait:\n  rate: 2.0\n', "section 'gait' has no ros__parameters"),
    ('/**:\n  ros__parameters:\n    gait:\n      rate: fast\n', 'gait.rate'),
    ('/**:\n  ros__parameters:\n    gait:\n      rate: .nan\n', 'gait.rate'),
])
def test_a_malformed_params_file_is_one_line(tmp_path, text, words):
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    done = subprocess.run([os.path.join(LIB, 'crawler'), 'simulate', '--params', str(path)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and 'Traceback' not in done.stderr, done.stderr
    assert words in one_line(done.stderr), done.stderr
