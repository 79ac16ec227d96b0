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

"""`crawler identify BAG [BAG ...]`: the friction law fitted to measured cycles (core.identify)."""

import argparse
import json
import sys

from crawler_ros.core.contract import IdentifiedLaw
from crawler_ros.verbs import add_verb, Subparsers


def add_parser(verbs: Subparsers) -> None:
    """Add `crawler identify`."""
    verb = add_verb(
        verbs, 'identify', main,
        help='fit the friction law (its ratios) to the measured cycles of bags',
        description='Fit the friction law (2.1), normalised (tau_minus + tau_plus = 1 with '
        'a yield part, else mu_minus + mu_plus = 1), to the cycles measured in one or more '
        'bags; 95 %% intervals, residuals, and the stroke that would shrink the widest '
        'interval most. See docs/real-robot.md for what is identifiable.')
    verb.add_argument('bags', nargs='+', metavar='BAG', help='bag directories')
    verb.add_argument('--odom', metavar='TOPIC',
                      help="the odometry topic (default: odom in the bag's namespace)")
    verb.add_argument('--model', choices=('dry', 'newtonian', 'bingham'),
                      help='law to fit (default: the kind of the law configured in the bag)')
    verb.add_argument('--clock-offset', type=float, default=0.0, metavar='S',
                      help='seconds added to the odometry stamps (estimator.clock_offset)')
    verb.add_argument('--json', action='store_true', help='print JSON instead of text')


def main(args: argparse.Namespace) -> int:
    """Fit the bags' cycles and print the law (exit 2 if too few strokes)."""
    from crawler_ros.bag.feed import bag_observations
    from crawler_ros.core import identify
    cycles, configured = [], None
    for bag in args.bags:
        found, friction = bag_observations(bag, args.odom, args.clock_offset)
        cycles += found
        configured = configured or friction
    model = args.model or (identify.default_model(configured) if configured else 'dry')
    try:
        law = identify.fit(cycles, model).record(configured)
    except ValueError as error:
        print(f'crawler identify: error: {error}', file=sys.stderr)
        return 2
    print(json.dumps(law.to_dict(), indent=2) if args.json else format_law(law, len(args.bags)))
    return 0


def format_law(law: IdentifiedLaw, bags: int) -> str:
    """
    Return the text form of an identified law.

    Args:
        law: the IdentifiedLaw (core.contract).
        bags: how many bags its cycles came from.

    Returns:
        The coefficients with their intervals, the residual RMS and the next experiment.
    """
    lines = [f'model: {law.model} ({law.cycles} cycles from {bags} bag(s)), '
             'normalised law with 95 % intervals:']
    configured = law.configured or {}
    for name, entry in law.law.items():
        extra = f'   configured {configured[name]!r}' if name in configured else ''
        lines.append(f'  {name:<10} {entry.value:.6g}  [{entry.low:.6g}, '
                     f'{entry.high:.6g}]{extra}')
    lines.append(f'residual rms: {law.residual_rms:.3g} m')
    following = law.next_experiment
    if following is not None:
        lines.append(f'next experiment: {following.cycles} cycle(s) of '
                     f'{following.gait_type} with gait.amplitude='
                     f'{following.amplitude!r} gait.period={following.period!r}'
                     f' would take the sd of {following.coefficient} from '
                     f'{following.sd_now:.3g} to about {following.sd_after:.3g}')
    return '\n'.join(lines)
