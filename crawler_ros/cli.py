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

"""`crawler`: the user's command (run, simulate, report, paper, bag)."""

import argparse
import dataclasses
import json
import sys

from crawler_ros import dds
from crawler_ros.core import params as schema


def _params_arguments(parser):
    parser.add_argument('--params', metavar='FILE',
                        help='ROS 2 params file (default: the embedded config/crawler.yaml)')
    parser.add_argument('--set', metavar='NAME=VALUE', action='append', default=[],
                        help='override one parameter, e.g. --set gait.type=square_wave')
    parser.add_argument('--cycles', type=int, metavar='N',
                        help='cycles to run (default: gait.cycles, or 3 if it is 0)')
    parser.add_argument('--json', action='store_true', help='print JSON instead of a table')


def resolve_params(args) -> dict:
    """Defaults, then the params file, then --set, checked as a whole."""
    overrides = schema.load_file(args.params) if args.params else {}
    for text in args.set:
        name, value = schema.parse_assignment(text)
        overrides[name] = value
    if args.cycles is not None:
        if args.cycles < 1:
            raise schema.ParamError(f'--cycles must be >= 1, got {args.cycles}')
        overrides['gait.cycles'] = args.cycles
    params = schema.resolve(overrides)
    if params['gait.cycles'] == 0:
        params['gait.cycles'] = 3
    return params


def prediction_dict(stroke, friction) -> dict:
    from crawler_ros.core.theory import predict
    return dataclasses.asdict(predict(stroke, friction))


def header(params: dict, stroke) -> str:
    friction = ' '.join(f'{k.split(".")[1]}={params[k]!r}' for k in
                        ('friction.tau_minus', 'friction.tau_plus',
                         'friction.mu_minus', 'friction.mu_plus'))
    return (f'{stroke.kind}, N={stroke.n_segments}, period {stroke.period!r} s, '
            f'{params["gait.rate"]!r} setpoints/s; friction {friction}')


def cycle_rows(schedule, x, cycles: int, predicted) -> list:
    """Table rows from x1 at every setpoint of a run that started at stamp 0."""
    from crawler_ros import tables
    n, ns = schedule.samples, 1e-9
    return [tables.cycle_row(c + 1, schedule.stamp_ns(c * n) * ns,
                             schedule.stamp_ns((c + 1) * n) * ns,
                             float(x[(c + 1) * n] - x[c * n]), predicted)
            for c in range(cycles)]


def cmd_simulate(args) -> int:
    from crawler_ros import tables
    from crawler_ros.core.schedule import run_cycles, Schedule
    params = resolve_params(args)
    stroke, friction = schema.build_stroke(params), schema.build_friction(params)
    prediction = prediction_dict(stroke, friction)
    schedule = Schedule.of(stroke, params['gait.rate'])
    x = run_cycles(schedule, friction, params['gait.cycles'])
    rows = cycle_rows(schedule, x, params['gait.cycles'], prediction['displacement'])
    if args.json:
        print(json.dumps(tables.json_document(params, prediction, rows), indent=2))
    else:
        title = 'crawler simulate: ' + header(params, stroke)
        print(tables.format_table(rows, prediction, title))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='crawler', description='Crawling on directional surfaces: simulate, run, '
        'record and check one-dimensional crawlers (Gidoni, Noselli, DeSimone 2014).')
    verbs = parser.add_subparsers(dest='verb', metavar='VERB')
    verbs.required = True
    simulate = verbs.add_parser('simulate', help='the exact core alone, no ROS: per-cycle '
                                'displacement beside the prediction of the paper')
    _params_arguments(simulate)
    simulate.set_defaults(func=cmd_simulate)
    for extension in _extensions():
        extension(verbs)
    return parser


def _extensions():
    """Verbs that live in their own modules (they import rclpy or matplotlib lazily)."""
    found = []
    for module in ('crawler_ros.run', 'crawler_ros.bag.cli', 'crawler_ros.report',
                   'crawler_ros.paper', 'crawler_ros.bench', 'crawler_ros.identify',
                   'crawler_ros.design.cli'):
        try:
            found.append(__import__(module, fromlist=['add_parser']).add_parser)
        except ModuleNotFoundError as error:
            if not error.name or not module.startswith(error.name):
                raise
    return found


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    dds.use_profile()  # every verb's DDS participants (bag play, run, bench): the profile
    try:
        return args.func(args)
    except schema.ParamError as error:
        print(f'crawler {args.verb}: error: {error}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == '__main__':
    sys.exit(main())
