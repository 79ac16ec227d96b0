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

"""Every import of the package maps to a rosdep key that package.xml declares, and back."""

import ast
from pathlib import Path
import re
import sys
import xml.etree.ElementTree as ElementTree

import pytest

ROOT = Path(__file__).resolve().parent.parent
OWN = 'crawler_ros'
# Imported names that are not rosdep keys themselves (rosdistro's rosdep/python.yaml).
# ROS packages are keys by their own names (rosdistro's jazzy/distribution.yaml).
PYTHON_KEYS = {
    'numpy': 'python3-numpy',
    'yaml': 'python3-yaml',
    'matplotlib': 'python3-matplotlib',
    'rosbags': 'python3-rosbags-pip',  # no Ubuntu package: rosdep runs pip
    'pytest': 'python3-pytest',
    'hypothesis': 'python3-hypothesis',
    'numba': 'python3-numba',
    # pycma: rosdistro has no key; named by the -pip convention of rosbags' key
    'cma': 'python3-cma-pip',
    'scipy': 'python3-scipy',
    # numba's LLVM binding (jit.py declares two LLVM intrinsics with it): it comes with numba
    # (Ubuntu's python3-numba depends on python3-llvmlite), and rosdistro has no key of its own
    'llvmlite': 'python3-numba',
    # crawler sweep: rosdistro has no key for these three; the -pip convention of rosbags,
    # defined in the package's own rosdep source (UNRELEASED below)
    'distributed': 'python3-distributed-pip',
    'dask': 'python3-distributed-pip',   # dask.config: distributed depends on dask
    'xarray': 'python3-xarray-pip',
    'zarr': 'python3-zarr-pip',
    'scipy': 'python3-scipy',
    'tqdm': 'python3-tqdm',
    # Foxglove's ROS 2 decoders (a pip key) and the mcap library they depend on: rosdistro
    # has no key for mcap itself, and pip installs it with mcap-ros2-support
    'mcap_ros2': 'mcap-ros2-support',
    'mcap': 'mcap-ros2-support',
}
# The PyPI name each Python key installs here (requirements.txt pins it).
PYPI = {'python3-numpy': 'numpy', 'python3-yaml': 'PyYAML', 'python3-matplotlib': 'matplotlib',
        'python3-rosbags-pip': 'rosbags', 'python3-pytest': 'pytest',
        'python3-hypothesis': 'hypothesis', 'python3-numba': 'numba',
        'python3-pytest-xdist': 'pytest-xdist',
        'python3-distributed-pip': 'distributed', 'python3-xarray-pip': 'xarray',
        'python3-zarr-pip': 'zarr', 'python3-scipy': 'scipy', 'python3-tqdm': 'tqdm',
        'mcap-ros2-support': 'mcap-ros2-support', 'python3-cma-pip': 'cma'}
# Keys ros/rosdistro does not have (8468e88c): the package's own rosdep source defines them.
UNRELEASED = {'python3-cma-pip', 'python3-distributed-pip', 'python3-xarray-pip',
              'python3-zarr-pip'}
# Declared although no module imports them, and why.
NOT_IMPORTED = {
    'rviz2': 'the launch file starts it (rviz:=true) with share/crawler_ros/rviz/crawler.rviz',
    'builtin_interfaces': 'the stamps of every message (the tests import it)',
    'python3-pytest-xdist': 'make test runs the suite on two workers (pytest -n 2)',
}
RUNTIME = sorted((ROOT / OWN).rglob('*.py')) + sorted((ROOT / 'launch').glob('*.py'))
TESTS = sorted((ROOT / 'test').glob('*.py')) + sorted((ROOT / 'scripts').glob('*.py'))
# the tests' own modules (test/oracles.py), importable from test/ (conftest.py)
LOCAL = {path.stem for path in (ROOT / 'test').glob('*.py')}


def depends() -> dict:
    """Return {tag: set of keys} of package.xml (depend, exec_depend, test_depend, ...)."""
    root = ElementTree.parse(ROOT / 'package.xml').getroot()
    found = {}
    for element in root:
        if isinstance(element.tag, str) and element.tag.endswith('depend'):
            found.setdefault(element.tag, set()).add(element.text.strip())
    return found


def top_level_imports(path: Path) -> set:
    """Return the top-level names a file imports, function-local imports included."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split('.')[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level:
            names.add(node.module.split('.')[0])
    return names - set(sys.stdlib_module_names) - {OWN} - LOCAL


def key_of(module: str) -> str:
    return PYTHON_KEYS.get(module, module)


def imports_of(paths) -> dict:
    """Return {rosdep key: [files importing it]}."""
    keys = {}
    for path in paths:
        for module in top_level_imports(path):
            keys.setdefault(key_of(module), []).append(str(path.relative_to(ROOT)))
    return keys


def test_the_scan_sees_the_package():
    runtime = imports_of(RUNTIME)
    assert {'rclpy', 'python3-numpy', 'python3-rosbags-pip', 'launch_ros'} <= set(runtime)
    assert 'json' not in runtime and OWN not in runtime  # stdlib and own package ignored


def test_every_runtime_import_is_an_exec_dependency():
    declared = depends()
    run = declared.get('exec_depend', set()) | declared.get('depend', set())
    missing = {key: files for key, files in imports_of(RUNTIME).items() if key not in run}
    assert not missing, f'imported but not an exec_depend of package.xml: {missing}'


def test_every_test_import_is_declared():
    declared = depends()
    known = set().union(*declared.values())
    missing = {key: files for key, files in imports_of(TESTS).items() if key not in known}
    assert not missing, f'imported by the tests but not in package.xml: {missing}'


def test_every_declared_key_is_used():
    declared = depends()
    runtime, tests = imports_of(RUNTIME), imports_of(TESTS)
    unused_run = declared['exec_depend'] - set(runtime) - set(NOT_IMPORTED)
    unused_test = (declared['test_depend'] - set(tests) - {'ament_copyright'} - set(runtime)
                   - set(NOT_IMPORTED))
    assert not unused_run and not unused_test, (unused_run, unused_test)


def test_no_key_is_declared_twice_or_as_a_pypi_name():
    root = ElementTree.parse(ROOT / 'package.xml').getroot()
    keys = [e.text.strip() for e in root if isinstance(e.tag, str) and e.tag.endswith('depend')]
    assert len(keys) == len(set(keys)), keys
    # a PyPI or module name (numpy, rosbags) is no rosdep key: rosdep would not resolve it
    assert not set(keys) & set(PYTHON_KEYS), set(keys) & set(PYTHON_KEYS)


@pytest.mark.parametrize('key', sorted(PYPI))
def test_each_python_key_is_pinned_for_the_venv(key):
    pins = (ROOT / 'requirements.txt').read_text()
    assert re.search(rf'^{re.escape(PYPI[key])}==', pins, re.MULTILINE), \
        f'{key} ({PYPI[key]}) is not pinned in requirements.txt'


def test_every_unreleased_key_is_in_the_packages_rosdep_source():
    # rosdep install resolves a key of package.xml only from a source: what rosdistro lacks,
    # rosdep/crawler_ros.yaml defines, as pip packages pinned in requirements.txt
    import yaml
    source = yaml.safe_load((ROOT / 'rosdep' / 'crawler_ros.yaml').read_text())
    declared = set().union(*depends().values())
    assert set(source) == UNRELEASED and UNRELEASED <= declared, (set(source), UNRELEASED)
    pinned = {line.split('==')[0].strip().lower() for line in
              (ROOT / 'requirements.txt').read_text().splitlines() if '==' in line}
    for key, platforms in source.items():
        assert set(platforms) >= {'debian', 'ubuntu', 'osx'}, key
        for installers in platforms.values():
            assert installers['pip']['packages'] == [PYPI[key]], key
        assert PYPI[key].lower() in pinned, key
