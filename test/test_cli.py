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

"""`crawler simulate` and friends on bad input: one clear line, exit 2, no traceback."""

import json
import os
import signal
import subprocess
import time

from ament_index_python.packages import get_package_prefix
import pytest

LIB = os.path.join(get_package_prefix('crawler_ros'), 'lib', 'crawler_ros')
CRAWLER = os.path.join(LIB, 'crawler')


def run(*args, timeout=60):
    return subprocess.run([CRAWLER, *args], capture_output=True, text=True, timeout=timeout)


def test_simulate_json_has_the_contract_keys():
    out = json.loads(run('simulate', '--json', '--cycles', '2').stdout)
    assert set(out) == {'params', 'prediction', 'cycles'}
    assert set(out['prediction']) == {'displacement', 'regime', 'equation', 'admissible'}
    assert [set(c) for c in out['cycles']] == [
        {'cycle', 't_start', 't_end', 'displacement', 'predicted', 'rel_error'}] * 2
    assert out['cycles'][1]['displacement'] == pytest.approx(0.05, rel=1e-12, abs=0.0)  # (3.15)


@pytest.mark.parametrize('args, words', [
    (['--set', 'gait.speed=1.0'], "unknown parameter 'gait.speed'"),
    (['--set', 'friction.tau_minus=-1'], 'friction.tau_minus must be >= 0.0'),
    (['--set', 'gait.type=square_wave', '--set', 'gait.wave_width=1.5'], 'delta must be < L'),
    (['--set', 'gait.type=constant_length'], 'needs body.segments = 2'),
    (['--set', 'gait.wave_epsilon=-1.0'], 'gait.wave_epsilon must be > -1.0'),
    (['--set', 'gait.stride_h=1.0'], 'gait.stride_h must be > 1.0'),
    (['--set', 'gait.amplitude=-1.0'], 'L + delta must be > 0'),
    (['--set', 'body.segments=0'], 'body.segments must be >= 1'),
    (['--set', 'gait.period=nan'], 'gait.period must be finite'),
    (['--set', 'friction.tau_minus=0', '--set', 'friction.tau_plus=0'], 'all zero'),
    (['--cycles', '0'], '--cycles must be >= 1'),
    (['--params', '/nonexistent.yaml'], 'cannot read params file'),
    (['--set', 'nonsense'], '--set expects name=value'),
])
def test_bad_input_is_one_line(args, words):
    result = run('simulate', *args)
    assert result.returncode == 2, result.stdout
    assert result.stderr.count('\n') == 1 and 'Traceback' not in result.stderr
    assert words in result.stderr, result.stderr


def test_params_file_with_unknown_keys_names_them(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('/**:\n  ros__parameters:\n    gait: {speed: 1.0, typ: breathing}\n')
    result = run('simulate', '--params', str(path))
    assert result.returncode == 2 and 'gait.speed, gait.typ' in result.stderr
    path.write_text('/**:\n  ros__parameters:\n    gait: {period: 2}\n')
    assert 'decimal point' in run('simulate', '--params', str(path)).stderr
    path.write_text('/**: [unclosed\n')
    assert 'not valid YAML' in run('simulate', '--params', str(path)).stderr


@pytest.fixture(scope='module')
def listener():
    from crawler_ros import harness
    graph = harness.Listener('cli_signal_listener')
    yield graph
    graph.close()


@pytest.mark.parametrize('node', ['gait_generator', 'simulator', 'estimator', 'recorder'])
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_nodes_stop_cleanly_on_signals(node, sig, tmp_path, listener):
    args = ['--ros-args', '-p', f'recorder.output:={tmp_path / "bag"}'] if (
        node == 'recorder') else []
    process = subprocess.Popen([os.path.join(LIB, node), *args], cwd=tmp_path,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        # the signal is sent once the node is in the graph, so its handlers are in place
        # (a fixed sleep raced the imports on a loaded machine)
        deadline = time.monotonic() + 60.0
        while node not in listener.node.get_node_names() and time.monotonic() < deadline:
            assert process.poll() is None, process.stdout.read()
            time.sleep(0.1)
        assert node in listener.node.get_node_names(), f'{node} never joined the graph'
        process.send_signal(sig)
        output, _ = process.communicate(timeout=15)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 0, output
    assert 'Traceback' not in output, output
