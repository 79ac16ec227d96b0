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

"""Stress: `crawler run` again and again under adverse conditions; nothing may be lost.

Each run is a `crawler run ... --bag B` subprocess (fast mode: 20 cycles at 2000
setpoints/s, 40 001 setpoints; real time: 1 kHz), under one condition in turn:
  hog       a busy loop on each core for the whole run;
  twin      a second crawler (fast, recording) at the same time in another domain;
  slow_disk the recorder's write path stalls now and then (CRAWLER_RECORDER_STALL);
  sigstop   the recorder is stopped (SIGSTOP) for a second mid-run, then continued;
  all       all of these at once.
Every bag (the twin's too) is checked against the gait's schedule
(crawler_ros.bag.completeness): each stamped stream must hold every setpoint up to the
last cycle. Prints one line per run and a summary (runs, setpoints, lost); exit 1, with
a loud LOST line per short stream, if anything was lost or a run failed.
"""

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

from crawler_ros import harness
from crawler_ros.bag import completeness
from crawler_ros.harness import executable

CONDITIONS = ('hog', 'twin', 'slow_disk', 'sigstop', 'all')
# the slow disk: every 2 s the write path sleeps 0.4 s (the recorder falls behind)
STALL = '2.0:0.4'
HOG = 'import time\nend = time.monotonic() + {seconds}\nwhile time.monotonic() < end:\n    pass\n'


def claim_domain(avoid=()):
    """Claim a ROS domain of 50..101 with a lock file held while we run (as the tests do)."""
    claimed = harness.claim_domain(os.getpid() * 7, avoid)
    if claimed is None:
        raise SystemExit('stress: no free ROS domain in 50..101')
    return claimed


def crawler_run(domain: int, bag: str, fast: bool, cycles: int, rate: float, budget: float,
                env_extra=None):
    command = [executable('crawler'), 'run', '--json', '--cycles', str(cycles),
               '--bag', bag, '--set', f'gait.rate={rate!r}', '--timeout', str(budget)]
    command += ['--fast'] if fast else []
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_DOMAIN_ID=str(domain), **(env_extra or {}))
    return subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, env=env, start_new_session=True)


def recorder_of(process, timeout: float = 30.0):
    """Return the pid of the recorder that a `crawler run` process started, or None."""
    deadline = time.monotonic() + timeout
    target = executable('recorder')
    while time.monotonic() < deadline and process.poll() is None:
        for entry in os.listdir('/proc'):
            if not entry.isdigit():
                continue
            try:
                with open(f'/proc/{entry}/stat') as stat:
                    ppid = int(stat.read().rsplit(')', 1)[1].split()[1])
                with open(f'/proc/{entry}/cmdline', 'rb') as cmdline:
                    args = cmdline.read().split(b'\0')
            except (OSError, ValueError, IndexError):
                continue
            if ppid == process.pid and any(a.decode(errors='replace') == target
                                           for a in args[:2]):
                return int(entry)
        time.sleep(0.2)
    return None


def sigstop(process, after: float, seconds: float) -> str:
    """SIGSTOP the run's recorder `after` s after it started, SIGCONT it `seconds` later."""
    pid = recorder_of(process)
    if pid is None:
        return 'no recorder found'
    time.sleep(after)
    try:
        os.kill(pid, signal.SIGSTOP)
        time.sleep(seconds)
    finally:
        try:
            os.kill(pid, signal.SIGCONT)
        except ProcessLookupError:
            pass
    return f'recorder {pid} stopped {seconds} s'


def verdict(bag: str) -> tuple:
    """(setpoints expected, lost over every stream, lines) of a bag."""
    try:
        result = completeness.check(bag, through_end=True)
    except Exception as error:  # noqa: B902 - any unreadable bag is a failed run
        return 0, None, [f'{bag}: cannot check: {error}']
    setpoints = result.streams.get('/crawler/setpoints')
    expected = setpoints.expected() if setpoints is not None else 0
    return expected, result.missing, result.lines()


def one_run(k: int, condition: str, fast: bool, args, domains, work: str) -> dict:
    active = {'hog', 'twin', 'slow_disk', 'sigstop'} if condition == 'all' else {condition}
    cycles, rate = (args.cycles, args.rate) if fast else (args.rt_cycles, args.rt_rate)
    # the wall time a run may take (loaded: fast mode may crawl), start-up included
    budget = 60.0 + cycles * (10.0 if fast else 3.0)
    hogs = []
    if 'hog' in active:
        code = HOG.format(seconds=budget + 60.0)
        hogs = [subprocess.Popen([sys.executable, '-c', code]) for _ in range(os.cpu_count())]
    extra = ({'CRAWLER_RECORDER_STALL': STALL, 'CRAWLER_FAULTS': '1'}
             if 'slow_disk' in active else {})
    bag = os.path.join(work, f'run-{k}')
    started = time.monotonic()
    main = crawler_run(domains[0], bag, fast, cycles, rate, budget, extra)
    twin = (crawler_run(domains[1], bag + '-twin', True, args.cycles, args.rate,
                        60.0 + args.cycles * 10.0) if 'twin' in active else None)
    note = ''
    try:
        if 'sigstop' in active:
            note = sigstop(main, after=args.stop_after, seconds=1.0)
        runs = [(main, bag)] + ([(twin, bag + '-twin')] if twin else [])
        results = []
        for process, path in runs:
            try:
                _, err = process.communicate(timeout=budget + 120.0)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGINT)
                _, err = process.communicate(timeout=60.0)
            results.append((process.returncode, path, err))
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    row = {'run': k, 'mode': 'fast' if fast else 'real time', 'condition': condition,
           'seconds': round(time.monotonic() - started, 1), 'note': note, 'bags': []}
    for code, path, err in results:
        expected, lost, lines = verdict(path)
        row['bags'].append({'bag': os.path.basename(path), 'exit': code, 'setpoints': expected,
                            'lost': lost, 'short': lines,
                            'error': [x for x in err.splitlines() if 'error' in x][-2:]})
        if not args.keep and code == 0 and lost == 0:
            shutil.rmtree(path, ignore_errors=True)
    return row


def tally(name: str, bags: list) -> str:
    """Return the summary line of a group of runs: runs, setpoints, lost, failed."""
    return (f"{name}: {len(bags)} runs, {sum(b['setpoints'] for b in bags)} setpoints, "
            f"{sum(b['lost'] or 0 for b in bags)} lost, "
            f"{sum(b['exit'] != 0 for b in bags)} failed")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--fast-runs', type=int, default=30)
    parser.add_argument('--rt-runs', type=int, default=5)
    parser.add_argument('--cycles', type=int, default=20, help='fast-mode cycles')
    parser.add_argument('--rate', type=float, default=2000.0, help='fast-mode setpoints/s')
    parser.add_argument('--rt-cycles', type=int, default=5, help='real-time cycles (1 s)')
    parser.add_argument('--rt-rate', type=float, default=1000.0, help='real-time setpoints/s')
    parser.add_argument('--stop-after', type=float, default=8.0,
                        help='seconds after the recorder starts before its SIGSTOP')
    parser.add_argument('--conditions', nargs='+', choices=CONDITIONS, default=CONDITIONS)
    parser.add_argument('--json', metavar='FILE', help='also write the rows as JSON')
    parser.add_argument('--keep', action='store_true', help='keep the complete bags too')
    args = parser.parse_args(argv)
    first, lock_a = claim_domain()
    second, lock_b = claim_domain(avoid={first})
    work = tempfile.mkdtemp(prefix='crawler-stress-')
    print(f'stress: domains {first} and {second}, bags in {work}', flush=True)
    plan = [(True, c) for c in range(args.fast_runs)] + [(False, c) for c in range(args.rt_runs)]
    rows, failures = [], 0
    for k, (fast, n) in enumerate(plan):
        condition = args.conditions[n % len(args.conditions)]
        row = one_run(k, condition, fast, args, (first, second), work)
        rows.append(row)
        for b in row['bags']:
            bad = b['exit'] != 0 or b['lost'] != 0
            failures += bad
            print(f"run {k:3d} {row['mode']:9s} {condition:9s} {b['bag']:12s} exit {b['exit']} "
                  f"setpoints {b['setpoints']} lost {b['lost']} ({row['seconds']} s"
                  f"{', ' + row['note'] if row['note'] else ''})", flush=True)
            for line in b['short']:
                print(f'  LOST: {line}', flush=True)
            for line in b['error'] if b['exit'] != 0 else []:
                print(f'  {line}', flush=True)
    bags = [b for r in rows for b in r['bags']]
    for mode in ('fast', 'real time'):
        print(tally(mode, [b for r in rows if r['mode'] == mode for b in r['bags'][:1]]),
              flush=True)
    twins = [b for r in rows for b in r['bags'][1:]]
    if twins:
        print(tally('twins', twins), flush=True)
    if args.json:
        with open(args.json, 'w') as stream:
            json.dump(rows, stream, indent=1)
    lost = sum(b['lost'] or 0 for b in bags) + sum(b['lost'] is None for b in bags)
    if failures:
        print(f'stress: FAILED: {failures} of {len(bags)} runs lost samples or failed '
              f'({lost} samples lost); bags kept in {work}', flush=True)
        return 1
    print(f'stress: OK, {len(bags)} runs, nothing lost', flush=True)
    lock_a.close()
    lock_b.close()
    return 0


if __name__ == '__main__':
    sys.exit(main())
