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

"""The garbage collector's pauses in this process (diagnostics `gc_*`)."""

import gc
import time


class CollectorPauses:
    """The garbage collector's pauses in this process, by gc.callbacks: one per process."""

    _instance = None

    def __init__(self):
        """Count from now on (use `watch`: one per process)."""
        self.collections = self.full = 0
        self.longest_ms = 0.0
        self._started = None
        gc.callbacks.append(self._on_phase)

    @classmethod
    def watch(cls) -> 'CollectorPauses':
        """Return the process's watch, started at the first call."""
        if cls._instance is None:
            cls._instance = cls()
        return cls._instance

    def _on_phase(self, phase, info):
        if phase == 'start':
            self._started = time.perf_counter()
        elif self._started is not None:
            self.collections += 1
            self.full += info['generation'] == 2
            self.longest_ms = max(self.longest_ms, 1e3 * (time.perf_counter() - self._started))

    def values(self) -> dict:
        """Return `gc_collections`, `gc_full` (of the oldest generation), `gc_longest_ms`."""
        return {'gc_collections': self.collections, 'gc_full': self.full,
                'gc_longest_ms': round(self.longest_ms, 3)}


def freeze_start_up() -> None:
    """
    Collect and freeze what exists now, then watch the pauses from here on.

    A full garbage collection traverses every object: about 120 000 in the simulator once
    started (numba, rclpy, numpy), 32 to 43 ms. The steady loop of the real-time nodes
    triggers none (0 in 60 s at 1 kHz: they free what they allocate), but a node that grows
    (history, a new gait) would stall that long; what exists now lives as long as the
    node, and frozen it is never traversed again.
    """
    gc.collect()
    gc.freeze()
    CollectorPauses.watch()
