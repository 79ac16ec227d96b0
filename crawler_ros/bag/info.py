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
`crawler bag info BAG`: what a bag holds, its crawler's gait, parameters and cycles (no rclpy).

The gait and config are shown as recorded (the last one of each, in force at the end),
checked no further than JSON; completeness comes from bag/completeness.py.
"""

import datetime
import json
from pathlib import Path
from typing import Union

from crawler_ros.bag.errors import BagError
from crawler_ros.core.contract import (ContractError, GaitDescription, raw_json,
                                       SimulatorConfig, status_pairs)

STRING = 'std_msgs/msg/String'
DIAGNOSTIC_ARRAY = 'diagnostic_msgs/msg/DiagnosticArray'


def bag_info(path: Union[str, Path]) -> dict:
    """Summarize a bag as a JSON-able dict, with the crawler's gait, parameters, cycles."""
    from crawler_ros.bag.names import CrawlerTopics
    from crawler_ros.bag.reader import expect_type, read_messages, summary
    info = summary(path)
    topics = CrawlerTopics.of(info)
    result = {
        'path': str(info.path), 'storage': info.storage, 'files': list(info.files),
        'start_ns': info.start_ns, 'end_ns': info.end_ns, 'duration_s': info.duration_ns / 1e9,
        'messages': info.message_count,
        'topics': [{'name': t.name, 'type': t.msgtype, 'count': t.count,
                    'qos': _qos_text(t.qos)} for t in info.topics],
        'namespace': topics.namespace, 'gait': None, 'config': None, 'cycles': 0,
    }
    wanted = [name for name, msgtype in ((topics.gait, STRING), (topics.config, STRING),
                                         (topics.progress, DIAGNOSTIC_ARRAY))
              if expect_type(info, name, msgtype)]
    cycles, statuses = set(), 0
    for topic, _, _, msg in (read_messages(path, wanted) if wanted else ()):
        if topic == topics.progress:
            for status in msg.status:
                statuses += 1
                cycles.add(dict(status_pairs(status)).get('cycle', f'#{statuses}'))
            continue
        # shown as recorded (the last one wins: it was in force), checked no further
        key, record = (('gait', GaitDescription.RECORD) if topic == topics.gait else
                       ('config', SimulatorConfig.RECORD))
        try:
            result[key] = raw_json(msg.data, record)
        except ContractError:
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

    def walk(prefix: str, value: object) -> None:
        """Flatten `value` into `flat`, nested keys joined with dots under `prefix`."""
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
    if not result.get('streams'):
        return '- (no stamped crawler streams)'
    if result['complete'] is None:
        namespace = result.get('namespace', '/crawler').rstrip('/')
        return f'unknown (no {namespace}/gait: the schedule is not in the bag)'
    if result['complete']:
        count = sum(s['received'] for s in result['streams'].values())
        return (f'yes, every scheduled sample of {", ".join(result["streams"])} '
                f'({count} messages)')
    return f'no, {result["missing"]} scheduled samples missing'
