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
The design's figure: its stroke in shape space, and the objective against the period.

Left: one cycle of the setpoints in shape space, (l_1, l_2) for two segments or more (the
first two), l(t) for one, the length box dashed. Right: the same path run slower (every
time stretched by a factor; faster would pass max_rate), its objective against the
period, the design marked. Matplotlib's Agg canvas: no display needed.
"""

from typing import Tuple

from crawler_ros.core.arrays import FloatArray
from crawler_ros.core.schedule import Schedule
from crawler_ros.design.designer import Design, LawSet, slower
from crawler_ros.design.evaluate import evaluate
from crawler_ros.design.families import Body, Limits
import numpy as np

STRETCHES = np.geomspace(1.0, 30.0, 24)


def objective_against_period(result: Design, body: Body,
                             law: LawSet) -> Tuple[FloatArray, FloatArray]:
    """Return periods (n,) [s] and the objective (n,) of the design run slower."""
    strokes = [result.stroke] + [slower(result.stroke, f, body) for f in STRETCHES[1:]]
    cycles = evaluate(strokes, np.array([law.nominal.law]), body.setpoint_rate)
    return cycles.period, cycles.objective(result.objective)[:, 0]


def draw(result: Design, body: Body, law: LawSet, limits: Limits, path: str) -> None:
    """Write the figure as a PNG at path."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    figure = Figure(figsize=(10.0, 4.2))
    FigureCanvasAgg(figure)
    left, right = figure.subplots(1, 2)
    schedule = Schedule.of(result.stroke, body.setpoint_rate)
    lengths = np.vstack([schedule.lengths, schedule.lengths[:1]])
    if lengths.shape[1] == 1:
        times = np.append(np.array(schedule.offsets_ns) * 1e-9, schedule.period_ns * 1e-9)
        left.plot(times, lengths[:, 0], '.-')
        left.set_xlabel('t [s]')
        left.set_ylabel('l [m]')
        for bound in (limits.low, limits.high):
            left.axhline(bound, color='grey', linestyle='--', linewidth=0.8)
    else:
        left.plot(lengths[:, 0], lengths[:, 1], '-')
        if hasattr(result.stroke, 'vertices'):
            vertices = np.array(result.stroke.vertices)
            left.plot(vertices[:, 0], vertices[:, 1], 'o')
        low, high = limits.low, limits.high
        left.plot([low, high, high, low, low], [low, low, high, high, low], color='grey',
                  linestyle='--', linewidth=0.8)
        left.set_xlabel('l_1 [m]')
        left.set_ylabel('l_2 [m]')
        left.set_aspect('equal', adjustable='datalim')
    left.set_title(f'{result.family}: one cycle in shape space')
    periods, values = objective_against_period(result, body, law)
    right.semilogx(periods, values, '.-')
    right.plot([periods[0]], [values[0]], 'o', color='C3', label='design')
    right.set_xlabel('period [s] (the same path, slower)')
    right.set_ylabel(result.objective)
    right.legend()
    right.set_title(f'{result.objective} against the period')
    figure.tight_layout()
    figure.savefig(path, dpi=100)
