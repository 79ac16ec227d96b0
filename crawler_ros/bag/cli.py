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
The `crawler bag` verbs: info, repair and play (rclpy is imported by `play` only, when it runs).

A bag error is one line on stderr and exit code 2. A module `crawler_ros.bag.replay` with
an `add_parser(bag_verbs)` function, if present, adds its verb beside these.
"""

import argparse
import datetime
import importlib
import json
import sys

from crawler_ros.bag.errors import BagError

GAIT_TOPIC, CONFIG_TOPIC, PROGRESS_TOPIC = '/crawler/gait', '/crawler/config', '/crawler/progress'
STRING = 'std_msgs/msg/String'
DIAGNOSTIC_ARRAY = 'diagnostic_msgs/msg/DiagnosticArray'


def add_parser(verbs) -> None:
    """Add the `bag` verb and its sub-verbs to the `crawler` command's subparsers."""
    bag = verbs.add_parser('bag', help='inspect, repair and play back recorded bags',
                           description='Inspect, repair and play back rosbag2 bags.')
    sub = bag.add_subparsers(dest='bag_verb', metavar='BAG_VERB')
    sub.required = True

    info = sub.add_parser('info', help='topics, counts, duration; the gait, parameters and '
                          'cycles recorded')
    info.add_argument('bag', metavar='BAG', help='bag directory')
    info.add_argument('--json', action='store_true', help='print JSON instead of text')
    info.set_defaults(func=cmd_info)

    repair = sub.add_parser('repair', help='rebuild metadata.yaml of a bag whose recorder '
                            'was killed, keeping every readable file and complete MCAP chunk')
    repair.add_argument('bag', metavar='BAG', help='bag directory')
    repair.add_argument('--force', action='store_true',
                        help='rebuild even if the bag looks whole')
    repair.set_defaults(func=cmd_repair)

    play = sub.add_parser('play', help='publish the recorded messages again, with their '
                          'recorded timing and QoS')
    play.add_argument('bag', metavar='BAG', help='bag directory')
    play.add_argument('--rate', type=_positive, default=1.0, metavar='R',
                      help='playback speed factor (default 1.0)')
    play.add_argument('--topics', nargs='+', metavar='T', help='only these topics')
    play.add_argument('--loop', action='store_true', help='play again and again')
    play.add_argument('--wait', type=float, default=1.0, metavar='S',
                      help='seconds to wait for subscribers before playing (default 1.0)')
    play.set_defaults(func=cmd_play)

    for extension in _extensions():
        extension(sub)


def _extensions():
    try:
        replay = importlib.import_module('crawler_ros.bag.replay')
    except ModuleNotFoundError as error:
        if error.name != 'crawler_ros.bag.replay':
            raise
        return []
    return [replay.add_parser]


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number: {text!r}') from None
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f'must be > 0, got {text}')
    return value


def _fail(verb: str, error: Exception) -> int:
    print(f'crawler bag {verb}: error: {error}', file=sys.stderr)
    return 2


# -- info --------------------------------------------------------------------------------

def bag_info(path) -> dict:
    """Summarize a bag as a JSON-able dict, with the crawler's gait, parameters, cycles."""
    from crawler_ros.bag.names import namespace_of, topic as ns_topic
    from crawler_ros.bag.reader import expect_type, read_messages, summary
    info = summary(path)
    namespace = namespace_of(info)
    GAIT_TOPIC, CONFIG_TOPIC, PROGRESS_TOPIC = (  # noqa: N806
        ns_topic(namespace, leaf) for leaf in ('gait', 'config', 'progress'))
    result = {
        'path': str(info.path), 'storage': info.storage, 'files': list(info.files),
        'start_ns': info.start_ns, 'end_ns': info.end_ns, 'duration_s': info.duration_ns / 1e9,
        'messages': info.message_count,
        'topics': [{'name': t.name, 'type': t.msgtype, 'count': t.count,
                    'qos': _qos_text(t.qos)} for t in info.topics],
        'namespace': namespace, 'gait': None, 'config': None, 'cycles': 0,
    }
    wanted = [name for name, msgtype in ((GAIT_TOPIC, STRING), (CONFIG_TOPIC, STRING),
                                         (PROGRESS_TOPIC, DIAGNOSTIC_ARRAY))
              if expect_type(info, name, msgtype)]
    cycles, statuses = set(), 0
    for topic, _, _, msg in (read_messages(path, wanted) if wanted else ()):
        if topic == PROGRESS_TOPIC:
            for status in msg.status:
                statuses += 1
                values = {kv.key: kv.value for kv in status.values}
                cycles.add(values.get('cycle', f'#{statuses}'))
        else:
            key = 'gait' if topic == GAIT_TOPIC else 'config'
            try:
                result[key] = json.loads(msg.data)  # the last one wins: it was in force
            except ValueError:
                raise BagError(f'{topic} in bag {info.path} is not JSON: '
                               f'{msg.data[:60]!r}') from None
    result['cycles'] = len(cycles)
    result.update(_completeness(path))
    return result


def _completeness(path) -> dict:
    """Whether the stamped crawler streams hold every sample the gait scheduled."""
    from crawler_ros.bag import completeness
    verdict = completeness.check(path)
    if not verdict.streams:
        return {'complete': None, 'missing': None, 'streams': {}, 'short': []}
    return {'complete': verdict.complete, 'missing': verdict.missing if verdict.gait else None,
            'streams': verdict.to_dict()['streams'], 'short': verdict.lines()}


def _qos_text(profiles) -> str:
    if not profiles:
        return '-'
    texts = sorted({f'{q.reliability.name.lower()}/{q.durability.name.lower()}'
                    for q in profiles})
    return ','.join(texts)


def _stroke_text(gait) -> str:
    if not isinstance(gait, dict):
        return json.dumps(gait)
    stroke = gait.get('stroke', {k: v for k, v in gait.items() if k != 'type'})
    kind = gait.get('type') or (stroke.get('type') if isinstance(stroke, dict) else None)
    return f'{kind or "?"} {json.dumps(stroke, sort_keys=True)}'


def _config_text(config) -> str:
    if not isinstance(config, dict):
        return json.dumps(config)
    flat = {}

    def walk(prefix, value):
        if isinstance(value, dict):
            for k, v in value.items():
                walk(f'{prefix}.{k}' if prefix else k, v)
        else:
            flat[prefix] = value
    walk('', config)
    return ' '.join(f'{k}={v!r}' for k, v in sorted(flat.items()))


def format_info(result: dict) -> str:
    """Return the text form of `bag_info`."""
    start = datetime.datetime.fromtimestamp(result['start_ns'] / 1e9, datetime.timezone.utc)
    lines = [
        f'bag:        {result["path"]}',
        f'storage:    {result["storage"]} ({len(result["files"])} file(s))',
        f'duration:   {result["duration_s"]:.3f} s, from {start.isoformat()}',
        f'messages:   {result["messages"]}',
        f'topics:     {len(result["topics"])}',
    ]
    width = max([len(t['name']) for t in result['topics']] + [5])
    type_width = max([len(t['type']) for t in result['topics']] + [4])
    for topic in result['topics']:
        lines.append(f'  {topic["name"]:<{width}}  {topic["type"]:<{type_width}}  '
                     f'{topic["count"]:>8}  {topic["qos"]}')
    namespace = result.get('namespace', '/crawler').rstrip('/')
    lines.append(f'namespace:  {namespace or "/"}')
    lines.append('stroke:     ' + (_stroke_text(result['gait']) if result['gait'] is not None
                                   else f'- (no {namespace}/gait)'))
    lines.append('parameters: ' + (_config_text(result['config'])
                                   if result['config'] is not None
                                   else f'- (no {namespace}/config)'))
    lines.append(f'cycles:     {result["cycles"]} (statuses on {namespace}/progress)')
    lines.append('complete:   ' + _complete_text(result))
    lines += [f'  {line}' for line in result.get('short', [])]
    return '\n'.join(lines)


def _complete_text(result: dict) -> str:
    if result.get('complete') is None:
        return '- (no stamped crawler streams)'
    if result['complete']:
        count = sum(s['received'] for s in result['streams'].values())
        return (f'yes, every scheduled sample of {", ".join(result["streams"])} '
                f'({count} messages)')
    if result['missing'] is None:
        return f'unknown (no {GAIT_TOPIC}: the schedule is not in the bag)'
    return f'no, {result["missing"]} scheduled samples missing'


def cmd_info(args) -> int:
    """Run `crawler bag info BAG`."""
    try:
        result = bag_info(args.bag)
    except BagError as error:
        return _fail('info', error)
    print(json.dumps(result, indent=2) if args.json else format_info(result))
    return 0


# -- repair ------------------------------------------------------------------------------

def cmd_repair(args) -> int:
    """Run `crawler bag repair BAG`."""
    from crawler_ros.bag.recovery import repair
    try:
        report = repair(args.bag, force=args.force)
    except BagError as error:
        return _fail('repair', error)
    print(report.summary())
    return 0


# -- play --------------------------------------------------------------------------------

def cmd_play(args) -> int:
    """Run `crawler bag play BAG`."""
    try:
        from crawler_ros.bag.play import play
        count = play(args.bag, rate=args.rate, topics=args.topics, loop=args.loop,
                     wait=max(0.0, args.wait))
    except BagError as error:
        return _fail('play', error)
    except KeyboardInterrupt:
        return 130
    print(f'played {count} messages')
    return 0
