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

"""The tests' processes: stopping one for good, and `crawler run` against the emulator."""

import os
import signal
import subprocess
from typing import Mapping, Sequence, Tuple


def stop_process(process: subprocess.Popen, timeout: float = 10.0) -> Tuple[str, str]:
    """SIGINT, then SIGKILL after `timeout`: nothing outlives the test; its (out, err)."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
    try:
        return process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        return process.communicate()


def run_against_emulator(emulator: Mapping[str, object],
                         run_args: Sequence[str]) -> subprocess.CompletedProcess:
    """
    Run `crawler run --robot-odom /robot/odom --json` against the emulator process.

    Args:
        emulator: the emulator's parameters, without the `emulator.` prefix (`{v}`-formatted).
        run_args: the rest of `crawler run`'s arguments (its --timeout bounds the cycles' wait).

    Returns:
        `crawler run`'s return code, stdout and stderr; both processes are stopped.
    """
    from ament_index_python.packages import get_package_prefix
    lib = os.path.join(get_package_prefix('crawler_ros'), 'lib', 'crawler_ros')
    emulated = subprocess.Popen(
        [os.path.join(lib, 'emulator'), '--ros-args', '-r', 'odom:=/robot/odom']
        + [a for k, v in emulator.items() for a in ('-p', f'emulator.{k}:={v}')],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        # crawler run stops its own nodes on SIGINT
        run = subprocess.Popen(
            [os.path.join(lib, 'crawler'), 'run', '--robot-odom', '/robot/odom', '--json',
             *run_args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            out, err = run.communicate(timeout=75)
        except subprocess.TimeoutExpired:
            out, err = stop_process(run, 30.0)
    finally:
        stop_process(emulated)
    return subprocess.CompletedProcess(run.args, run.returncode, out, err)
