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

"""Per-cycle results as rows, a text table and the JSON of docs/interfaces.md (no ROS)."""

import dataclasses
import math
from typing import Any, Dict, Optional, Sequence, TYPE_CHECKING

if TYPE_CHECKING:    # the CLI imports this module before it needs the core
    from crawler_ros.core.friction import Friction
    from crawler_ros.core.strokes import Stroke

# A cycle's row: cycle, t_start, t_end [s], displacement, predicted, abs_error [m], rel_error
Row = Dict[str, Any]


def cycle_row(cycle: int, t_start: float, t_end: float, displacement: float,
              predicted: Optional[float]) -> Row:
    """One cycle: measured displacement of x1 [m] beside the prediction."""
    if predicted is None:
        abs_error = rel_error = None
    else:
        abs_error = abs(displacement - predicted)
        if predicted != 0.0:
            rel_error = abs_error / abs(predicted)
        else:
            rel_error = 0.0 if abs_error == 0.0 else None
    return {'cycle': cycle, 't_start': t_start, 't_end': t_end,
            'displacement': displacement, 'predicted': predicted,
            'abs_error': abs_error, 'rel_error': rel_error}


def _number(value, width: int, digits: int = 12) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return f'{"-":>{width}}'
    return f'{value:>{width}.{digits}g}'


def format_table(rows: Sequence[Row], prediction: Dict[str, Any], header: str) -> str:
    """Text table: a header line, the prediction, a row per cycle."""
    lines = [header]
    if prediction.get('displacement') is None:
        lines.append(f'prediction: no closed form ({prediction.get("note") or "none"}); '
                     f'regime {prediction["regime"]}')
    else:
        state = 'admissible' if prediction['admissible'] else 'NOT admissible'
        lines.append(f'prediction: {prediction["displacement"]!r} m per cycle, regime '
                     f'{prediction["regime"]}, equation {prediction["equation"]}, {state}')
    # wall-clock stamps (real time) read better from the first cycle's start
    origin = rows[0]['t_start'] if rows and rows[0]['t_start'] > 1e6 else 0.0
    if origin:
        lines.append(f'times from the start of cycle {rows[0]["cycle"]}, ROS time '
                     f'{origin:.4f} s')
    lines.append(f'{"cycle":>5} {"t_start [s]":>11} {"t_end [s]":>11} '
                 f'{"displacement [m]":>20} {"predicted [m]":>20} {"rel_error":>10}')
    for row in rows:
        lines.append(f'{row["cycle"]:>5} {row["t_start"] - origin:>11.4f} '
                     f'{row["t_end"] - origin:>11.4f} '
                     f'{_number(row["displacement"], 20)} {_number(row["predicted"], 20)} '
                     f'{_number(row["rel_error"], 10, 3)}')
    return '\n'.join(lines)


def json_document(params: Dict[str, Any], prediction: Dict[str, Any],
                  rows: Sequence[Row]) -> Dict[str, Any]:
    """Build the `--json` object of `crawler simulate` and `crawler run`."""
    keys = ('cycle', 't_start', 't_end', 'displacement', 'predicted', 'rel_error')
    return {'params': params,
            'prediction': {k: prediction[k] for k in
                           ('displacement', 'regime', 'equation', 'admissible')},
            'cycles': [{k: row[k] for k in keys} for row in rows]}


def prediction_dict(stroke: 'Stroke', friction: 'Friction') -> Dict[str, Any]:
    """Return the paper's prediction for a stroke on a law, as the `--json` prints it."""
    from crawler_ros.core.theory import predict
    return dataclasses.asdict(predict(stroke, friction))


def header(params: Dict[str, Any], stroke: 'Stroke') -> str:
    """Return a table's title: the stroke, its period and rate, the friction."""
    friction = ' '.join(f'{k.split(".")[1]}={params[k]!r}' for k in
                        ('friction.tau_minus', 'friction.tau_plus',
                         'friction.mu_minus', 'friction.mu_plus'))
    return (f'{stroke.kind}, N={stroke.n_segments}, period {stroke.period!r} s, '
            f'{params["gait.rate"]!r} setpoints/s; friction {friction}')
