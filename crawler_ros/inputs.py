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

"""What the user gives a verb: parameters from a params file and --set, checked as a whole."""

from typing import Iterable, Optional

from crawler_ros.core import params as schema

# A run of a gait that runs forever (gait.cycles 0) stops after this many cycles.
DEFAULT_CYCLES = 3


def resolve_params(params_file: Optional[str] = None, assignments: Iterable[str] = (),
                   cycles: Optional[int] = None) -> dict:
    """
    Return every parameter: the defaults, then the params file, then the assignments.

    Args:
        params_file: a ROS 2 params file, or None.
        assignments: `name=value` texts (`--set`), YAML scalar syntax.
        cycles: the cycles to run (`--cycles`), or None: gait.cycles, else DEFAULT_CYCLES.

    Returns:
        The parameters, checked value by value and as a whole (the stroke and the friction
        build); gait.cycles is at least 1.

    Raises:
        ParamError: one line naming the parameter.
    """
    overrides = schema.load_file(params_file) if params_file else {}
    for text in assignments:
        name, value = schema.parse_assignment(text)
        overrides[name] = value
    if cycles is not None:
        if cycles < 1:
            raise schema.ParamError(f'--cycles must be >= 1, got {cycles}')
        overrides['gait.cycles'] = cycles
    params = schema.resolve(overrides)
    if params['gait.cycles'] == 0:
        params['gait.cycles'] = DEFAULT_CYCLES
    return params
