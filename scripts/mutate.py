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
Mutation check: which test files catch a core whose results are off by 1e-11 or 1e-6.

For each mutation (scripts/mutate/sitecustomize.py: displacement, velocity, identified,
cycle_identified) and each relative scale, every test file runs with the perturbed core
(`pytest FILE -x`: it stops at its first failure). A file that fails is run again with
the mutation, and once without it: it has caught the mutation only if it fails both times
with it and passes without it (a multi-process test that fails once under load is said to
be flaky, not counted). The table says which files caught each mutation and with which test; the
processes the mutation reached are counted from CRAWLER_MUTATION_LOG. Exit 1 if a file of
REQUIRED did not catch its mutation (docs/testing.md says why those must).

Run: `make mutate` (about an hour on a quiet machine; MUTATE_ARGS='--files
test/test_theory.py' for one file), from the repo root with env.sh sourced.
"""

import argparse
import glob
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HOOK = os.path.join(ROOT, 'scripts', 'mutate')
KINDS = ('displacement', 'velocity', 'identified', 'cycle_identified')
SCALES = (1e-11, 1e-6)
# the linters read source text, never a number of the core
SKIP = ('test_flake8.py', 'test_pep257.py', 'test_copyright.py')
# The oracle tests: a closed form, or a bound that the core must meet to 1e-12 relative
# (docs/testing.md), so a perturbation of 1e-11 must fail them. At 1e-6 too.
REQUIRED = {
    'displacement': ('test_theory.py', 'test_paper.py', 'test_config.py', 'test_system.py',
                     'test_nodes.py', 'test_bag_playback.py', 'test_metrics.py',
                     'test_comparison.py', 'test_sweep.py'),
    'velocity': ('test_theory.py', 'test_exactness.py', 'test_batch.py', 'test_bag_playback.py',
                 'test_metrics.py'),
    'identified': ('test_identify.py',),
    'cycle_identified': ('test_nodes.py',),
}


def run_file(path: str, mutation: str, log: str, timeout: float) -> dict:
    """Run one test file (stopping at its first failure); return passed and what failed."""
    env = dict(os.environ, CRAWLER_MUTATION_LOG=log)
    env.pop('CRAWLER_MUTATION', None)
    if mutation:
        env['CRAWLER_MUTATION'] = mutation
        env['PYTHONPATH'] = os.pathsep.join(filter(None, [HOOK, env.get('PYTHONPATH')]))
    began = time.monotonic()
    try:
        result = subprocess.run(
            [sys.executable, '-m', 'pytest', path, '-x', '-q', '-rf', '--no-header',
             '-p', 'no:cacheprovider'], cwd=ROOT, env=env, capture_output=True, text=True,
            timeout=timeout)
        code, out = result.returncode, result.stdout
    except subprocess.TimeoutExpired as expired:
        code, out = -1, f'FAILED {path} - timed out after {timeout:.0f} s\n' + str(
            expired.stdout or '')
    failed = [line.split(' ', 1)[1] for line in out.splitlines() if line.startswith('FAILED ')]
    return {'passed': code == 0, 'failed': failed[:1], 'code': code,
            'seconds': round(time.monotonic() - began, 1)}


def reached(log: str) -> dict:
    """Return {program: processes} of the processes that applied the mutation."""
    programs = {}
    try:
        with open(log) as stream:
            for line in stream:
                pid, program, _ = line.split()
                program = 'pytest' if program == '__main__.py' else program
                programs.setdefault(program, set()).add(pid)
    except FileNotFoundError:
        pass
    return {program: len(pids) for program, pids in sorted(programs.items())}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--kinds', nargs='+', choices=KINDS, default=list(KINDS))
    parser.add_argument('--scales', nargs='+', type=float, default=list(SCALES))
    parser.add_argument('--files', nargs='+', default=None, help='test files (default: all '
                        'but the linters)')
    parser.add_argument('--timeout', type=float, default=1200.0, help='seconds per file')
    parser.add_argument('--json', default=None, help='also write the results here')
    args = parser.parse_args(argv)
    files = args.files or sorted(
        p for p in glob.glob(os.path.join(ROOT, 'test', 'test_*.py'))
        if os.path.basename(p) not in SKIP)
    files = [os.path.relpath(os.path.abspath(f), ROOT) for f in files]
    results, unmutated, failures = [], {}, []
    for kind in args.kinds:
        for scale in args.scales:
            mutation = f'{kind}:{scale!r}'
            with tempfile.NamedTemporaryFile(prefix='crawler-mutate-', suffix='.log') as log:
                caught = {}
                for path in files:
                    outcome = run_file(path, mutation, log.name, args.timeout)
                    if not outcome['passed']:
                        if run_file(path, mutation, log.name, args.timeout)['passed']:
                            outcome['flaky'] = True
                        if path not in unmutated:
                            unmutated[path] = run_file(path, '', os.devnull, args.timeout)
                        if not unmutated[path]['passed']:
                            outcome['unmutated_fails'] = unmutated[path]['failed']
                    caught[path] = outcome
                    verdict = ('passes' if outcome['passed'] else 'fails unmutated too'
                               if 'unmutated_fails' in outcome else 'flaky'
                               if 'flaky' in outcome else 'CAUGHT')
                    print(f'{mutation:28} {path:36} {verdict:20} {outcome["seconds"]:7.1f} s '
                          f'{" ".join(outcome["failed"])}', file=sys.stderr, flush=True)
                processes = reached(log.name)
            results.append({'mutation': mutation, 'kind': kind, 'scale': scale,
                            'files': caught, 'reached': processes})
            if not processes:
                # the hook found nothing to wrap (a renamed function): any 'catch' is an
                # import error, not the tests noticing a wrong number
                failures.append(f'{mutation}: no process applied it (is the patched name '
                                f'still in the core? scripts/mutate/sitecustomize.py)')
            for name in REQUIRED[kind]:
                path = os.path.join('test', name)
                if path in caught and not is_caught(caught[path]):
                    failures.append(f'{mutation}: {path} did not catch it')
    print(table(results, files))
    for line in failures:
        print(f'NOT CAUGHT: {line}')
    if args.json:
        with open(args.json, 'w') as stream:
            json.dump(results, stream, indent=1)
    print('mutate: ' + ('FAILED' if failures else 'every required file caught its mutation'))
    return 1 if failures else 0


def is_caught(outcome: dict) -> bool:
    """Tell whether a file caught its mutation: failed twice with it, passed without it."""
    return not (outcome['passed'] or 'unmutated_fails' in outcome or 'flaky' in outcome)


def table(results, files) -> str:
    """Markdown: a row per test file, a column per mutation (x: caught; ?: flaky or failing)."""
    head = '| test file | ' + ' | '.join(r['mutation'] for r in results) + ' |'
    rows = [head, '|' + '---|' * (len(results) + 1)]
    for path in files:
        cells = []
        for r in results:
            outcome = r['files'][path]
            cells.append('x' if is_caught(outcome) else '?' if not outcome['passed'] else '')
        rows.append(f'| {os.path.basename(path)} | ' + ' | '.join(cells) + ' |')
    rows.append('| processes reached | ' + ' | '.join(
        ', '.join(f'{k} {v}' for k, v in r['reached'].items()) or '-' for r in results) + ' |')
    return '\n'.join(rows)


if __name__ == '__main__':
    sys.exit(main())
