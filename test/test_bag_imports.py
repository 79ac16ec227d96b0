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

"""The bag layer has no import circle; metadata and the reader never import the writer."""

import ast
from pathlib import Path

import crawler_ros.bag

PACKAGE = Path(crawler_ros.bag.__file__).parent


def imports() -> dict:
    """Map each module of crawler_ros.bag to the modules of the package it imports."""
    graph = {}
    for path in PACKAGE.glob('*.py'):
        found = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                if node.module == 'crawler_ros.bag':
                    found.update(alias.name for alias in node.names)
                elif node.module.startswith('crawler_ros.bag.'):
                    found.add(node.module.split('.')[2])
            elif isinstance(node, ast.Import):
                found.update(a.name.split('.')[2] for a in node.names
                             if a.name.startswith('crawler_ros.bag.'))
        graph[path.stem] = {m for m in found if (PACKAGE / f'{m}.py').exists()}
    return graph


def test_no_import_circle():
    graph = imports()

    def reaches(start, target, seen=()):
        return any(m == target or (m not in seen and reaches(m, target, seen + (m,)))
                   for m in graph.get(start, ()))
    circles = [m for m in graph if reaches(m, m)]
    assert not circles, {m: graph[m] for m in circles}


def test_layout_and_reading_are_apart_from_writing():
    graph = imports()
    for module in ('metadata', 'reader', 'recovery', 'rewrite', 'completeness'):
        assert 'writer' not in graph[module], module
    assert graph['metadata'] == set()
