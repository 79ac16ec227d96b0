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
Sections of the `crawler paper` report: markdown, figures and the numbers behind them.

A Section collects, in order, the paragraphs, tables and figures of one item of the paper,
the JSON-ready data of its points and a line for the summary table of README.md.
"""

from dataclasses import dataclass, field
import math
import os
from types import ModuleType
from typing import Any, Dict, List, Optional, Sequence, Tuple, TYPE_CHECKING, Union

from crawler_ros.core.arrays import FloatArray
from crawler_ros.core.friction import Friction
import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from matplotlib.figure import Figure

DPI = 100
FLOOR = 1e-17   # exact zeros are drawn here on logarithmic difference axes


def pyplot() -> ModuleType:
    """Import matplotlib's pyplot on the Agg backend, with the report's style."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    plt.rcParams.update({
        'font.size': 9, 'axes.titlesize': 9.5, 'axes.labelsize': 9, 'legend.fontsize': 7.5,
        'xtick.labelsize': 8, 'ytick.labelsize': 8, 'axes.grid': True, 'grid.alpha': 0.3,
        'lines.linewidth': 1.4, 'lines.markersize': 4.5, 'figure.dpi': DPI,
        'savefig.dpi': DPI, 'legend.framealpha': 0.85})
    return plt


def comparison_figure(columns: int, size: Sequence[float]) -> Tuple['Figure', Any]:
    """
    Make the figure of closed forms against simulations: a row above, their differences below.

    Args:
        columns: the panels side by side.
        size: the figure's (width, height) [in].

    Returns:
        The figure and its 2 x `columns` axes (one column: the two axes), the x axis shared
        and the difference row 1/3.2 of the height (ratios 2.2 : 1).
    """
    return pyplot().subplots(2, columns, figsize=size, sharex=True,
                             gridspec_kw={'height_ratios': [2.2, 1]}, constrained_layout=True)


def number(value: Optional[Union[float, int, bool]], digits: int = 6) -> str:
    """Format a number for a markdown table ('-' for None, nan or inf spelled out)."""
    if value is None:
        return '-'
    if isinstance(value, (bool, np.bool_)):
        return 'yes' if value else 'no'
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    value = float(value)
    if math.isnan(value):
        return 'nan'
    if math.isinf(value):
        return 'inf' if value > 0 else '-inf'
    if value == 0.0:
        return '0'
    return f'{value:.{digits}g}'


def diff(value: Optional[float]) -> str:
    """Format a difference: two significant digits, exponent form."""
    if value is None:
        return '-'
    value = float(value)
    if not math.isfinite(value):
        return number(value)
    return '0' if value == 0.0 else f'{value:.1e}'


def law_text(friction: Friction) -> str:
    """Write a law as (tau_-, tau_+, mu_-, mu_+), the notation of docs/paper-notes.md."""
    return '(' + ', '.join(f'{v:g}' for v in law_list(friction)) + ')'


def law_list(friction: Friction) -> List[float]:
    """Return [tau_-, tau_+, mu_-, mu_+] of a law."""
    return [friction.tau_minus, friction.tau_plus, friction.mu_minus, friction.mu_plus]


def markdown_table(header: Sequence[Any], rows: Sequence[Sequence[Any]]) -> str:
    """Build a markdown table from a header and rows of already formatted cells."""
    def cell(value: Any) -> str:
        """Return the cell as text, its pipes escaped."""
        return str(value).replace('|', '\\|')
    lines = ['| ' + ' | '.join(cell(c) for c in header) + ' |', '|' + '---|' * len(header)]
    lines += ['| ' + ' | '.join(cell(c) for c in row) + ' |' for row in rows]
    return '\n'.join(lines)


def jsonable(value: Any) -> Any:
    """Return `value` with numpy types converted and non-finite floats as None."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [jsonable(v) for v in value.tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


@dataclass
class Summary:
    """One row of the summary table: what was compared, the worst difference, the verdict."""

    what: str
    equation: str
    points: int
    worst: Optional[float]
    verdict: str


@dataclass
class Section:
    """One item of the report: markdown blocks in order, figures, data, summary rows."""

    key: str
    title: str
    out_dir: str
    short: str = ''
    blocks: List[str] = field(default_factory=list)
    figures: List[str] = field(default_factory=list)
    data: Dict[str, Any] = field(default_factory=dict)
    summary: List[Summary] = field(default_factory=list)

    def text(self, paragraph: str) -> None:
        """Add a paragraph (markdown)."""
        self.blocks.append(paragraph.strip())

    def table(self, header: Sequence[Any], rows: Sequence[Sequence[Any]],
              caption: str = '') -> None:
        """Add a markdown table, optionally preceded by a caption line."""
        block = markdown_table(header, rows)
        self.blocks.append(f'{caption.strip()}\n\n{block}' if caption else block)

    def figure(self, fig: 'Figure', name: str, caption: str) -> None:
        """Save `fig` as out_dir/name (PNG), embed it with a relative link, close it."""
        path = os.path.join(self.out_dir, name)
        fig.savefig(path, dpi=DPI)
        import matplotlib.pyplot as plt
        plt.close(fig)
        self.figures.append(name)
        italic = caption.replace('*', '\\*')
        self.blocks.append(f'![{caption}]({name})\n\n*{italic}*')

    def add_summary(self, what: str, equation: str, points: int, worst: Optional[float],
                    verdict: str) -> None:
        """Add a row to the summary table of README.md."""
        self.summary.append(Summary(what, equation, points, worst, verdict))

    def markdown(self) -> str:
        """Return the section as markdown, headed by its title."""
        return f'## {self.title}\n\n' + '\n\n'.join(self.blocks) + '\n'


def log_floor(values: npt.ArrayLike) -> FloatArray:
    """Return |values| with exact zeros raised to FLOOR, for logarithmic axes."""
    return np.maximum(np.abs(np.asarray(values, dtype=float)), FLOOR)


def richardson(coarse: npt.ArrayLike, fine: npt.ArrayLike) -> FloatArray:
    """First-order Richardson extrapolation of N and 2N segments: 2 S_2N - S_N."""
    return 2.0 * np.asarray(fine) - np.asarray(coarse)
