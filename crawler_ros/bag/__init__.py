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
Crash-safe rosbag2 bags: writer, repair, reader, and what the tools read.

MCAP files are written and recovered with the `mcap` library, read with rosbags.

`info` (what a bag holds), `completeness` (every scheduled sample there?), `feed` (a bag
through the estimator's tracker), `reestimate` (that, against what the estimator published),
`playback` (a bag played onto the graph). Nothing here imports rclpy at module level (except
`playback` and `ros`, which only the recorder and `crawler bag play` load), so bags can be
written, repaired and read offline. The names below are loaded on first use, so that
`crawler` itself starts without importing rosbags.
"""

import importlib

_EXPORTS = {
    'BagError': 'crawler_ros.bag.errors',
    'BagWriter': 'crawler_ros.bag.writer',
    'read_messages': 'crawler_ros.bag.reader',
    'read_raw': 'crawler_ros.bag.reader',
    'summary': 'crawler_ros.bag.reader',
    'repair': 'crawler_ros.bag.recovery',
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    """Import an exported name from its module on first use."""
    if name not in _EXPORTS:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value
