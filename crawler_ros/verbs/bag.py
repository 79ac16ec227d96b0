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
`crawler bag info|repair|play|replay BAG`: inspect, repair, play back and re-estimate bags.

rclpy is imported by `play` only, when it runs (bag/playback.py); the others read bags
offline (bag/info.py, bag/recovery.py, bag/reestimate.py).
"""

import argparse
import json

from crawler_ros.verbs import add_verb, bag_argument, Subparsers


def add_parser(verbs: Subparsers) -> None:
    """Add `crawler bag` and its sub-verbs."""
    bag = verbs.add_parser('bag', help='inspect, repair and play back recorded bags',
                           description='Inspect, repair and play back rosbag2 bags.')
    sub = bag.add_subparsers(dest='bag_verb', metavar='BAG_VERB')
    sub.required = True
    bag_argument(add_verb(sub, 'info', info_main, help='topics, counts, duration; the gait, '
                          'parameters and cycles recorded'))
    repair = add_verb(sub, 'repair', repair_main, help='rebuild metadata.yaml of a bag whose '
                      'recorder was killed, keeping every readable file and complete MCAP '
                      'chunk')
    bag_argument(repair, json_help='')
    repair.add_argument('--force', action='store_true',
                        help='rebuild even if the bag looks whole')
    _add_play(sub)
    _add_replay(sub)


def _add_play(sub: Subparsers) -> None:
    play = add_verb(sub, 'play', play_main, help='publish the recorded messages again, with '
                    'their recorded timing and QoS')
    bag_argument(play, json_help='')
    play.add_argument('--rate', type=_positive, default=1.0, metavar='R',
                      help='playback speed factor (default 1.0)')
    play.add_argument('--topics', nargs='+', metavar='T', help='only these topics')
    play.add_argument('--loop', action='store_true', help='play again and again')
    play.add_argument('--wait', type=float, default=1.0, metavar='S',
                      help='seconds to wait for subscribers before playing (default 1.0); '
                      'with --wait-for-subscribers, at most')
    play.add_argument('--wait-for-subscribers', action='store_true',
                      help='play as soon as every played topic has a matched subscriber')


def _add_replay(sub: Subparsers) -> None:
    verb = add_verb(
        sub, 'replay', replay_main, help='re-run the estimator offline on the recorded '
        'odometry and compare with what it published',
        description='Re-run the estimator on the bag (its /crawler/config, /crawler/gait and '
        '/crawler/odom, in bag order) and compare every cycle with the /crawler/progress '
        'status recorded live, to the last digit. Exit 0 if identical, 1 if not, 2 on a bag '
        'that cannot be replayed.')
    bag_argument(verb)
    verb.add_argument('--odom', metavar='TOPIC',
                      help="the odometry the estimator read (default: the bag's odom)")
    verb.add_argument('--clock-offset', type=float, default=0.0, metavar='S',
                      help='the estimator.clock_offset of the run [s]')


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number: {text!r}') from None
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f'must be > 0, got {text}')
    return value


def info_main(args: argparse.Namespace) -> int:
    """Print what the bag holds."""
    from crawler_ros.bag.info import bag_info, format_info
    result = bag_info(args.bag)
    print(json.dumps(result, indent=2) if args.json else format_info(result))
    return 0


def repair_main(args: argparse.Namespace) -> int:
    """Rebuild the bag's metadata; print what was kept."""
    from crawler_ros.bag.recovery import repair
    print(repair(args.bag, force=args.force).summary())
    return 0


def play_main(args: argparse.Namespace) -> int:
    """Publish the bag again; print how many messages."""
    from crawler_ros.bag.playback import play
    count = play(args.bag, rate=args.rate, topics=args.topics, loop=args.loop,
                 wait=max(0.0, args.wait), subscribed=args.wait_for_subscribers)
    print(f'played {count} messages')
    return 0


def replay_main(args: argparse.Namespace) -> int:
    """Re-run the estimator on the bag: exit 0 if identical, 1 if not."""
    from crawler_ros.bag.reestimate import format_replay, reestimate
    outcome = reestimate(args.bag, args.odom, args.clock_offset)
    print(json.dumps(outcome.to_json(), indent=2) if args.json
          else format_replay(outcome))
    return 0 if outcome.identical else 1
