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
Put the Apache-2.0 header on every source file that lacks it (test/test_copyright.py).

What `ament_copyright --add-missing "crawler_ros maintainers" apache2 PATHS` does, for where
ament_copyright is not installed (the PyPI venv): python scripts/add_copyright.py
"""

import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PATHS = ('crawler_ros', 'launch', 'scripts', 'test', 'setup.py')
# the header that ament_copyright's apache2 template writes, as comments
HEADER = """# Copyright {year} crawler_ros maintainers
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


def sources():
    for top in PATHS:
        path = os.path.join(ROOT, top)
        if os.path.isfile(path):
            yield path
        for folder, _, files in os.walk(path):
            yield from (os.path.join(folder, f) for f in sorted(files) if f.endswith('.py'))


def main() -> int:
    header = HEADER.format(year=time.strftime('%Y'))
    for path in sources():
        with open(path) as stream:
            text = stream.read()
        if text.startswith('# Copyright '):
            continue
        shebang = ''
        if text.startswith('#!'):
            shebang, _, text = text.partition('\n')
            shebang += '\n'
        with open(path, 'w') as stream:
            stream.write(shebang + header + ('\n' + text if text else ''))
        print(f'added: {os.path.relpath(path, ROOT)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
