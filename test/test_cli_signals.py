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


"""`crawler` as a shell sees it: a background job stops on SIGINT; a closed pipe is quiet."""

import os
import signal
import subprocess
import time

from ament_index_python.packages import get_package_prefix
from test_bag_cli import make_bag

CRAWLER = os.path.join(get_package_prefix('crawler_ros'), 'lib', 'crawler_ros', 'crawler')


def _ignore_sigint():
    # what a shell does to a background job (`crawler bag play BAG &`)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def test_background_bag_play_stops_on_sigint(tmp_path):
    bag = make_bag(tmp_path / 'b')
    player = subprocess.Popen([CRAWLER, 'bag', 'play', str(bag), '--loop', '--wait', '0'],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              preexec_fn=_ignore_sigint, start_new_session=True)
    try:
        # the condition: the player says it plays (its handlers are installed by then)
        assert player.stdout.readline().startswith('playing'), player.stdout.read()
        time.sleep(0.3)  # a few loops of the 0.2 s bag: the SIGINT lands mid-play
        player.send_signal(signal.SIGINT)
        code = player.wait(timeout=15.0)
    finally:
        if player.poll() is None:
            player.kill()
            player.wait()
    assert code in (0, 130), code


def test_closed_pipe_is_exit_141_without_traceback(tmp_path):
    bag = make_bag(tmp_path / 'b')
    read_end, write_end = os.pipe()
    os.close(read_end)  # `| head` that has already left: the first write fails
    try:
        done = subprocess.run([CRAWLER, 'bag', 'info', str(bag)], stdout=write_end,
                              stderr=subprocess.PIPE, text=True, timeout=60.0)
    finally:
        os.close(write_end)
    assert done.returncode == 141, done.stderr
    assert 'Traceback' not in done.stderr, done.stderr
