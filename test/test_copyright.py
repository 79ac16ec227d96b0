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

"""ament_copyright, as `ros2 pkg create --build-type ament_python` sets it up."""

import os

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Explicit paths, as in test_flake8.py: '.' would also crawl build/ and install/.
PATHS = ['crawler_ros', 'launch', 'scripts', 'test', 'setup.py', 'LICENSE']
# A new file gets it: python scripts/add_copyright.py (or ament_copyright --add-missing ...)
HEADER = '# Copyright {year} crawler_ros maintainers'


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright(monkeypatch):
    # ros-jazzy-ament-copyright has no PyPI wheel: the venv of `make setup` lacks it, a native
    # install has it (package.xml's test_depend); the check below runs either way
    main = pytest.importorskip(
        'ament_copyright.main',
        reason='ament_copyright is not importable (no PyPI wheel); '
               'test_every_source_has_the_apache_header checks the headers').main
    monkeypatch.chdir(ROOT)
    rc = main(argv=[p for p in PATHS if os.path.exists(p)])
    assert rc == 0, 'Found errors'


def test_every_source_has_the_apache_header():
    """What ament_copyright requires of a .py file: a copyright line, then the Apache notice."""
    missing = []
    for top in PATHS[:-2]:
        for folder, _, files in os.walk(os.path.join(ROOT, top)):
            missing += [os.path.relpath(os.path.join(folder, f), ROOT) for f in files
                        if f.endswith('.py') and not _has_header(os.path.join(folder, f))]
    missing += [p for p in ('setup.py',) if not _has_header(os.path.join(ROOT, p))]
    assert not missing, f'no Apache-2.0 header ({HEADER.format(year="YEAR")}...): {missing}'


def _has_header(path: str) -> bool:
    with open(path) as stream:
        head = stream.read(2000)
    return head.startswith('# Copyright ') and (
        '# Licensed under the Apache License, Version 2.0' in head)


def test_license_is_apache_2():
    with open(os.path.join(ROOT, 'LICENSE')) as stream:
        text = stream.read()
    assert 'Apache License' in text and 'Version 2.0, January 2004' in text
    assert 'END OF TERMS AND CONDITIONS' in text  # the full text, not a pointer
