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
`crawler identify BAG [BAG ...]`: fit the substrate's friction law to measured cycles.

Each bag's odometry (the robot's: `--odom TOPIC`) is cut into cycles as the estimator
cuts it (core.estimation), each cycle tagged with the stroke in force; the cycles of
all bags are fitted together (core.identify). Nothing here imports rclpy.
"""

import json
import sys

from crawler_ros.bag.errors import BagError


def observations(path, odom_topic=None, clock_offset: float = 0.0):
    """
    Return (cycles as fit observations, the configured friction or None) of one bag.

    The gait and config come from the bag's own namespace (bag.names), the odometry from
    `odom_topic`, by default the odom of that namespace.
    """
    from crawler_ros.bag.names import namespace_of, topic as ns_topic
    from crawler_ros.bag.reader import read_messages, summary
    from crawler_ros.core import params as schema
    from crawler_ros.core.estimation import CycleTracker
    from crawler_ros.core.schedule import NS

    info = summary(path)
    namespace = namespace_of(info)
    gait_topic, config_topic = ns_topic(namespace, 'gait'), ns_topic(namespace, 'config')
    odom_topic = odom_topic or ns_topic(namespace, 'odom')
    names = {t.name for t in info.topics}
    if odom_topic not in names:
        raise BagError(f'bag {info.path} has no {odom_topic} (--odom names the robot odometry '
                       'topic)')
    tracker = CycleTracker()
    friction, configured = schema.build_friction(schema.DEFAULTS), None
    results = []
    offset = int(round(clock_offset * NS))
    topics = [odom_topic, gait_topic, config_topic]
    present = [t for t in topics if t in names]
    for topic, _, _, msg in read_messages(info.path, present):
        if topic == odom_topic:
            stamp = int(msg.header.stamp.sec) * NS + int(msg.header.stamp.nanosec) + offset
            results += tracker.add(stamp, float(msg.pose.pose.position.x), friction)
        elif topic == gait_topic:
            try:
                results += tracker.set_gait(json.loads(msg.data), friction)
            except (ValueError, KeyError, TypeError):
                continue
        elif configured is None:
            try:
                configured = schema.build_friction(dict(schema.DEFAULTS,
                                                        **json.loads(msg.data)))
            except (ValueError, TypeError):
                continue
    if not tracker.epochs:
        raise BagError(f'bag {info.path} has no usable {gait_topic}: the strokes are unknown')
    found = []
    for result in results:
        # the cycle ends at stamp_ns (exact): its epoch began before that
        end = result['stamp_ns'] - 1
        gait = tracker.epochs[max(s for s in tracker.epochs if s <= end)]
        found.append({'params': gait.params, 'measured': result['measured'],
                      'uncertainty': result['uncertainty'], 'cycle': result['cycle'],
                      'bag': str(info.path)})
    return found, configured


def add_parser(verbs):
    verb = verbs.add_parser(
        'identify', help='fit the friction law (its ratios) to the measured cycles of bags',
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
    verb.set_defaults(func=cmd_identify)


def cmd_identify(args) -> int:
    from crawler_ros.core import identify

    cycles, configured = [], None
    try:
        for bag in args.bags:
            found, friction = observations(bag, args.odom, args.clock_offset)
            cycles += found
            configured = configured or friction
    except BagError as error:
        print(f'crawler identify: error: {error}', file=sys.stderr)
        return 2
    model = args.model or (identify.default_model(configured) if configured else 'dry')
    try:
        result = identify.fit(cycles, model)
    except ValueError as error:
        print(f'crawler identify: error: {error}', file=sys.stderr)
        return 2
    document = result.to_json()
    if configured is not None:
        document['configured'] = identify.normalised(configured)
    if args.json:
        print(json.dumps(document, indent=2))
        return 0
    print(format_fit(document, len(args.bags)))
    return 0


def format_fit(document: dict, bags: int) -> str:
    lines = [f'model: {document["model"]} ({document["cycles"]} cycles from {bags} bag(s)), '
             'normalised law with 95 % intervals:']
    configured = document.get('configured', {})
    for name, entry in document['law'].items():
        extra = f'   configured {configured[name]!r}' if name in configured else ''
        lines.append(f'  {name:<10} {entry["value"]:.6g}  [{entry["low"]:.6g}, '
                     f'{entry["high"]:.6g}]{extra}')
    lines.append(f'residual rms: {document["residual_rms"]:.3g} m')
    following = document.get('next_experiment') or {}
    if following:
        lines.append(f'next experiment: {following["cycles"]} cycle(s) of '
                     f'{following["gait.type"]} with gait.amplitude='
                     f'{following["gait.amplitude"]!r} gait.period={following["gait.period"]!r}'
                     f' would take the sd of {following["coefficient"]} from '
                     f'{following["sd_now"]:.3g} to about {following["sd_after"]:.3g}')
    return '\n'.join(lines)
