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

"""`crawler`: the user's command. Each verb is a module of crawler_ros.verbs."""

import argparse
import importlib
import os
import signal
import sys
import threading
from typing import Optional, Sequence

from crawler_ros import dds
from crawler_ros.core.params import ParamError
from crawler_ros.verbs import VERBS


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of `crawler` and every verb."""
    parser = argparse.ArgumentParser(
        prog='crawler', description='Crawling on directional surfaces: simulate, run, '
        'record and check one-dimensional crawlers (Gidoni, Noselli, DeSimone 2014).')
    verbs = parser.add_subparsers(dest='verb', metavar='VERB')
    verbs.required = True
    for name in VERBS:
        importlib.import_module(f'crawler_ros.verbs.{name}').add_parser(verbs)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """
    Run one verb.

    Args:
        argv: the arguments (default: the process's).

    Returns:
        The verb's exit code; 2 for bad input (one line on stderr naming it), 130 on ^C,
        141 when stdout's reader has gone.
    """
    from crawler_ros.bag.errors import BagError
    from crawler_ros.harness import InstallError
    args = build_parser().parse_args(argv)
    # A shell starts a background job with SIGINT ignored, and Python keeps that: `crawler bag
    # play &` could not be stopped by the SIGINT that stops `ros2 bag play` (rclcpp installs
    # its handler whatever it inherits). rclpy's handlers chain to this one.
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.default_int_handler)
    dds.use_profile()  # every verb's DDS participants (bag play, run, bench): the profile
    try:
        return args.func(args)
    except (ParamError, BagError, InstallError) as error:
        name = ' '.join(n for n in ('crawler', args.verb, getattr(args, 'bag_verb', None)) if n)
        print(f'{name}: error: {error}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # `crawler bag info BAG | head`: the reader left; say nothing more (Python's advice:
        # stdout to devnull, so that the interpreter's final flush does not raise again)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, as a shell reports a process a closed pipe killed


if __name__ == '__main__':
    sys.exit(main())
