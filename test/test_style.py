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
Every public function and method of crawler_ros has full type hints and a docstring.

Public: a name without a leading underscore, nested functions included. Full hints: every
argument but self and cls annotated, and a return annotation (__init__ is not public).
The docstrings' style (Google: Args/Returns/Raises) is test_pep257's.
"""

import ast
from pathlib import Path
import textwrap
from typing import List


PACKAGE = Path(__file__).resolve().parent.parent / 'crawler_ros'


def problems(source: str, name: str = '<source>') -> List[str]:
    """Return one line per public function of `source` lacking a hint or its docstring."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        if node.name.startswith('_'):
            continue
        args = node.args
        every = [*args.posonlyargs, *args.args, *args.kwonlyargs,
                 *(a for a in (args.vararg, args.kwarg) if a is not None)]
        missing = [a.arg for a in every if a.annotation is None and a.arg not in ('self', 'cls')]
        if node.returns is None:
            missing.append('return')
        if missing:
            found.append(f'{name}:{node.lineno} {node.name}: no hint for {", ".join(missing)}')
        if ast.get_docstring(node) is None:
            found.append(f'{name}:{node.lineno} {node.name}: no docstring')
    return found


def _files():
    return sorted(PACKAGE.rglob('*.py'))


def _relative(path: Path) -> str:
    return path.relative_to(PACKAGE).as_posix()


def test_the_check_sees_what_is_missing():
    source = textwrap.dedent('''
        def bare(x, *rest, key=1, **more):
            pass

        class Thing:
            def method(self, y: int) -> int:
                """Return y."""
                def inner(z):
                    """Return z."""
                    return z
                return inner(y)

            @classmethod
            def make(cls) -> 'Thing':
                """Make one."""
                return cls()

            def __init__(self, anything):
                self._private(anything)

            def _private(self, anything):
                pass
        ''')
    assert problems(source) == [
        '<source>:2 bare: no hint for x, key, rest, more, return',
        '<source>:2 bare: no docstring',
        '<source>:8 inner: no hint for z, return',
    ]


def test_every_public_function_is_typed_and_documented():
    found = [line for path in _files()
             for line in problems(path.read_text(encoding='utf-8'), _relative(path))]
    assert not found, ('public functions without type hints or a docstring (Google style, '
                       "units in the paper's terms):\n" + '\n'.join(found))
