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
`crawler report BAG [--out DIR]`: figures and a summary of a recorded run, from the bag alone.

Three PNGs (matplotlib, Agg canvas, no display): x1(t) from /crawler/odom with the cycle
boundaries of the gait's schedule; the body over time from /crawler/joint_states (segment
lengths, and for N > 1 a space-time picture of the strain l_i / l_ref - 1); measured against
predicted displacement per cycle, with the estimator's tolerance as error bars. Beside them a
README.md: the stroke, the friction, the per-cycle table and links to the figures. The cycles
are the /crawler/progress statuses recorded live, else those `crawler bag replay` computes.
"""

from dataclasses import dataclass, field
import math
from pathlib import Path
from typing import Dict, Optional, Union

from crawler_ros.bag.errors import BagError
from crawler_ros.core.contract import (ContractError, CycleResult, GaitDescription,
                                       SimulatorConfig, stamp_ns, status_pairs)
import numpy as np

# the crawler's topics a report reads, by their names under the bag's namespace
TYPES = {'odom': 'nav_msgs/msg/Odometry', 'joint_states': 'sensor_msgs/msg/JointState',
         'gait': 'std_msgs/msg/String', 'config': 'std_msgs/msg/String',
         'progress': 'diagnostic_msgs/msg/DiagnosticArray'}
DEFAULT_TOLERANCE = 0.01
NS = 1_000_000_000
# Up to this many segments the lengths are drawn as lines as well.
LINE_SEGMENTS = 4
# Cells of the space-time picture at most, per axis (longer runs are thinned out).
MAX_TIMES, MAX_SEGMENTS = 3000, 400
FIGURES = {'x1': 'x1.png', 'body': 'body.png', 'cycles': 'cycles.png'}


@dataclass
class Run:
    """What a report needs from a bag: the descriptions, the streams and the cycles."""

    bag: Path
    storage: str = ''
    duration_s: float = 0.0
    messages: int = 0
    gaits: list = field(default_factory=list)     # GaitDescriptions, in bag order
    config: Optional[SimulatorConfig] = None
    odom_ns: np.ndarray = None
    x1: np.ndarray = None
    joints_ns: np.ndarray = None
    lengths: np.ndarray = None
    cycles: dict = field(default_factory=dict)    # cycle -> CycleResult
    levels: dict = field(default_factory=dict)    # cycle -> the recorded status's level
    cycles_source: str = ''
    replay: str = ''
    topics: dict = field(default_factory=dict)    # name in TYPES -> topic in the bag

    @property
    def gait(self) -> Optional[GaitDescription]:
        """Return the gait in force at the end (the last epoch), or None."""
        return self.gaits[-1] if self.gaits else None

    @property
    def params(self) -> dict:
        """Return the parameters in force: defaults, the gait's, then the simulator's."""
        from crawler_ros.core import params as schema
        values = dict(schema.DEFAULTS)
        if self.gait is not None:
            values.update(self.gait.params)
        if self.config is not None:
            values.update(self.config.params)
        return values

    @property
    def origin_ns(self) -> int:
        """Return the time origin of the figures: the gait's start, else the first sample."""
        if self.gaits:
            return min(g.start_ns for g in self.gaits)
        for stamps in (self.odom_ns, self.joints_ns):
            if stamps is not None and len(stamps):
                return int(stamps[0])
        return 0

    @property
    def tolerance(self) -> float:
        """Return estimator.tolerance from /crawler/config if it is there, else 0.01."""
        value = (self.config.params if self.config else {}).get('estimator.tolerance')
        return float(value) if isinstance(value, (int, float)) else DEFAULT_TOLERANCE

    def boundaries_ns(self) -> list:
        """Return the cycle boundaries [ns]: the gait's schedule, else the statuses'."""
        end = max([int(s[-1]) for s in (self.odom_ns, self.joints_ns)
                   if s is not None and len(s)], default=None)
        epochs = sorted({g.start_ns: g for g in self.gaits}.items())
        found = set()
        if epochs and end is not None:
            for i, (start, gait) in enumerate(epochs):
                stop = epochs[i + 1][0] if i + 1 < len(epochs) else end
                found.update(range(start, stop + 1, gait.period_ns))
        for result in () if found else self.cycles.values():
            found.update(round(t * NS) for t in (result.t_start, result.t_end))
        return sorted(found)


def load(path: Union[str, Path]) -> Run:
    """Read what the report needs from a bag; a BagError if it cannot be read."""
    from crawler_ros.bag.names import CrawlerTopics
    from crawler_ros.bag.reader import expect_type, read_messages, summary
    info = summary(path)
    run = Run(info.path, info.storage, info.duration_ns / 1e9, info.message_count)
    # the crawler's topics under the bag's own namespace (default /crawler)
    topics = CrawlerTopics.of(info)
    run.topics = {name: topics[name] for name in TYPES}
    odom_topic, joints_topic = run.topics['odom'], run.topics['joint_states']
    present = [run.topics[name] for name, msgtype in TYPES.items()
               if expect_type(info, run.topics[name], msgtype)]
    if odom_topic not in present and joints_topic not in present:
        raise BagError(f'bag {run.bag} has neither {odom_topic} nor {joints_topic}: '
                       'nothing to plot')
    odom, joints, statuses = [], [], {}
    for topic, _, _, msg in read_messages(run.bag, present):
        try:
            if topic == odom_topic:
                odom.append((stamp_ns(msg.header.stamp), float(msg.pose.pose.position.x)))
            elif topic == joints_topic:
                joints.append((stamp_ns(msg.header.stamp), np.asarray(msg.position, float)))
            elif topic == run.topics['progress']:
                for status in msg.status:
                    result = CycleResult.from_pairs(status_pairs(status))
                    if result.cycle not in statuses:
                        statuses[result.cycle] = result
                        run.levels[result.cycle] = int(status.level)
            elif topic == run.topics['gait']:
                run.gaits.append(GaitDescription.from_json(msg.data))
            else:
                run.config = SimulatorConfig.from_json(msg.data)  # the last one is in force
        except ContractError:
            continue  # malformed: the nodes ignore it too
    odom.sort(key=lambda s: s[0])
    joints.sort(key=lambda s: s[0])
    run.odom_ns = np.array([s for s, _ in odom], dtype=np.int64)
    run.x1 = np.array([x for _, x in odom], dtype=float)
    # the body's size is fixed (body.segments is read only): keep the samples of that size
    width = max((len(p) for _, p in joints), default=0)
    kept = [(s, p) for s, p in joints if len(p) == width and width]
    run.joints_ns = np.array([s for s, _ in kept], dtype=np.int64)
    run.lengths = np.array([p for _, p in kept], dtype=float).reshape(len(kept), width)
    _cycles(run, statuses)
    return run


def _cycles(run: Run, statuses: dict) -> None:
    """Take the cycles from the recorded progress, else from a replay of the estimator."""
    from crawler_ros.bag.reestimate import reestimate
    try:
        outcome = reestimate(run.bag)
    except BagError as error:
        outcome = None
        run.replay = f'not possible ({error})'
    else:
        run.replay = ('identical to what the estimator published' if outcome.identical else
                      f'{len(outcome.differences)} value(s) differ from what the estimator '
                      f'published (see `crawler bag replay {run.bag}`)')
    if statuses:
        run.cycles, run.cycles_source = statuses, f'{run.topics["progress"]}, recorded live'
    elif outcome is not None and outcome.replayed:
        run.cycles = outcome.results
        run.cycles_source = (f'replayed offline from {run.topics["odom"]} '
                             f'(no {run.topics["progress"]})')
    else:
        run.cycles_source = 'none'


# -- figures ------------------------------------------------------------------------------

def _figure(width: float = 9.0, height: float = 4.5, rows: int = 1, **kwargs):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    figure = Figure(figsize=(width, height), layout='constrained')
    FigureCanvasAgg(figure)
    axes = figure.subplots(rows, 1, squeeze=False, **kwargs)[:, 0]
    return figure, axes


def _title(run: Run) -> str:
    params = run.params
    kind = (run.gait.kind if run.gait else '') or params['gait.type']
    friction = ', '.join(f'{symbol} = {params[name]!r}' for symbol, name in (
        ('τ₋', 'friction.tau_minus'), ('τ₊', 'friction.tau_plus'),
        ('μ₋', 'friction.mu_minus'), ('μ₊', 'friction.mu_plus')))
    return f'{kind}, N = {params["body.segments"]}; {friction}'


def _mark_cycles(ax, run: Run, label: bool = True, colour: str = '0.55') -> None:
    origin = run.origin_ns
    marks = [(b - origin) / NS for b in run.boundaries_ns()]
    for i, t in enumerate(marks):
        ax.axvline(t, color=colour, linestyle='--', linewidth=0.8,
                   label='cycle boundary' if i == 0 and label else None)
    if not label or len(marks) < 2:
        return
    first = _first_cycle(run)
    for i, (a, b) in enumerate(zip(marks, marks[1:])):
        ax.annotate(f'cycle {first + i}', xy=((a + b) / 2, 1.0),
                    xycoords=('data', 'axes fraction'), xytext=(0, -4),
                    textcoords='offset points', ha='center', va='top', fontsize=8,
                    color='0.3')


def _first_cycle(run: Run) -> int:
    gaits = sorted(run.gaits, key=lambda g: g.start_ns)
    return gaits[0].first_cycle + 1 if gaits else 1


def plot_x1(run: Run, path: Path) -> None:
    """Draw x1(t) with the cycle boundaries."""
    figure, (ax,) = _figure()
    t = (run.odom_ns - run.origin_ns) / NS
    ax.plot(t, run.x1, color='tab:blue', linewidth=1.4, label='x₁ (left end)')
    _mark_cycles(ax, run)
    ax.set_xlabel("time since the gait's start [s]")
    ax.set_ylabel('x₁ [m]')
    ax.set_title(f'Left end x₁(t) from {run.topics["odom"]}\n{_title(run)}', fontsize=10)
    ax.grid(True, alpha=0.3)
    if len(t):
        ax.legend(loc='best', fontsize=8)
    else:
        ax.text(0.5, 0.5, f'no {run.topics["odom"]} in the bag', transform=ax.transAxes,
                ha='center')
    figure.savefig(path, dpi=120)


def plot_body(run: Run, path: Path) -> None:
    """Draw the segment lengths over time: lines for few segments, strain space-time for N > 1."""
    lengths = run.lengths
    segments = lengths.shape[1] if lengths.size else 0
    lines, picture = segments <= LINE_SEGMENTS, segments > 1
    figure, axes = _figure(height=3.6 * (lines + picture) if segments else 4.5,
                           rows=max(1, lines + picture), sharex=True)
    t = (run.joints_ns - run.origin_ns) / NS
    params = run.params
    reference = params['body.length'] / max(segments, 1)
    if not segments:
        axes[0].text(0.5, 0.5, f'no {run.topics["joint_states"]} in the bag',
                     transform=axes[0].transAxes, ha='center')
    index = 0
    if segments and lines:
        ax = axes[index]
        index += 1
        for i in range(segments):
            ax.plot(t, lengths[:, i], linewidth=1.3, label=f'l_{i} (segment {i})')
        ax.axhline(reference, color='k', linewidth=0.8, linestyle=':',
                   label=f'l_ref = L/N = {reference:g} m')
        _mark_cycles(ax, run)
        ax.set_ylabel('segment length [m]')
        ax.set_title(f'Segment lengths from {run.topics["joint_states"]}\n{_title(run)}',
                     fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(loc='best', fontsize=8, framealpha=0.9)
    if segments and picture:
        ax = axes[index]
        step_t = max(1, math.ceil(len(t) / MAX_TIMES))
        step_s = max(1, math.ceil(segments / MAX_SEGMENTS))
        strain = lengths[::step_t, ::step_s] / reference - 1.0
        bound = float(np.max(np.abs(strain))) or 1.0
        mesh = ax.pcolormesh(t[::step_t], np.arange(segments)[::step_s], strain.T,
                             shading='nearest', cmap='RdBu_r', vmin=-bound, vmax=bound,
                             rasterized=True)
        colourbar = figure.colorbar(mesh, ax=ax, pad=0.01)
        colourbar.set_label('strain l_i / l_ref - 1 [-]')
        _mark_cycles(ax, run, label=False, colour='0.15')
        ax.set_ylabel('segment i (0 = left end)')
        if not lines:
            ax.set_title(f'Body strain over time from {run.topics["joint_states"]}\n{_title(run)}',
                         fontsize=10)
        else:
            ax.set_title('Strain l_i / l_ref - 1 over time', fontsize=10)
        if segments <= 16:
            ax.set_yticks(range(segments))
    axes[-1].set_xlabel("time since the gait's start [s]")
    figure.savefig(path, dpi=120)


def plot_cycles(run: Run, path: Path) -> None:
    """Draw measured against predicted displacement per cycle, tolerance as error bars."""
    figure, (top, bottom) = _figure(height=6.0, rows=2, sharex=True,
                                    gridspec_kw={'height_ratios': [3, 2]})
    cycles = sorted(run.cycles)
    measured = np.array([run.cycles[c].measured for c in cycles])
    predicted = np.array([run.cycles[c].predicted for c in cycles])
    relative = np.array([run.cycles[c].rel_error for c in cycles])
    tolerance = run.tolerance
    if cycles:
        top.errorbar(cycles, predicted, yerr=tolerance * np.abs(predicted), fmt='s',
                     color='tab:orange', markerfacecolor='none', markersize=11,
                     markeredgewidth=1.5, capsize=6, linewidth=1.5,
                     label=f'predicted ± tolerance ({tolerance:g} relative)')
        within = relative <= tolerance
        for chosen, colour, text in ((within, 'tab:blue', 'measured'),
                                     (~within, 'tab:red', 'measured, outside the tolerance')):
            if chosen.any():
                top.plot(np.array(cycles)[chosen], measured[chosen], 'o', color=colour,
                         markersize=5, zorder=3, label=text)
        top.set_xlim(min(cycles) - 0.5, max(cycles) + 0.5)
        top.legend(loc='best', fontsize=8)
        floor = 1e-17
        shown = np.where(np.isfinite(relative), np.maximum(relative, floor), np.nan)
        bottom.semilogy(cycles, shown, 'o', color='tab:blue',
                        label='|measured - predicted| / |predicted| (floor 1e-17)')
        bottom.axhline(tolerance, color='tab:red', linestyle='--', linewidth=1.0,
                       label=f'tolerance {tolerance:g}')
        bottom.set_ylim(top=max(10 * tolerance, float(np.nanmax(shown, initial=tolerance)) * 3))
        bottom.legend(loc='best', fontsize=8)
        top.set_xticks(cycles if len(cycles) <= 30 else top.get_xticks())
    else:
        top.text(0.5, 0.5, 'no cycle finished in this bag', transform=top.transAxes,
                 ha='center')
    top.set_ylabel('displacement of x₁ per cycle [m]')
    top.set_title(f'Measured vs predicted per cycle ({run.cycles_source})\n{_title(run)}',
                  fontsize=10)
    top.grid(True, alpha=0.3)
    bottom.set_ylabel('relative error [-]')
    bottom.set_xlabel('cycle')
    bottom.grid(True, which='both', alpha=0.3)
    figure.savefig(path, dpi=120)


# -- README -------------------------------------------------------------------------------

def _stroke_lines(run: Run) -> list:
    params = run.params
    gait = run.gait
    stroke = {k: v for k, v in (gait.stroke if gait else {}).items() if k not in ('kinks',)}
    kind = (gait.kind if gait else '') or params['gait.type']
    fast = (gait is not None and gait.fast) or params.get('sim.fast')
    lines = [f'- gait: **{kind}**, N = {params["body.segments"]} segment(s), '
             f'L = {params["body.length"]!r} m, {params["gait.rate"]!r} setpoints/s'
             + (', fast (sim time)' if fast else ', real time')]
    if stroke:
        lines.append('- stroke: ' + ', '.join(
            f'`{k} = {v!r}`' for k, v in stroke.items() if k != 'type'))
    if len(run.gaits) > 1:
        lines.append(f'- {len(run.gaits)} gait epochs (the stroke changed during the run); '
                     'the last one is shown')
    if not gait:
        lines.append(f'- no {run.topics["gait"]} in the bag: the parameters are the defaults')
    return lines


def _friction_lines(run: Run) -> list:
    params = run.params
    source = (f'{run.topics["config"]} (the simulator)' if run.config is not None else
              f'defaults (no {run.topics["config"]} in the bag)')
    return [f'From {source}.', '',
            '| τ₋ [N/m] | τ₊ [N/m] | μ₋ [N s/m²] | μ₊ [N s/m²] |',
            '|---:|---:|---:|---:|',
            '| ' + ' | '.join(repr(params[f'friction.{k}']) for k in
                              ('tau_minus', 'tau_plus', 'mu_minus', 'mu_plus')) + ' |']


def _cycle_lines(run: Run) -> list:
    origin = run.origin_ns / NS
    level = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}
    first = run.cycles[min(run.cycles)] if run.cycles else None
    lines = [f'{len(run.cycles)} cycle(s), from {run.cycles_source}; tolerance '
             f'{run.tolerance!r} (relative). Replay of the estimator on this bag: '
             f'{run.replay}.', '']
    if first is not None:
        lines += [f'Regime **{first.regime}**, equation {first.equation}.', '']
    lines += ['| cycle | t_start [s] | t_end [s] | measured [m] | predicted [m] | rel_error | '
              'level |', '|---:|---:|---:|---:|---:|---:|:---|']
    for cycle in sorted(run.cycles):
        result = run.cycles[cycle]
        times = [f'{t - origin:.6g}' for t in (result.t_start, result.t_end)]
        within = result.rel_error <= run.tolerance
        status = level.get(run.levels.get(cycle), 'OK' if within else 'WARN')
        lines.append(f'| {cycle} | {times[0]} | {times[1]} | {result.measured!r} | '
                     f'{result.predicted!r} | {result.rel_error!r} | {status} |')
    return lines


def write_readme(run: Run, out: Path, figures: dict) -> Path:
    """Write DIR/README.md: stroke, friction, the per-cycle table, links to the figures."""
    lines = [f'# Crawler run: {run.bag.name}', '',
             f'Bag `{run.bag}`: {run.storage}, {run.messages} messages over '
             f'{run.duration_s:.3f} s (bag time). Times below are from the start of the '
             'gait.', '',
             '## Stroke', '', *_stroke_lines(run), '',
             '## Friction', '', *_friction_lines(run), '',
             '## Cycles', '', *_cycle_lines(run), '',
             '## Figures', '']
    captions = {'x1': 'x₁(t), the left end, with the cycle boundaries',
                'body': 'the body over time: segment lengths and strain',
                'cycles': 'measured vs predicted displacement per cycle'}
    for key, name in figures.items():
        lines += [f'- [{captions[key]}]({name})', '', f'  ![{captions[key]}]({name})', '']
    path = out / 'README.md'
    path.write_text('\n'.join(lines), encoding='utf-8')
    return path


def report(path: Union[str, Path], out: Optional[Union[str, Path]] = None) -> Dict[str, str]:
    """Write the PNGs and README.md of a bag into `out` (default BAG/report); return paths."""
    run = load(path)
    out = Path(out) if out is not None else run.bag / 'report'
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise BagError(f'cannot create {out}: {error.strerror}') from None
    plots = {'x1': plot_x1, 'body': plot_body, 'cycles': plot_cycles}
    written = {}
    for key, plot in plots.items():
        plot(run, out / FIGURES[key])
        written[key] = FIGURES[key]
    readme = write_readme(run, out, written)
    return {'readme': str(readme), **{k: str(out / v) for k, v in written.items()}}
