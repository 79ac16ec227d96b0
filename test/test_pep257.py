# Copyright 2015 Open Source Robotics Foundation, Inc.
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

import os

from ament_pep257.main import main
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Explicit paths: the default '.' would also check build/ and install/ (copies of the sources).
PATHS = ['crawler_ros', 'test', 'launch', 'setup.py']
# Google-style sections (Args:, Returns:, Raises:): the checks that want numpy's underlined
# sections are those pydocstyle's google convention leaves out
GOOGLE_SECTIONS = ['--add-ignore', 'D406', 'D407', 'D413']


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257(monkeypatch):
    monkeypatch.chdir(ROOT)
    paths = [p for p in PATHS if os.path.exists(p)]
    rc = main(argv=paths + GOOGLE_SECTIONS)
    assert rc == 0, 'Found code style errors / warnings'
