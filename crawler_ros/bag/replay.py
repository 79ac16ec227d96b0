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
`crawler bag replay BAG`: the estimator re-run offline on a bag, beside what it published.

The estimator's cycle accounting (`crawler_ros.core.estimation.CycleTracker`) is fed as the
node feeds it: /crawler/config (the friction in force), /crawler/gait and /crawler/odom in
bag order. Each replayed cycle becomes the values of a /crawler/progress status (decimal
strings, `repr` precision, as the node writes them) and is compared with the status
recorded live, string for string, together with the status's header stamp. Nothing here
imports rclpy.
"""

from dataclasses import dataclass, field
import json
from pathlib import Path
import sys
from typing import Optional

from crawler_ros.bag.errors import BagError

ODOM_TOPIC, GAIT_TOPIC = '/crawler/odom', '/crawler/gait'
CONFIG_TOPIC, PROGRESS_TOPIC = '/crawler/config', '/crawler/progress'
TYPES = {ODOM_TOPIC: 'nav_msgs/msg/Odometry', GAIT_TOPIC: 'std_msgs/msg/String',
         CONFIG_TOPIC: 'std_msgs/msg/String',
         PROGRESS_TOPIC: 'diagnostic_msgs/msg/DiagnosticArray'}
# The status's header stamp is compared as if it were one more key.
STAMP_KEY = 'header.stamp'
# The key of a difference that is a whole cycle, published or replayed only.
CYCLE_KEY = '(cycle)'


@dataclass(frozen=True)
class Difference:
    """One value that differs: the cycle, the key, the live and the replayed string."""

    cycle: int
    key: str
    live: Optional[str]
    replayed: Optional[str]


@dataclass
class Replay:
    """The outcome of a replay: both sets of statuses by cycle and where they differ."""

    bag: Path
    live: dict = field(default_factory=dict)
    replayed: dict = field(default_factory=dict)
    differences: list = field(default_factory=list)
    friction: dict = field(default_factory=dict)
    friction_source: str = ''
    epochs: int = 0
    odometry: int = 0
    ignored: list = field(default_factory=list)

    @property
    def identical(self) -> bool:
        """Tell whether every cycle and value matched to the last digit."""
        return not self.differences

    def to_json(self) -> dict:
        """Return a JSON-able dict (the `--json` output)."""
        cycles = sorted(set(self.live) | set(self.replayed))
        return {
            'bag': str(self.bag), 'identical': self.identical,
            'friction': self.friction, 'friction_source': self.friction_source,
            'gait_epochs': self.epochs, 'odometry_samples': self.odometry,
            'ignored': list(self.ignored),
            'cycles': [{'cycle': c, 'live': self.live.get(c), 'replayed': self.replayed.get(c)}
                       for c in cycles],
            'differences': [{'cycle': d.cycle, 'key': d.key, 'live': d.live,
                             'replayed': d.replayed} for d in self.differences],
        }


def status_values(result: dict) -> dict:
    """Return a tracker result as the node publishes it: strings, `repr` of numbers."""
    values = {k: v if isinstance(v, str) else repr(v) for k, v in result.items()
              if k != 'stamp_ns'}
    values[STAMP_KEY] = str(result['stamp_ns'])
    return values


def _stamp_ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def replay(path, odom_topic: Optional[str] = None, clock_offset: float = 0.0) -> Replay:
    """
    Re-run the estimator on a bag and compare with its /crawler/progress.

    The friction before the first /crawler/config of the bag is that config's (the node
    would use its own parameters, which a bag does not hold; `crawler run` gives every
    node the same). A BagError if the bag cannot be read or lacks the odometry, the gait
    or the progress topic.
    """
    from crawler_ros.bag.reader import expect_type, read_messages, summary
    from crawler_ros.core import params as schema
    from crawler_ros.core.estimation import CycleTracker

    from crawler_ros.bag.names import namespace_of, topic as ns_topic
    info = summary(path)
    bag = info.path
    # the crawler's topics under the bag's own namespace (default /crawler)
    ODOM_TOPIC, GAIT_TOPIC, CONFIG_TOPIC, PROGRESS_TOPIC = (  # noqa: N806
        ns_topic(namespace_of(info), leaf) for leaf in ('odom', 'gait', 'config', 'progress'))
    odom_topic = odom_topic or ODOM_TOPIC  # a robot's odometry: `--odom TOPIC`
    types = dict(zip((odom_topic, GAIT_TOPIC, CONFIG_TOPIC, PROGRESS_TOPIC), TYPES.values()))
    present = {topic: expect_type(info, topic, msgtype) for topic, msgtype in types.items()}
    missing = [t for t in (odom_topic, GAIT_TOPIC, PROGRESS_TOPIC) if not present[t]]
    if missing:
        raise BagError(f'bag {bag} cannot be replayed: no {", ".join(missing)}')
    if not info.topic(GAIT_TOPIC).count:
        raise BagError(f'bag {bag} cannot be replayed: {GAIT_TOPIC} has no message')
    topics = [t for t in types if present[t]]
    offset = round(clock_offset * 1_000_000_000)  # estimator.clock_offset
    outcome = Replay(bag)

    def friction_of(config: dict):
        return schema.build_friction(dict(schema.DEFAULTS, **config))

    friction, outcome.friction_source = friction_of({}), 'defaults (no /crawler/config)'
    if present[CONFIG_TOPIC]:
        for _, _, _, msg in read_messages(bag, [CONFIG_TOPIC]):
            try:
                friction = friction_of(json.loads(msg.data))
            except (ValueError, TypeError):
                continue
            outcome.friction_source = f'the first {CONFIG_TOPIC}, from the start'
            break

    tracker = CycleTracker()
    results = []
    for topic, _, timestamp, msg in read_messages(bag, topics):
        if topic == odom_topic:
            outcome.odometry += 1
            results += tracker.add(_stamp_ns(msg.header.stamp) + offset,
                                   float(msg.pose.pose.position.x), friction)
        elif topic == CONFIG_TOPIC:
            try:
                friction = friction_of(json.loads(msg.data))
            except (ValueError, TypeError) as error:  # the node ignores it too
                outcome.ignored.append(f'{topic} at {timestamp} ns: {error}')
        elif topic == GAIT_TOPIC:
            try:
                results += tracker.set_gait(json.loads(msg.data), friction)
                outcome.epochs += 1
            except (ValueError, KeyError, TypeError) as error:
                # the node ignores a malformed gait too
                outcome.ignored.append(f'{topic} at {timestamp} ns: {error!r}')
        else:
            _collect_live(outcome, msg)
    if not outcome.epochs:
        raise BagError(f'bag {bag} cannot be replayed: no usable {GAIT_TOPIC} message')
    outcome.friction = {k: getattr(friction, k)
                        for k in ('tau_minus', 'tau_plus', 'mu_minus', 'mu_plus')}
    for result in results:
        outcome.replayed[int(result['cycle'])] = status_values(result)
    outcome.differences += compare(outcome.live, outcome.replayed)
    return outcome


def _collect_live(outcome: Replay, msg) -> None:
    stamp = str(_stamp_ns(msg.header.stamp))
    for status in msg.status:
        values = {kv.key: kv.value for kv in status.values}
        if 'cycle' not in values:
            continue
        values[STAMP_KEY] = stamp
        try:
            cycle = int(values['cycle'])
        except ValueError:
            outcome.differences.append(Difference(-1, 'cycle', values['cycle'], None))
            continue
        known = outcome.live.setdefault(cycle, values)
        if known != values:
            # published twice, differently: the second one is a difference of its own
            outcome.differences += [Difference(cycle, f'{key} (published again)',
                                               known.get(key), values.get(key))
                                    for key in _keys(known, values)
                                    if known.get(key) != values.get(key)]


def _keys(first: dict, second: dict) -> list:
    return list(first) + [k for k in second if k not in first]


def compare(live: dict, replayed: dict) -> list:
    """Return the Differences between statuses by cycle (values as strings)."""
    differences = []
    for cycle in sorted(set(live) | set(replayed)):
        if cycle not in replayed:
            differences.append(Difference(cycle, CYCLE_KEY, 'published', None))
        elif cycle not in live:
            differences.append(Difference(cycle, CYCLE_KEY, None, 'replayed'))
        else:
            a, b = live[cycle], replayed[cycle]
            differences += [Difference(cycle, key, a.get(key), b.get(key))
                            for key in _keys(a, b) if a.get(key) != b.get(key)]
    return differences


def format_replay(outcome: Replay) -> str:
    """Return the text form: the cycles, then 'identical' or every difference."""
    lines = [f'bag:       {outcome.bag}',
             'friction:  ' + ' '.join(f'{k}={v!r}' for k, v in outcome.friction.items())
             + f' (from {outcome.friction_source})',
             f'replayed:  {outcome.odometry} odometry samples, {outcome.epochs} gait '
             f'epoch(s): {len(outcome.replayed)} cycle(s); {len(outcome.live)} published']
    lines += [f'ignored:   {text}' for text in outcome.ignored]
    lines.append(f'{"cycle":>5} {"measured [m]":>24} {"predicted [m]":>24} {"rel_error":>24}')
    for cycle in sorted(set(outcome.live) | set(outcome.replayed)):
        values = outcome.replayed.get(cycle) or outcome.live[cycle]
        lines.append(f'{cycle:>5} {values.get("measured", "-"):>24} '
                     f'{values.get("predicted", "-"):>24} {values.get("rel_error", "-"):>24}')
    if outcome.identical:
        lines.append(f'identical: every value of {PROGRESS_TOPIC} replayed to the last digit')
        return '\n'.join(lines)
    lines.append(f'DIFFERENT: {len(outcome.differences)} value(s)')
    rows = [('cycle', 'key', 'live', 'replayed')] + [
        (str(d.cycle), d.key, '-' if d.live is None else d.live,
         '-' if d.replayed is None else d.replayed) for d in outcome.differences]
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    for row in rows:
        lines.append('  '.join(f'{text:<{w}}' for text, w in zip(row, widths)) + '  ' + row[3])
    return '\n'.join(lines)


def cmd_replay(args) -> int:
    """Run `crawler bag replay BAG`: exit 0 if identical, 1 if not, 2 on a bad bag."""
    try:
        outcome = replay(args.bag, args.odom, args.clock_offset)
    except BagError as error:
        print(f'crawler bag replay: error: {error}', file=sys.stderr)
        return 2
    print(json.dumps(outcome.to_json(), indent=2) if args.json else format_replay(outcome))
    return 0 if outcome.identical else 1


def add_parser(bag_verbs) -> None:
    """Add the `replay` verb to the `crawler bag` sub-verbs."""
    verb = bag_verbs.add_parser(
        'replay', help='re-run the estimator offline on the recorded odometry and compare '
        'with what it published',
        description='Re-run the estimator on the bag (its /crawler/config, /crawler/gait and '
        '/crawler/odom, in bag order) and compare every cycle with the /crawler/progress '
        'status recorded live, to the last digit. Exit 0 if identical, 1 if not, 2 on a bag '
        'that cannot be replayed.')
    verb.add_argument('bag', metavar='BAG', help='bag directory')
    verb.add_argument('--json', action='store_true', help='print JSON instead of text')
    verb.add_argument('--odom', metavar='TOPIC',
                      help="the odometry the estimator read (default: the bag's odom)")
    verb.add_argument('--clock-offset', type=float, default=0.0, metavar='S',
                      help='the estimator.clock_offset of the run [s]')
    verb.set_defaults(func=cmd_replay)
