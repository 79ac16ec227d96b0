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
What `crawler design` reads and writes: its problem, its law, its params file and JSON.

The problem comes from a params file, the JSON document is docs/interfaces.md's; no
argparse, no rclpy. The law is the params file's friction, or the output of `crawler
identify --json` (its intervals feed a robust design). The params file written is one that
`crawler run`, `crawler simulate` and the launch file take as it is.
"""

import json
import os
import sys
from typing import Optional, Sequence, Tuple, TYPE_CHECKING

from crawler_ros.core import params as schema
from crawler_ros.core.hardware import NO_LIMIT

if TYPE_CHECKING:  # the designer (numpy, pycma) loads only when run
    from crawler_ros.design import Body, Design, LawSet, Limits

# An unset limit (its default) takes the designer's: L/N times these, and (L/N) per second.
DEFAULT_STRAIN = (0.5, 1.5)


def run(params_file: Optional[str], assignments: Sequence[str], law_file: Optional[str],
        objective: str, family: Optional[str], robust: bool, out: Optional[str],
        figure: Optional[str], max_period: float, seed: int, as_json: bool) -> int:
    """
    Design, write the params file and the figure, print the design; 0, or ParamError.

    Args:
        params_file: the ROS 2 params file (None: the defaults).
        assignments: `name=value` texts (--set).
        law_file: the JSON of `crawler identify --json`, or None (the params' friction).
        objective: speed, displacement or efficiency.
        family: one family, or None for all.
        robust: maximise the low quantile over the identified intervals.
        out: the params file to write, or None.
        figure: the PNG to write, or None (beside `out`).
        max_period: the longest cycle searched [s].
        seed: of the search.
        as_json: print the JSON document instead of text.
    """
    from crawler_ros.design import design
    flat = schema.load_file(params_file) if params_file else {}
    for text in assignments:
        name, value = schema.parse_assignment(text)
        flat[name] = value
    params = resolve(flat)
    law = read_law(law_file, params)
    body, limits = problem(params, max_period)
    for path in (out, figure):
        _writable(path)
    result = design(body, law, limits, objective, family, robust, seed,
                    progress=lambda line: print(f'crawler design: {line}', file=sys.stderr))
    document = to_json(result, law, limits, params)
    if out:
        write_params(out, flat, law, result.gait)
    figure = figure or (os.path.splitext(out)[0] + '.png' if out else None)
    if figure:
        from crawler_ros.design.figure import draw
        draw(result, body, law, limits, figure)
    print(json.dumps(document, indent=2) if as_json else format_design(document))
    return 0


def resolve(flat: dict) -> dict:
    """Return the parameters with the file's gait replaced by a valid placeholder."""
    # the file's own stroke does not matter: only body, friction, limits and gait.rate
    keep = {k: v for k, v in flat.items() if not k.startswith('gait.') or k == 'gait.rate'}
    return schema.resolve(keep)


def problem(params: dict, max_period: float = 60.0) -> Tuple['Body', 'Limits']:
    """Return the Body and the Limits of the parameters (unset limits take the defaults)."""
    from crawler_ros.design import Body, Limits
    n, length = params['body.segments'], params['body.length']
    share = length / n
    assumed = []
    low, high = params['commands.min_length'], params['commands.max_length']
    rate, force = params['commands.max_rate'], params['commands.max_force']
    if high >= NO_LIMIT:
        high = DEFAULT_STRAIN[1] * share
        assumed.append('commands.max_length')
    if low <= 0.0:
        low = min(DEFAULT_STRAIN[0] * share, 0.5 * high)
        assumed.append('commands.min_length')
    if rate >= NO_LIMIT:
        rate = share
        assumed.append('commands.max_rate')
    # design.check_inputs refuses limits that admit no stroke
    return (Body(n, length, params['gait.rate']),
            Limits(low, high, rate, None if force >= NO_LIMIT else force, tuple(assumed),
                   max_period))


def read_law(path: Optional[str], params: dict) -> 'LawSet':
    """Return the LawSet: the params file's friction, or the identified law of `path`."""
    from crawler_ros.core.contract import ContractError, IdentifiedLaw
    from crawler_ros.design import LawSet
    if path is None:
        return LawSet(schema.build_friction(params))
    try:
        with open(path, 'rb') as stream:
            identified = IdentifiedLaw.from_json(stream.read())
    except OSError as error:
        raise schema.ParamError(f'--law {path}: {error.strerror}') from None
    except ContractError as error:
        raise schema.ParamError(f'--law {path} is not the output of `crawler identify '
                                f'--json`: {error}') from None
    from crawler_ros.design.adapt import law_set
    return law_set(identified, f'--law {path}')


def _writable(path) -> None:
    if path and os.path.dirname(path) and not os.path.isdir(os.path.dirname(path)):
        raise schema.ParamError(f'{path}: its directory does not exist')


def write_params(path: str, flat: dict, law: 'LawSet', gait: dict) -> None:
    """Write the design as a ROS 2 params file: the input's parameters, the law, the gait."""
    import yaml
    values = {k: v for k, v in flat.items() if not k.startswith('gait.') or k == 'gait.rate'}
    values.update({f'friction.{k}': v for k, v in law.nominal.as_dict().items()})
    values.update(gait)
    tree = {}
    for name, value in sorted(values.items()):
        node = tree
        *groups, leaf = name.split('.')
        for group in groups:
            node = node.setdefault(group, {})
        node[leaf] = value
    with open(path, 'w') as stream:
        stream.write('# crawler design: a params file for crawler run, crawler simulate and '
                     'the launch file\n')
        yaml.safe_dump({'/**': {'ros__parameters': tree}}, stream, sort_keys=True,
                       default_flow_style=None, width=99)


def to_json(result: 'Design', law: 'LawSet', limits: 'Limits', params: dict) -> dict:
    """Return the document of docs/interfaces.md ("crawler design --json")."""
    law_part = dict(law.nominal.as_dict(), source=law.source)
    if law.intervals:
        law_part.update(model=law.model,
                        intervals={k: list(v) for k, v in law.intervals.items()})
    if result.robust:
        law_part['robust'] = result.robust
    baseline = dict(result.baseline)
    if baseline.get('value') is not None:
        baseline['gain'] = result.value - baseline['value']
    predicted = {k: result.predicted[k] for k in ('displacement_per_cycle', 'period', 'speed',
                                                  'efficiency', 'peak_force')}
    return {'objective': result.objective, 'value': result.value, 'law': law_part,
            'limits': {'commands.min_length': limits.low, 'commands.max_length': limits.high,
                       'commands.max_rate': limits.max_rate,
                       'commands.max_force': limits.max_force,
                       'assumed': list(limits.assumed), 'gait.rate': params['gait.rate'],
                       'max_period': limits.max_period},
            'stroke': {'family': result.family, 'gait': result.gait,
                       'description': result.stroke.describe(), 'notes': result.notes,
                       'families': result.families},
            'predicted': predicted, 'margins': result.margins, 'baseline': baseline,
            'evaluations': result.evaluations, 'seconds': result.seconds}


def format_design(document: dict) -> str:
    """Return the design's text: objective, stroke, speed [m/s], margins, evaluations."""
    p = document['predicted']
    lines = [f"{document['objective']}: {document['value']:.6g} with a "
             f"{document['stroke']['family']} stroke",
             f"  displacement per cycle {p['displacement_per_cycle']:.6g} m, period "
             f"{p['period']:.6g} s, speed {p['speed']:.6g} m/s"]
    base = document['baseline']
    if base.get('family'):
        lines.append(f"  baseline (best of the paper's families): {base['family']} "
                     f"{base['value']:.6g}")
    lines += [f'  margin {name}: {slack:.6g}' for name, slack in document['margins'].items()]
    lines += [f'  note: {note}' for note in document['stroke']['notes']]
    lines.append(f"  {document['evaluations']} evaluations in {document['seconds']:.3g} s")
    return '\n'.join(lines)
