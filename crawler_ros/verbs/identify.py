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
`crawler identify BAG [BAG ...]`: the friction law fitted to measured cycles.

Each bag goes through the bag-to-tracker feed (bag/feed.bag_observations), as `crawler bag
replay` takes it; the cycles of all bags are fitted together, every model they admit, and
compared (core.comparison.identified_law); the next experiment keeps to the hardware limits
recorded in the bags (or `--params`, `--set`: inputs.hardware_limits) and to the sensor
their odometry shows.
"""

import argparse
import sys

from crawler_ros.core.contract import Comparison, IdentifiedLaw, NextExperiment
from crawler_ros.verbs import add_verb, override_arguments, Subparsers


def add_parser(verbs: Subparsers) -> None:
    """Add `crawler identify`."""
    verb = add_verb(
        verbs, 'identify', main,
        help='fit the friction law (its ratios) to the measured cycles of bags',
        description='Fit every friction model (2.1) the cycles measured in one or more bags '
        'admit (dry, newtonian, bingham), normalised (tau_minus + tau_plus = 1 with a yield '
        'part, else mu_minus + mu_plus = 1), and compare them by their residuals with the '
        'degrees of freedom counted; 95 %% intervals, residuals, and the stroke within the '
        "hardware's limits and the sensor's rate that would shrink the widest interval most. "
        'See docs/real-robot.md for what is identifiable.')
    verb.add_argument('bags', nargs='+', metavar='BAG', help='bag directories')
    verb.add_argument('--odom', metavar='TOPIC',
                      help="the odometry topic (default: odom in the bag's namespace)")
    verb.add_argument('--model', choices=('dry', 'newtonian', 'bingham'),
                      help='law to report (default: the one the comparison prefers)')
    verb.add_argument('--clock-offset', type=float, default=0.0, metavar='S',
                      help='seconds added to the odometry stamps (estimator.clock_offset)')
    override_arguments(
        verb, 'ROS 2 params file whose commands.* limits bound the next experiment (over '
        'the limits recorded in the bags)',
        'one hardware limit, e.g. --set commands.max_rate=0.5 (over --params and the bags)')
    verb.add_argument('--json', action='store_true', help='print JSON instead of text')


def main(args: argparse.Namespace) -> int:
    """Fit and compare the bags' cycles; print the law (exit 2 if none can be had)."""
    from crawler_ros.bag.feed import bag_observations
    from crawler_ros.core.comparison import identified_law
    from crawler_ros.inputs import hardware_limits
    cycles, configured, odometry = [], None, None
    for bag in args.bags:
        found, friction, seen = bag_observations(bag, args.odom, args.clock_offset)
        cycles += found
        configured = configured or friction
        if seen is not None:
            odometry = seen if odometry is None else odometry.merged(seen)
    limits = hardware_limits(cycles, args.params, args.set)
    if not cycles:
        print('crawler identify: error: no cycle closed in the bags (too few samples at the '
              'boundaries, or no gait)', file=sys.stderr)
        return 2
    result = identified_law(cycles, args.model, configured, limits, odometry)
    if args.model and not result.fitted:
        print(f'crawler identify: error: {result.reason}', file=sys.stderr)
        return 2
    print(result.to_json(indent=2) if args.json else format_fit(result, len(args.bags)))
    return 0


def format_fit(result: IdentifiedLaw, bags: int) -> str:
    """Return the text of an IdentifiedLaw: the law, the comparison, the experiments."""
    lines = [f'model: {result.model} ({result.cycles} cycles from {bags} bag(s)), ']
    if result.fitted:
        lines[0] += 'normalised law with 95 % intervals:'
        configured = result.configured or {}
        for name, coefficient in result.law.items():
            extra = f'   configured {configured[name]!r}' if name in configured else ''
            lines.append(f'  {name:<10} {coefficient.shown()}{extra}')
        lines.append(f'residual rms: {result.residual_rms:.3g} m')
    else:
        lines[0] += f'not identifiable: {result.reason}'
    if result.comparison is not None:
        lines += format_comparison(result.comparison)
    following = result.next_experiment
    if following is not None:
        lines.append(format_next(following))
    return '\n'.join(lines)


def format_comparison(comparison: Comparison) -> list:
    """Return the comparison's lines: each model's chi2, the verdict, the separation."""
    noise = ("the cycles' stated uncertainties" if comparison.noise == 'stated'
             else 'the scatter of the residuals')
    if comparison.noise == 'stated' and comparison.noise_scale and comparison.noise_scale > 1:
        noise += f' x {comparison.noise_scale ** 0.5:.3g} (the residuals scatter more)'
    lines = [f'models compared (noise from {noise}; {comparison.residual_dof} residual dof):']
    for score in comparison.models:
        if not score.admitted:
            lines.append(f'  {score.model:<10} not admitted: {score.reason}')
            continue
        what = 'chi2' if comparison.noise == 'stated' else 'residual sum of squares'
        unit = '' if comparison.noise == 'stated' else ' m^2'
        note = '' if score.identified else f' ({score.reason})'
        lines.append(f'  {score.model:<10} {what} {score.chi2:.4g}{unit} with '
                     f'{score.coefficients} coefficient(s){note}')
    lines.append(comparison.verdict)
    separation = comparison.separation
    if separation is not None:
        told = ' and '.join(separation.models)
        if separation.possible:
            settings = ' '.join(f'{k}={v!r}' for k, v in separation.params.items())
            lines.append(f'to tell {told} apart: {separation.reason}: {settings}')
        else:
            lines.append(f'{told}: {separation.reason}')
    return lines


def format_next(following: NextExperiment) -> str:
    """Return the next experiment's line, with what bounded it."""
    text = (f'next experiment: {following.cycles} cycle(s) of {following.gait_type} with '
            f'gait.amplitude={following.amplitude!r} gait.period={following.period!r}')
    bounds = []
    limit = following.limits.get('commands.max_rate')
    if following.peak_rate is not None:
        bounds.append(f'peak rate {following.peak_rate:.4g} m/s' + (
            f' <= commands.max_rate {limit!r}' if limit is not None else
            ', no commands.max_rate known: --set it'))
    if following.samples_per_cycle is not None:
        bounds.append(f'{following.samples_per_cycle:.0f} odometry samples a cycle at the '
                      f'{following.limits["odometry.rate"]:.4g} Hz seen (period >= '
                      f'{following.limits["odometry.min_period"]:.3g} s), per-cycle '
                      f'uncertainty about {following.uncertainty:.2g} m')
    if bounds:
        text += ' (' + '; '.join(bounds) + ')'
    return (text + f' would take the sd of {following.coefficient} from '
            f'{following.sd_now:.3g} to about {following.sd_after:.3g} (linearised)')
