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
The Fast DDS profile every crawler process uses (config/fastdds.xml).

It announces each participant every 0.5 s instead of 3 s: a participant started after
the others learns of them at their next announcement (docs/reliability.md, Discovery).
Fast DDS 2.14 (Jazzy) reads FASTRTPS_DEFAULT_PROFILES_FILE, Fast DDS 3 the FASTDDS_ one.
A profile already chosen in the environment is kept.
"""

import os
from typing import MutableMapping

PACKAGE = 'crawler_ros'
PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def profile() -> str:
    """Path of the shipped profile: the installed share, else the source tree's config."""
    try:
        from ament_index_python.packages import (get_package_share_directory,
                                                 PackageNotFoundError)
        try:
            path = os.path.join(get_package_share_directory(PACKAGE), 'config', 'fastdds.xml')
        except PackageNotFoundError:
            path = ''
    except ImportError:
        path = ''
    if not os.path.isfile(path):
        path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                            'config', 'fastdds.xml')
    return path if os.path.isfile(path) else ''


def use_profile(environ: MutableMapping[str, str] = os.environ) -> MutableMapping[str, str]:
    """Point environ at the profile unless it names one; before rclpy.init in-process."""
    path = environ.get(PROFILE_VARIABLES[0]) or profile()
    if path:
        for name in PROFILE_VARIABLES:
            environ.setdefault(name, path)
    return environ
