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


def hardware_limits(cycles: Iterable[dict], params_file: Optional[str] = None,
                    assignments: Iterable[str] = ()) -> dict:
    """
    Return the hardware limits an experiment must keep to (core.hardware.LIMITS).

    Args:
        cycles: fit observations; each one's `params` may hold the limits recorded with it.
        params_file: a ROS 2 params file whose commands.* limits override those recorded.
        assignments: `name=value` texts (`--set`), each a hardware limit, over both.

    Returns:
        Each limit: the strictest recorded, then the params file's, then the assignments'.

    Raises:
        ParamError: an assignment that is not a hardware limit, or a bad value.
    """
    from crawler_ros.core import hardware
    recorded = {}
    for cycle in cycles:
        for name in hardware.LIMITS:
            if name in cycle['params']:
                value = float(cycle['params'][name])
                strictest = max if name == 'commands.min_length' else min
                recorded[name] = strictest(recorded.get(name, value), value)
    limits = hardware.limits_of(recorded)
    if params_file:
        limits.update({k: float(v) for k, v in schema.load_file(params_file).items()
                       if k in hardware.LIMITS})
    for text in assignments:
        name, value = schema.parse_assignment(text)
        if name not in hardware.LIMITS:
            raise schema.ParamError(f'--set takes a hardware limit ({", ".join(hardware.LIMITS)}'
                                    f'), got {name}')
        limits[name] = float(schema.check_value(name, value))
    return limits
