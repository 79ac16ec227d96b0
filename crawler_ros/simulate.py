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

"""`crawler simulate`: the exact core alone, no ROS; the cycles beside the paper."""

from typing import Optional, Sequence, Tuple

from crawler_ros import tables
from crawler_ros.core import params as schema
from crawler_ros.core.schedule import Schedule
from crawler_ros.core.strokes import Stroke


def cycle_rows(schedule: Schedule, x: Sequence[float], cycles: int,
               predicted: Optional[float]) -> list:
    """
    Return table rows from x1 at every setpoint of a run that started at stamp 0.

    Args:
        schedule: the setpoint schedule (core.schedule.Schedule).
        x: x1 at each setpoint [m].
        cycles: the cycles run.
        predicted: the paper's displacement per cycle [m], or None.

    Returns:
        One tables.cycle_row per cycle.
    """
    n, ns = schedule.samples, 1e-9
    return [tables.cycle_row(c + 1, schedule.stamp_ns(c * n) * ns,
                             schedule.stamp_ns((c + 1) * n) * ns,
                             float(x[(c + 1) * n] - x[c * n]), predicted)
            for c in range(cycles)]


def simulate(params: dict) -> Tuple[list, dict, Stroke]:
    """
    Integrate the stroke for gait.cycles cycles on the friction of `params`.

    Args:
        params: every parameter, resolved (inputs.resolve_params).

    Returns:
        (the rows, the prediction as a dict, the stroke).
    """
    from crawler_ros.core.schedule import run_cycles
    stroke, friction = schema.build_stroke(params), schema.build_friction(params)
    prediction = tables.prediction_dict(stroke, friction)
    schedule = Schedule.of(stroke, params['gait.rate'])
    x = run_cycles(schedule, friction, params['gait.cycles'])
    return cycle_rows(schedule, x, params['gait.cycles'], prediction['displacement']), (
        prediction), stroke
