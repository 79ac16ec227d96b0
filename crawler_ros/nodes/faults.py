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
Faults injected into the recorder's write path: for tests, off unless asked for twice.

A hook is taken from the environment only if CRAWLER_FAULTS=1 is set as well, so a user
cannot trip one by accident (one set alone is ignored, with a warning):

- CRAWLER_RECORDER_DROP=<topic>:<first>:<count> leaves out `count` messages of a topic from
  its `first`-th (0-based), as a loss would;
- CRAWLER_RECORDER_STALL=<every>:<seconds> makes the write path sleep `seconds` every
  `every` seconds (a slow disk);
- CRAWLER_RECORDER_DEAF=<after>:<heals> makes the recorder drop everything it receives
  (data and heartbeats) from `after` seconds after its start until its `heals`-th heal
  (nodes/hearing.py); 0 heals: deaf for good.
"""

import os
import time
from typing import Mapping, Tuple

ENABLE = 'CRAWLER_FAULTS'
DROP, STALL, DEAF = 'CRAWLER_RECORDER_DROP', 'CRAWLER_RECORDER_STALL', 'CRAWLER_RECORDER_DEAF'


class NoFaults:
    """The recorder's write path as it is: nothing left out, nothing slowed."""

    def drop(self, topic: str) -> bool:
        """Tell whether to leave this message out (never)."""
        return False

    def stall(self) -> None:
        """Sleep as a stalling disk would (never)."""

    def deaf(self) -> bool:
        """Tell whether to drop everything received, as a deaf reader would (never)."""
        return False

    def healed(self) -> None:
        """Take note that the readers were recreated."""


class RecorderFaults(NoFaults):
    """Messages of one topic left out, the write path stalled, the readers made deaf."""

    def __init__(self, drop: str = '', stall: str = '', deaf: str = ''):
        """
        Parse the hooks.

        Args:
            drop: `<topic>:<first>:<count>`, or '' for none.
            stall: `<every>:<seconds>`, or '' for none.
            deaf: `<after>:<heals>`, or '' for none.

        Raises:
            ValueError: a hook that does not parse (its text named).
        """
        self.drop_topic, self.drop_first, self.drop_count = None, 0, 0
        self.stall_every, self.stall_for, self.stalled_at = 0.0, 0.0, time.monotonic()
        self.seen = 0
        self.deaf_from, self.deaf_heals, self.heals = None, 0, 0
        try:
            if drop:
                topic, first, count = drop.rsplit(':', 2)
                self.drop_topic, self.drop_first, self.drop_count = topic, int(first), int(count)
            if stall:
                every, seconds = stall.split(':')
                self.stall_every, self.stall_for = float(every), float(seconds)
            if deaf:
                after, heals = deaf.split(':')
                self.deaf_from = time.monotonic() + float(after)
                self.deaf_heals = int(heals)
        except ValueError:
            raise ValueError(f'bad fault hook {DROP}={drop!r}, {STALL}={stall!r} or '
                             f'{DEAF}={deaf!r}') from None

    def drop(self, topic: str) -> bool:
        """Tell whether to leave this message out."""
        if topic != self.drop_topic:
            return False
        self.seen += 1
        return self.drop_first < self.seen <= self.drop_first + self.drop_count

    def stall(self) -> None:
        """Sleep now and then, as a disk that stalls would."""
        if self.stall_every and time.monotonic() - self.stalled_at >= self.stall_every:
            time.sleep(self.stall_for)
            self.stalled_at = time.monotonic()

    def deaf(self) -> bool:
        """Tell whether everything received is dropped now (deaf, not yet healed)."""
        if self.deaf_from is None or time.monotonic() < self.deaf_from:
            return False
        return not self.deaf_heals or self.heals < self.deaf_heals

    def healed(self) -> None:
        """Count a heal: the `heals`-th ends the deafness."""
        self.heals += 1


def recorder_faults(environ: Mapping[str, str] = os.environ) -> Tuple[NoFaults, str]:
    """
    Return the recorder's faults from the environment, and a warning ('' if none).

    Args:
        environ: the environment.

    Returns:
        (RecorderFaults if CRAWLER_FAULTS=1 and a hook is set, else NoFaults; the warning
        for a hook set without CRAWLER_FAULTS=1).

    Raises:
        ValueError: a hook that does not parse.
    """
    hooks = [environ.get(name, '') for name in (DROP, STALL, DEAF)]
    if not any(hooks):
        return NoFaults(), ''
    if environ.get(ENABLE) != '1':
        return NoFaults(), (f'ignoring {DROP}, {STALL} and {DEAF}: fault injection is for '
                            f'tests and needs {ENABLE}=1 as well')
    return RecorderFaults(*hooks), ''
