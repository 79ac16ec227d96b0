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
`crawler paper`: the paper's results by simulation, beside its closed forms.

Writes DIR/README.md (markdown tables, figures embedded by relative links) and the PNG
figures into DIR, and with --json DIR/paper.json with every number. Each item compares the
exact simulator of crawler_ros.core with the closed forms of crawler_ros.core.theory; the
paper's errors found by the cross-checks (docs/paper-notes.md) come last, each with the
simulation that shows it. matplotlib and the sweeps are imported when `write_paper` runs
(the verb: verbs/paper.py), not when `crawler` builds its parser.
"""

import importlib
import json
import os
import sys
import time
from typing import TYPE_CHECKING

if TYPE_CHECKING:    # nothing of the report is imported before write_paper runs
    from crawler_ros.paper.grids import Grids

# (module, function) of every item, in the order of the report
ITEMS = [
    ('crawler_ros.paper.section3', 'table1', 'Table 1 (breather velocity)'),
    ('crawler_ros.paper.section3', 'breathing', '(3.15), (3.17) (breathing cycles)'),
    ('crawler_ros.paper.section3', 'composite', 'section 3.3 (composite stride map)'),
    ('crawler_ros.paper.section4', 'fig6', 'Fig. 6 (stick-slip waves)'),
    ('crawler_ros.paper.section4', 'fig7', 'Fig. 7 (Newtonian sliding waves)'),
    ('crawler_ros.paper.section4', 'table2', 'Table 2 (regime map)'),
    ('crawler_ros.paper.section4', 'convergence', 'convergence in N'),
    ('crawler_ros.paper.errata', 'errata', 'errata'),
]


class _Progress:
    """Item i/n and elapsed time on stderr; long sweeps report every few seconds."""

    def __init__(self, total: int, stream=sys.stderr):
        self.total, self.stream = total, stream
        self.start = self.last = time.monotonic()
        self.index, self.title, self.item_start = 0, '', self.start

    def elapsed(self) -> float:
        """Return the seconds since the report started."""
        return time.monotonic() - self.start

    def item(self, title: str) -> None:
        """Announce the next item."""
        self.index += 1
        self.title, self.item_start = title, time.monotonic()
        self._say(f'[{self.index}/{self.total}] {title} ...')

    def done(self) -> None:
        """Report the current item done, with its time."""
        took = time.monotonic() - self.item_start
        self._say(f'[{self.index}/{self.total}] {self.title}: {took:.1f} s')

    def tick(self, done: int, total: int) -> None:
        """Report `done` of `total` simulations, every few seconds at most."""
        now = time.monotonic()
        if now - self.last >= 5.0 and done < total:
            self._say(f'[{self.index}/{self.total}] {self.title}: {done}/{total} simulations')

    def _say(self, text: str) -> None:
        self.last = time.monotonic()
        print(f'{text} (elapsed {self.elapsed():.1f} s)', file=self.stream, flush=True)


def write_paper(out: str, quick: bool = False, with_json: bool = False) -> tuple:
    """
    Run every item; write README.md, the figures and (with_json) paper.json into `out`.

    Args:
        out: the output directory (created if needed).
        quick: coarser grids and fewer segments.
        with_json: also write paper.json with the numbers of every item.

    Returns:
        (the README's path, the count of figures, the seconds it took).

    Raises:
        OSError: `out` cannot be created.
    """
    from crawler_ros.paper.grids import grids as make_grids
    from crawler_ros.paper.output import jsonable
    os.makedirs(out, exist_ok=True)
    grids = make_grids(quick)
    progress = _Progress(len(ITEMS))
    print(f'crawler paper: {"quick" if quick else "full"} report into {out} ({len(ITEMS)} '
          'items)', file=sys.stderr, flush=True)
    sections = []
    for module, name, label in ITEMS:
        progress.item(label)
        sections.append(getattr(importlib.import_module(module), name)(grids, out, progress))
        progress.done()
    elapsed = progress.elapsed()
    figures = [f for s in sections for f in s.figures]
    readme = os.path.join(out, 'README.md')
    with open(readme, 'w', encoding='utf-8') as stream:
        stream.write(_readme(sections, grids, elapsed))
    if with_json:
        document = {
            'command': 'crawler paper' + (' --quick' if quick else ''),
            'quick': quick, 'elapsed_s': elapsed, 'grids': vars_of(grids),
            'figures': figures,
            'summary': [dict(vars(row), item=s.key) for s in sections for row in s.summary],
            'items': {s.key: s.data for s in sections}}
        with open(os.path.join(out, 'paper.json'), 'w', encoding='utf-8') as stream:
            json.dump(jsonable(document), stream, indent=1)
    return readme, len(figures), elapsed


def vars_of(grids: 'Grids') -> dict:
    """Return the grids as a dict (a frozen dataclass)."""
    import dataclasses
    return dataclasses.asdict(grids)


def _readme(sections, grids, elapsed: float) -> str:
    from crawler_ros.paper.output import diff, markdown_table
    mode = ('quick (`--quick`: coarser grids, fewer segments)' if grids.quick
            else 'full')
    head = [
        '# Crawling on directional surfaces, reproduced by simulation',
        '',
        'Gidoni, Noselli, DeSimone, *Crawling on directional surfaces* (2014), item by item: '
        'the exact simulator of `crawler_ros.core` (force balance (2.6) solved in closed form '
        'at every instant, integrated exactly between setpoints) beside the closed forms of '
        '`crawler_ros.core.theory`, and their difference. Units: L = 1 m, c = 1 m/s; a law '
        'is written (tau_-, tau_+, mu_-, mu_+) in N/m and N s/m^2. docs/paper-notes.md '
        'explains the findings; the errata section below shows each with its simulation.',
        '',
        f'Generated by `crawler paper{" --quick" if grids.quick else ""}` ({mode} grids, '
        f'{elapsed:.0f} s on this machine). Square waves run on N segments (N -> infinity is '
        "the paper's continuum): Fig. 6 uses N = "
        f'{grids.fig6_segments}, Fig. 7 N = {grids.fig7_segments} and {2 * grids.fig7_segments} '
        f'(Richardson-extrapolated), Table 2 N = {grids.regime_segments}. Regenerate with '
        '`crawler paper --out DIR` (`--quick`: coarser grids; `--json`: also DIR/paper.json '
        'with every number).',
        '',
        '## Summary',
        '',
    ]
    rows = [[s.short or s.title, row.equation, row.what, str(row.points), diff(row.worst),
             row.verdict] for s in sections for row in s.summary]
    head.append(markdown_table(['item', 'equation', 'compared', 'points',
                                'worst difference', 'verdict'], rows))
    head.append('')
    head.append('Worst difference: absolute in m (or m/s) unless the item says relative.')
    head.append('')
    body = [s.markdown() for s in sections]
    return '\n'.join(head) + '\n' + '\n'.join(body)
