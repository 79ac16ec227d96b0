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

"""The core is numpy only: no rclpy, no rosbags, no message packages."""

import ast
import json
import os
from pathlib import Path
import subprocess
import sys
import textwrap

import pytest

CORE = Path(__file__).resolve().parent.parent / 'crawler_ros' / 'core'
FORBIDDEN = ('rclpy', 'rosbags', 'launch', 'launch_ros', 'ament_index_python', 'rosidl_runtime_py')
# Interface packages: std_msgs, builtin_interfaces, std_srvs, ...
FORBIDDEN_SUFFIXES = ('_msgs', '_srvs', '_interfaces')
# The core must not reach into the ROS side of its own package either.
FORBIDDEN_OWN = ('crawler_ros.nodes', 'crawler_ros.cli')


def is_forbidden(module: str) -> bool:
    top = module.split('.')[0]
    return (
        top in FORBIDDEN or top.endswith(FORBIDDEN_SUFFIXES)
        or any(module == own or module.startswith(own + '.') for own in FORBIDDEN_OWN))


def imported_modules(path: Path) -> list:
    """Return the absolute names of the modules imported by one source file."""
    package = ['crawler_ros'] + list(path.relative_to(CORE.parent).parent.parts)
    names = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = '.'.join(package[:len(package) - node.level + 1])
                module = f'{base}.{node.module}' if node.module else base
            else:
                module = node.module
            names.append(module)
            # `from crawler_ros import nodes` imports a module too
            names.extend(f'{module}.{alias.name}' for alias in node.names)
    return names


SOURCES = sorted(CORE.rglob('*.py'))


def test_core_exists():
    assert (CORE / '__init__.py').is_file()


@pytest.mark.parametrize('path', SOURCES, ids=[str(p.relative_to(CORE)) for p in SOURCES])
def test_no_ros_import_in_source(path):
    bad = [name for name in imported_modules(path) if is_forbidden(name)]
    assert not bad, f'{path} imports {bad}'


def test_importing_the_core_loads_no_ros(tmp_path):
    # A fresh interpreter, outside the repo, so that it imports the installed package.
    code = textwrap.dedent("""
        import importlib, json, pkgutil, sys
        import crawler_ros.core
        for info in pkgutil.walk_packages(crawler_ros.core.__path__, 'crawler_ros.core.'):
            importlib.import_module(info.name)
        assert 'rclpy' not in sys.modules
        print(json.dumps(sorted(sys.modules)))
    """)
    result = subprocess.run(
        [sys.executable, '-c', code], cwd=tmp_path, env=dict(os.environ),
        capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    bad = [name for name in json.loads(result.stdout) if is_forbidden(name)]
    assert not bad, f'importing crawler_ros.core loads {bad}'
