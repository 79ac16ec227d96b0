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

The bag goes through the bag-to-tracker feed (bag/feed.py): its config, gait and odometry,
in bag order, as the node takes them. Each replayed cycle becomes the values of a
/crawler/progress status (core.contract.CycleResult.to_pairs: strings, `repr` precision,
as the node writes them) and is compared with the status recorded live, string for
string, together with the status's header stamp. Nothing here imports rclpy.
"""

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Union

from crawler_ros.bag.errors import BagError
from crawler_ros.core.contract import (ContractError, CycleResult, pairs_dict, stamp_ns,
                                       status_pairs)

PROGRESS = 'diagnostic_msgs/msg/DiagnosticArray'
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
class ReplayOutcome:
    """The outcome of a replay: both sets of statuses by cycle and where they differ."""

    bag: Path
    progress_topic: str = ''
    live: dict = field(default_factory=dict)
    replayed: dict = field(default_factory=dict)
    results: dict = field(default_factory=dict)   # cycle -> the replayed CycleResult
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


def status_values(result: CycleResult) -> dict:
    """Return a replayed cycle as the node publishes it, with its header stamp as a key."""
    values = dict(result.to_pairs())
    values[STAMP_KEY] = str(result.stamp_ns)
    return values


def reestimate(path: Union[str, Path], odom_topic: Optional[str] = None,
               clock_offset: float = 0.0) -> ReplayOutcome:
    """
    Re-run the estimator on a bag and compare with its /crawler/progress.

    Args:
        path: the bag directory.
        odom_topic: the odometry the estimator read (a robot's), default the bag's odom.
        clock_offset: the run's estimator.clock_offset [s].

    Returns:
        The comparison.

    Raises:
        BagError: the bag cannot be read, or lacks the odometry, the gait or the progress.
    """
    from crawler_ros.bag.feed import feed
    from crawler_ros.bag.names import CrawlerTopics
    from crawler_ros.bag.reader import expect_type, read_messages, summary
    info = summary(path)
    topics = CrawlerTopics.of(info)
    odom = odom_topic or topics.odom
    needed = (odom, 'nav_msgs/msg/Odometry'), (topics.gait, 'std_msgs/msg/String'), (
        topics.progress, PROGRESS)
    missing = [topic for topic, msgtype in needed if not expect_type(info, topic, msgtype)]
    if missing:
        raise BagError(f'bag {info.path} cannot be replayed: no {", ".join(missing)}')
    if not info.topic(topics.gait).count:
        raise BagError(f'bag {info.path} cannot be replayed: {topics.gait} has no message')
    fed = feed(info, odom, clock_offset)
    if not fed.epochs:
        raise BagError(f'bag {info.path} cannot be replayed: no usable {topics.gait} message')
    outcome = ReplayOutcome(info.path, topics.progress, friction=fed.friction.as_dict(),
                            friction_source=fed.friction_source, epochs=fed.epochs,
                            odometry=fed.odometry, ignored=list(fed.ignored))
    for _, _, _, msg in read_messages(info.path, [topics.progress]):
        _collect_live(outcome, msg)
    for result in fed.results:
        outcome.results[result.cycle] = result
        outcome.replayed[result.cycle] = status_values(result)
    outcome.differences += compare(outcome.live, outcome.replayed)
    return outcome


def _collect_live(outcome: ReplayOutcome, msg) -> None:
    stamp = str(stamp_ns(msg.header.stamp))
    for status in msg.status:
        try:
            values = pairs_dict(status_pairs(status), CycleResult.STATUS)
        except ContractError as error:
            outcome.differences.append(Difference(-1, '(status)', str(error), None))
            continue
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


def format_replay(outcome: ReplayOutcome) -> str:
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
        lines.append(f'identical: every value of {outcome.progress_topic} replayed to the last '
                     'digit')
        return '\n'.join(lines)
    lines.append(f'DIFFERENT: {len(outcome.differences)} value(s)')
    rows = [('cycle', 'key', 'live', 'replayed')] + [
        (str(d.cycle), d.key, '-' if d.live is None else d.live,
         '-' if d.replayed is None else d.replayed) for d in outcome.differences]
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    for row in rows:
        lines.append('  '.join(f'{text:<{w}}' for text, w in zip(row, widths)) + '  ' + row[3])
    return '\n'.join(lines)
