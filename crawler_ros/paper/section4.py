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
Section 4 of the paper by simulation: Fig. 6, Fig. 7, Table 2 and the N-segment convergence.

The paper's square waves act on a continuum; the simulator runs them on N segments, a
segment's strain being epsilon times its covered fraction. Stick-slip is exact on N
segments where the N-segment ansatz (4.6) balances (delta below delta_max by a few L/N);
sliding converges at first order in L/N, and Richardson's 2 S_2N - S_N removes that term.
Units: L = 1 m, c = 1 m/s.
"""

import math

from crawler_ros.core import theory as th
from crawler_ros.core.friction import Friction
from crawler_ros.core.strokes import Breathing, SquareWave
from crawler_ros.core.wave_regime import REGIMES as WAVE_REGIMES, REST, SHARE
from crawler_ros.paper import sim
from crawler_ros.paper.grids import Grids
from crawler_ros.paper.output import (comparison_figure, diff, law_list, law_text, log_floor,
                                      number, pyplot, richardson, Section)
import numpy as np

L, C = 1.0, 1.0
COLORS = ['tab:blue', 'tab:orange', 'tab:green', 'tab:red', 'tab:purple', 'tab:brown']
EXACT = 1e-9


def delta_max(friction: Friction, eps: float, c: float = C) -> float:
    """Give delta_max of (4.9) (extension) or (4.10) (contraction)."""
    if eps > 0.0:
        return th.eq_4_9(L, eps, c, friction.tau_minus, friction.tau_plus, friction.mu_minus)
    return th.eq_4_10(L, eps, c, friction.tau_minus, friction.tau_plus, friction.mu_plus)


def sliding_bound(friction: Friction, eps: float, c: float = C) -> float:
    """Give the bound on delta of (4.14) (extension) or (4.23) (contraction); 0 if none."""
    return th.sliding_delta_max(L, eps, c, friction.tau_minus, friction.tau_plus,
                                friction.mu_minus, friction.mu_plus)


def _branches(low=-0.999, high=0.999, count=400):
    """Epsilon on (-1, 0) and (0, 1) separately, so lines do not cross eps = 0."""
    return (np.linspace(low, -1e-3, count // 2), np.linspace(1e-3, high, count // 2))


# ----------------------------------------------------------------------------------------
# Fig. 6: stick-slip, (4.7) at delta just below delta_max, (4.11)
# ----------------------------------------------------------------------------------------

FIG6_ALPHAS = (0.25, 0.5, 0.75)
FIRST_MARGIN = 6.0      # segments below delta_max; doubled until the N-segment body sticks


def fig6(grids: Grids, out: str, progress: sim.Progress) -> Section:
    """Fig. 6: largest stick-slip displacement against epsilon, dry friction."""
    section = Section('fig6', 'Fig. 6 and (4.11): stick-slip crawling, dry friction', out,
                      'Fig. 6')
    n = grids.fig6_segments
    section.text(
        'Square waves of strain epsilon on N = {n} segments, law (alpha, 1 - alpha), at a '
        'width delta just below delta_max of (4.9)/(4.10): delta = delta_max - m L/N, '
        f'starting from m = {FIRST_MARGIN:g} and doubling m until the simulated cycle is '
        'exactly (4.7) -eps delta. A partly covered segment carries the slipping friction '
        'over its whole length, so the N-segment body sticks and slips only a few segments '
        'below delta_max (docs/paper-notes.md 2.4); the largest stick-slip displacement '
        'of the continuum, (4.11) = -eps delta_max, is approached as N grows.'
        .replace('{n}', str(n)))
    pending = [{'alpha': a, 'epsilon': e, 'margin_segments': FIRST_MARGIN}
               for a in FIG6_ALPHAS for e in grids.fig6_eps]
    points = []
    for attempt in range(4):
        jobs = []
        for p in pending:
            friction = Friction(p['alpha'], 1.0 - p['alpha'])
            dmax = delta_max(friction, p['epsilon'])
            p.update(law=law_list(friction), delta_max=dmax, segments=n,
                     delta=max(dmax - p['margin_segments'] * L / n, 0.5 * dmax))
            jobs.append(sim.Job(SquareWave(L, p['epsilon'], p['delta'], C, n), friction))
        retry = []
        for p, value in zip(pending, sim.displacements(jobs, progress)):
            eq_4_7 = th.eq_4_7(p['delta'], p['epsilon'])
            exact = abs(value - eq_4_7) <= EXACT * abs(eq_4_7)
            if not exact and attempt < 3:
                p['margin_segments'] *= 2.0
                retry.append(p)
                continue
            eq_4_11 = th.eq_4_11(L, p['epsilon'], p['alpha'])
            p.update(simulated=float(value), eq_4_7=eq_4_7, closed_form=eq_4_11,
                     exact=bool(exact), diff_4_7=float(value - eq_4_7),
                     diff=float(value - eq_4_11), regime=th.table2_regime(
                         p['epsilon'], p['delta'], L, C, Friction(*p['law'])))
            points.append(p)
        pending = retry
        if not pending:
            break
    points.sort(key=lambda p: (p['alpha'], p['epsilon']))
    section.data['points'] = points

    fig, axes = comparison_figure(1, (7.5, 6.4))
    top, bottom = axes
    for k, alpha in enumerate(FIG6_ALPHAS):
        color = COLORS[k]
        for j, branch in enumerate(_branches()):
            top.plot(branch, [th.eq_4_11(L, e, alpha) for e in branch], color=color,
                     label=f'(4.11), $\\alpha = {alpha:g}$' if j == 0 else None)
        sel = [p for p in points if p['alpha'] == alpha]
        top.plot([p['epsilon'] for p in sel], [p['simulated'] for p in sel], 'o', mfc='none',
                 color=color)
        bottom.semilogy([p['epsilon'] for p in sel], log_floor([p['diff'] for p in sel]), 'o',
                        mfc='none', color=color)
        bottom.semilogy([p['epsilon'] for p in sel], log_floor([p['diff_4_7'] for p in sel]),
                        'x', color=color)
    top.plot([], [], 'o', mfc='none', color='k',
             label=f'simulated, N = {n}, $\\delta = \\delta_{{max}} - mL/N$')
    top.axhline(0.0, color='k', lw=0.6)
    top.set_ylabel('$\\Delta_D x_1 / L$')
    top.set_title('Fig. 6, (4.11): maximum stick-slip displacement per wave, dry friction')
    top.legend(loc='upper right')
    bottom.plot([], [], 'o', mfc='none', color='k',
                label='|simulated $-$ (4.11)| (the gap $\\varepsilon m L/N$)')
    bottom.plot([], [], 'x', color='k', label='|simulated $-$ (4.7) at that $\\delta$| '
                '(exact zeros at 1e-17)')
    bottom.set_xlabel('$\\varepsilon$ (wave strain; < 0: contraction wave)')
    bottom.set_ylabel('|difference| / L')
    bottom.set_ylim(1e-18, 1.0)
    bottom.legend(loc='center right')
    section.figure(fig, 'fig6.png', f'Fig. 6: (4.11) (lines) and the simulated stick-slip '
                   f'displacement at delta just below delta_max on N = {n} segments (circles); '
                   'below, the difference to (4.11) (circles) and to (4.7) at the simulated '
                   'delta (crosses).')
    exact_all = all(p['exact'] for p in points)
    worst_4_7 = max(abs(p['diff_4_7']) for p in points)
    worst = max(abs(p['diff']) for p in points)
    rows = []
    for alpha in FIG6_ALPHAS:
        for p in (q for q in points if q['alpha'] == alpha):
            if abs(p['epsilon']) in (0.1, 0.5, 0.9) or abs(abs(p['epsilon']) - 0.95) < 1e-12:
                rows.append([number(alpha), number(p['epsilon']), number(p['delta_max']),
                             number(p['margin_segments']), number(p['delta']),
                             number(p['simulated'], 8), number(p['eq_4_7'], 8),
                             number(p['closed_form'], 8), diff(p['diff_4_7']),
                             diff(p['diff'])])
    section.table(['alpha', 'eps', 'delta_max', 'm', 'delta', 'simulated', '(4.7) at delta',
                   '(4.11)', 'sim - (4.7)', 'sim - (4.11)'], rows)
    section.text(
        f'Every point is exact stick-slip on N = {n} segments '
        f'({"all" if exact_all else "NOT all"} {len(points)}; worst |sim - (4.7)| '
        f'{diff(worst_4_7)} m). The distance to (4.11), at most {diff(worst)} m, is the '
        'width margin m L/N times |eps| and vanishes as N grows. As printed: negative for '
        'extension and positive for contraction waves; |Delta| falls (rises) with alpha for '
        'extension (contraction) waves; -> L as eps -> -1.')
    section.data.update(worst_4_7=worst_4_7, worst=worst, all_exact=exact_all)
    section.add_summary('stick-slip at delta just below delta_max vs (4.7)', '(4.7), (4.11)',
                        len(points), worst_4_7,
                        'exact on N segments; (4.11) approached as N grows')
    return section


# ----------------------------------------------------------------------------------------
# Fig. 7: Newtonian sliding, (4.24)
# ----------------------------------------------------------------------------------------

FIG7_BETA2 = (0.25, 0.5, 1.0, 2.0, 4.0)
FIG7_DELTA = 0.25


def _fig7_special(beta2: float):
    """Epsilon where (1 + eps) b = 1 (footnote 2; b = beta^2, 1/beta^2 for eps < 0)."""
    out = []
    if beta2 - 1.0 > -1.0 and beta2 < 1.0:
        out.append(beta2 - 1.0)
    if 0.0 < 1.0 / beta2 - 1.0 <= 1.0:
        out.append(1.0 / beta2 - 1.0)
    return out


def fig7(grids: Grids, out: str, progress: sim.Progress) -> Section:
    """Fig. 7: Newtonian sliding displacement against epsilon, delta/L = 0.25."""
    n = grids.fig7_segments
    section = Section('fig7', 'Fig. 7 and (4.24): sliding crawling, Newtonian friction', out,
                      'Fig. 7')
    section.text(
        f'Square waves of width delta = {FIG7_DELTA} L on the law (0, 0, beta^2, 1), simulated '
        f'on N = {n} and {2 * n} segments and Richardson-extrapolated to the continuum '
        '(2 S_2N - S_N: the N-segment error is first order in L/N, see the convergence '
        'item), against (4.24) (contraction waves with beta -> 1/beta). Stars mark the '
        'special case (1 + eps) b = 1 of footnote 2, where (4.24) vanishes.')
    points, jobs = [], []
    for beta2 in FIG7_BETA2:
        friction = Friction(0.0, 0.0, beta2, 1.0)
        specials = _fig7_special(beta2)
        for eps in sorted(set(grids.fig7_eps) | set(specials)):
            closed = th.eq_4_24(FIG7_DELTA, L, eps, math.sqrt(beta2))
            points.append({'beta2': beta2, 'epsilon': float(eps), 'delta': FIG7_DELTA,
                           'law': law_list(friction), 'segments': [n, 2 * n],
                           'special': eps in specials, 'closed_form': float(closed),
                           'printed': float(th.eq_4_24_printed(FIG7_DELTA, L, eps,
                                                               math.sqrt(beta2)))
                           if eps not in specials else None})
            for segments in (n, 2 * n):
                jobs.append(sim.Job(SquareWave(L, eps, FIG7_DELTA, C, segments), friction))
    values = sim.displacements(jobs, progress).reshape(-1, 2)
    for p, (coarse, fine) in zip(points, values):
        extrapolated = float(richardson(coarse, fine))
        p.update(simulated_n=[float(coarse), float(fine)], simulated=extrapolated,
                 diff=extrapolated - p['closed_form'], diff_finest=float(fine) -
                 p['closed_form'])
    section.data['points'] = points

    fig, axes = comparison_figure(1, (7.5, 6.6))
    top, bottom = axes
    for k, beta2 in enumerate(FIG7_BETA2):
        color = COLORS[k]
        for j, branch in enumerate(_branches(high=1.0)):
            top.plot(branch, [th.eq_4_24(FIG7_DELTA, L, e, math.sqrt(beta2)) for e in branch],
                     color=color, label=f'(4.24), $\\beta^2 = {beta2:g}$' if j == 0 else None)
        sel = [p for p in points if p['beta2'] == beta2]
        top.plot([p['epsilon'] for p in sel], [p['simulated'] for p in sel], 'o', mfc='none',
                 color=color)
        top.plot([p['epsilon'] for p in sel if p['special']],
                 [p['simulated'] for p in sel if p['special']], '*', ms=10, color=color)
        bottom.semilogy([p['epsilon'] for p in sel], log_floor([p['diff'] for p in sel]), 'o',
                        mfc='none', color=color)
        bottom.semilogy([p['epsilon'] for p in sel], log_floor([p['diff_finest'] for p in sel]),
                        'x', color=color)
    top.plot([], [], 'o', mfc='none', color='k', label=f'simulated, Richardson N = {n}, {2 * n}')
    top.plot([], [], '*', color='k', ms=9, label='$(1+\\varepsilon)b = 1$: zero (footnote 2)')
    top.axhline(0.0, color='k', lw=0.6)
    top.set_ylabel('$\\Delta_N x_1 / L$')
    top.set_title(f'Fig. 7, (4.24): sliding displacement per wave, Newtonian friction, '
                  f'$\\delta/L = {FIG7_DELTA:g}$')
    top.legend(loc='upper left', ncol=2)
    bottom.plot([], [], 'o', mfc='none', color='k', label='|Richardson $-$ (4.24)|')
    bottom.plot([], [], 'x', color='k', label=f'|N = {2 * n} $-$ (4.24)|')
    bottom.set_xlabel('$\\varepsilon$ (wave strain; < 0: contraction wave)')
    bottom.set_ylabel('|difference| / L')
    bottom.legend(loc='lower right', ncol=2)
    section.figure(fig, 'fig7.png', 'Fig. 7: (4.24) (lines) and the simulated sliding '
                   'displacement, Richardson-extrapolated from N and 2N segments (circles); '
                   'below, the difference of the extrapolation (circles) and of the finer '
                   'body alone (crosses).')
    rows = []
    for beta2 in FIG7_BETA2:
        sel = [p for p in points if p['beta2'] == beta2]
        negative = [p['epsilon'] for p in sel if p['simulated'] < -1e-3 * FIG7_DELTA]
        if beta2 < 1.0:
            predicted = f'({number(beta2 - 1.0)}, {number(1.0 / beta2 - 1.0)})'
        else:
            predicted = 'none'
        seen = (f'{number(min(negative))} ... {number(max(negative))}' if negative else 'none')
        rows.append([number(beta2), diff(max(abs(p['diff_finest']) for p in sel)),
                     diff(max(abs(p['diff']) for p in sel)), predicted, seen])
    section.table(['beta^2', f'max |N = {2 * n} - (4.24)|', 'max |Richardson - (4.24)|',
                   'negative for eps in (sign rule)',
                   'simulated < -1e-3 delta at eps (grid)'], rows)
    picks = []
    for beta2 in FIG7_BETA2:
        sel = [p for p in points if p['beta2'] == beta2]
        for target in (-0.9, -0.5, 0.5, 0.9):
            best = min(sel, key=lambda p: abs(p['epsilon'] - target))
            if best not in picks:
                picks.append(best)
    section.table(['beta^2', 'eps', f'N = {n}', f'N = {2 * n}', 'Richardson', '(4.24)',
                   'Richardson - (4.24)'],
                  [[number(p['beta2']), number(p['epsilon']), number(p['simulated_n'][0], 7),
                    number(p['simulated_n'][1], 7), number(p['simulated'], 7),
                    number(p['closed_form'], 7), diff(p['diff'])] for p in picks],
                  'Selected points:')
    worst = max(abs(p['diff']) for p in points)
    section.text(
        f'(4.24) holds: the extrapolated simulation is within {diff(worst)} of it everywhere '
        '(the raw N-segment value within O(|eps| L/N)). The claims after Fig. 7 hold: '
        'positive for beta >= 1; for beta < 1 negative exactly for beta^2 - 1 < eps < '
        '1/beta^2 - 1 (a wide interval, all of the extension half for beta^2 = 0.25); zero at '
        'its ends (stars); -> delta as eps -> -1. The caption\'s "maximum displacement" is '
        'the displacement at delta/L = 0.25, not a maximum (errata).')
    section.data['worst'] = worst
    section.add_summary('Newtonian sliding, Richardson vs (4.24)', '(4.24)', len(points), worst,
                        'holds (continuum limit)')
    return section


# ----------------------------------------------------------------------------------------
# Table 2: regime map
# ----------------------------------------------------------------------------------------

REGIME_LAWS = [Friction(1.0, 0.5), Friction(0.5, 0.0, 1.0, 2.0), Friction(0.0, 0.8, 2.0, 1.0),
               Friction(1.0, 0.5, 0.5, 0.5), Friction(0.0, 0.0, 4.0, 1.0),
               Friction(1.0, 0.0, 0.0, 1.0)]
REGIMES = ('stick-slip', 'sliding', 'none')     # the order of the map's colours
# the sweep's outputs of Table 2: the simulated regime (core.wave_regime) and its shares
SIMULATED = ('displacement', 'simulated_regime', 'rest_undeformed', 'rest_deformed')


def _boundaries(friction: Friction, eps):
    """Return the admissibility boundaries of Table 2 that exist at each eps (nan if not)."""
    def yields(e: float) -> bool:
        """Return whether the law yields at strain e: tau_plus > 0 if e > 0, else tau_minus > 0."""
        return (friction.tau_plus if e > 0 else friction.tau_minus) > 0.0
    stick = np.array([delta_max(friction, e) if yields(e) else np.nan for e in eps])
    slide = np.array([sliding_bound(friction, e) or np.nan for e in eps])
    return stick, slide


def table2(grids: Grids, out: str, progress: sim.Progress) -> Section:
    """Table 2: regime map over epsilon, delta and the law, from simulation."""
    n = grids.regime_segments
    section = Section('table2', 'Table 2: stick-slip, sliding or neither', out, 'Table 2')
    section.text(
        f'Each square wave (N = {n} segments, c = 1) is classified from the simulated motion '
        'alone: the velocity of the undeformed part is x1dot + eps c while the wave enters '
        'and x1dot after, that of the deformed part eps c less; stick-slip = the undeformed '
        'part at rest all the period, sliding = no part ever at rest, neither otherwise '
        f'(at rest: |v| <= {REST:g} |eps| c, "all"/"never" up to {SHARE:g} of the period; '
        'the outputs simulated_regime, rest_undeformed, rest_deformed of `crawler sweep`). '
        'The background shows the regions of Table 2 (continuum), the lines its boundaries: '
        'solid delta_max of (4.9)/(4.10) (stick-slip below it, where tau_+ resp. tau_- != '
        '0), dashed the sliding bound of (4.14)/(4.23) (sliding below it, where tau_+ '
        'resp. tau_- = 0).')
    points, jobs = [], []
    for friction in REGIME_LAWS:
        for eps in grids.regime_eps:
            for delta in grids.regime_deltas:
                points.append({'law': law_list(friction), 'epsilon': float(eps),
                               'delta': float(delta), 'segments': n,
                               'table2_regime': th.table2_regime(eps, delta, L, C, friction)})
                jobs.append(sim.Job(SquareWave(L, eps, float(delta), C, n), friction))
    simulated = sim.outputs(jobs, SIMULATED, progress)
    for k, p in enumerate(points):
        friction = Friction(*p['law'])
        prediction = th.predict(SquareWave(L, p['epsilon'], p['delta'], C, n), friction)
        stick, slide = _boundaries(friction, [p['epsilon']])
        edges = [b for b in (stick[0], slide[0]) if np.isfinite(b)]
        p.update(simulated_regime=WAVE_REGIMES[simulated['simulated_regime'][k]],
                 rest_undeformed=float(simulated['rest_undeformed'][k]),
                 rest_deformed=float(simulated['rest_deformed'][k]),
                 simulated=float(simulated['displacement'][k]),
                 closed_form=prediction.displacement,
                 equation=prediction.equation,
                 boundary_distance_segments=(min(abs(p['delta'] - b) for b in edges) * n / L
                                             if edges else None))
    section.data['points'] = points

    plt = pyplot()
    from matplotlib.colors import ListedColormap
    fig, axes = plt.subplots(2, 3, figsize=(11.5, 7.4), sharex=True, sharey=True,
                             constrained_layout=True)
    shade = ListedColormap(['#c6dbef', '#fdd0a2', '#e5e5e5'])
    eps_fine = np.concatenate(_branches(-0.99, 0.99, 240))
    delta_fine = np.linspace(0.005, 0.995, 200)
    styles = {'stick-slip': ('s', 'tab:blue'), 'sliding': ('o', 'tab:orange'),
              'none': ('x', 'dimgray')}
    for ax, friction in zip(axes.ravel(), REGIME_LAWS):
        grid = np.array([[REGIMES.index(th.table2_regime(e, d, L, C, friction))
                          for e in eps_fine] for d in delta_fine])
        ax.pcolormesh(eps_fine, delta_fine, grid, cmap=shade, vmin=-0.5, vmax=2.5,
                      shading='nearest', rasterized=True)
        stick, slide = _boundaries(friction, eps_fine)
        for j, branch in enumerate(np.split(np.arange(len(eps_fine)), [len(eps_fine) // 2])):
            ax.plot(eps_fine[branch], stick[branch], 'k-', lw=1.3,
                    label='$\\delta_{max}$ (4.9)/(4.10)' if j == 0 else None)
            ax.plot(eps_fine[branch], slide[branch], 'k--', lw=1.3,
                    label='sliding bound (4.14)/(4.23)' if j == 0 else None)
        mine = [p for p in points if p['law'] == law_list(friction)]
        for regime in REGIMES:
            marker, color = styles[regime]
            sel = [p for p in mine if p['simulated_regime'] == regime]
            ax.plot([p['epsilon'] for p in sel], [p['delta'] for p in sel], marker,
                    color=color, ls='none', ms=5, mfc=color if marker != 'o' else 'none',
                    label=f'simulated: {regime if regime != "none" else "neither"}')
        wrong = [p for p in mine if p['simulated_regime'] != p['table2_regime']]
        if wrong:
            ax.plot([p['epsilon'] for p in wrong], [p['delta'] for p in wrong], 'o', ms=10,
                    mfc='none', color='red', label='differs from Table 2')
        ax.set_xlim(-1.0, 1.0)
        ax.set_ylim(0.0, 1.0)
        ax.set_title(f'law {law_text(friction)}')
    for ax in axes[1]:
        ax.set_xlabel('$\\varepsilon$ (wave strain)')
    for ax in axes[:, 0]:
        ax.set_ylabel('$\\delta / L$ (wave width)')
    handles, labels = [], []
    for ax in axes.ravel():
        for handle, label in zip(*ax.get_legend_handles_labels()):
            if label not in labels:
                handles.append(handle)
                labels.append(label)
    from matplotlib.patches import Patch
    handles += [Patch(color=shade(k), label=f'Table 2: {r if r != "none" else "neither"}')
                for k, r in enumerate(REGIMES)]
    fig.legend(handles=handles, loc='outside lower center', ncol=5)
    fig.suptitle('Table 2: regime of a square wave, simulated (markers) and Table 2 '
                 '(background, boundaries); law ($\\tau_-, \\tau_+, \\mu_-, \\mu_+$)')
    section.figure(fig, 'table2.png', f'Table 2: regimes classified from the simulated motion '
                   f'(N = {n}) over (eps, delta) for six laws, on the regions and boundaries '
                   'of Table 2.')
    rows = []
    for friction in REGIME_LAWS:
        mine = [p for p in points if p['law'] == law_list(friction)]
        counts = {r: sum(p['simulated_regime'] == r for p in mine) for r in REGIMES}
        wrong = [p for p in mine if p['simulated_regime'] != p['table2_regime']]
        near = max((p['boundary_distance_segments'] or 0.0 for p in wrong), default=None)
        rows.append([law_text(friction), str(len(mine)), str(counts['stick-slip']),
                     str(counts['sliding']), str(counts['none']), str(len(wrong)),
                     number(near, 3) if wrong else '-'])
    section.table(['law', 'waves', 'stick-slip', 'sliding', 'neither', 'differ from Table 2',
                   'their largest distance to a boundary [segments]'], rows)
    agree = sum(p['simulated_regime'] == p['table2_regime'] for p in points)
    farthest = max((math.inf if p['boundary_distance_segments'] is None
                    else p['boundary_distance_segments'] for p in points
                    if p['simulated_regime'] != p['table2_regime']), default=0.0)
    closed = [p for p in points if p['closed_form'] is not None
              and p['simulated_regime'] == p['table2_regime']]
    stick = [abs(p['simulated'] - p['closed_form']) for p in closed
             if p['table2_regime'] == 'stick-slip']
    slide = [abs(p['simulated'] - p['closed_form']) / abs(p['epsilon']) * n / L for p in closed
             if p['table2_regime'] == 'sliding']
    section.text(
        f'{agree} of {len(points)} waves are in the regime Table 2 gives; the others lie '
        f'within {number(farthest, 2)} L/N (segment lengths) of a boundary, where the '
        'N-segment body and the continuum differ (the boundaries move by O(L/N)). Where they '
        'agree the '
        'simulated cycle matches the closed form: stick-slip (4.7) to '
        f'{diff(max(stick, default=0.0))} m, '
        f'sliding (4.22)/(4.24) to {number(max(slide, default=0.0), 2)} |eps| L/N at N = {n} '
        '(first order in L/N). The two modes exclude each other, as the paper says: sliding needs '
        'tau_+ = 0 (extension) or tau_- = 0 (contraction), stick-slip the opposite. In the '
        'blank of Table 2 the simulated motion mixes the modes (errata).')
    section.data.update(agree=agree, total=len(points), farthest_mismatch_segments=farthest)
    section.add_summary('regime classified from the simulated motion', 'Table 2',
                        len(points), None,
                        f'{agree}/{len(points)} as Table 2; the rest within '
                        f'{number(farthest, 2)} L/N of a boundary')
    return section


# ----------------------------------------------------------------------------------------
# Convergence of the N-segment square wave
# ----------------------------------------------------------------------------------------

CONVERGENCE_CASES = [(Friction(0.0, 0.0, 4.0, 1.0), 0.5), (Friction(0.0, 0.0, 0.25, 1.0), -0.5),
                     (Friction(0.5, 0.0, 1.0, 2.0), 0.5), (Friction(0.0, 0.8, 2.0, 1.0), -0.4)]
CONVERGENCE_DELTA = 0.25


def convergence(grids: Grids, out: str, progress: sim.Progress) -> Section:
    """Convergence: the N-segment square wave's error against N, with the fitted order."""
    section = Section('convergence', 'Convergence of N segments to the continuum', out,
                      'Convergence')
    ns = list(grids.convergence_segments)
    section.text(
        f'Sliding square waves (delta = {CONVERGENCE_DELTA} L) on N segments against the '
        'continuum closed form, with the order fitted to log(error) against log(N), and '
        "Richardson's 2 S_2N - S_N; stick-slip on N segments (law (1, 1, 0.5, 0.5), eps = "
        '0.5, delta = 0.9 delta_max), exact once the N-segment ansatz balances; and the '
        'sampled sin^2 stroke of a Bingham breather against Table 1 integrated (second order '
        'in the sampling step; the simulator equals Table 1 over the sampled history '
        'exactly).')
    jobs = []
    for friction, eps in CONVERGENCE_CASES:
        for n in ns:
            jobs.append(sim.Job(SquareWave(L, eps, CONVERGENCE_DELTA, C, n), friction))
    stick_law, stick_eps = Friction(1.0, 1.0, 0.5, 0.5), 0.5
    stick_delta = 0.9 * delta_max(stick_law, stick_eps)
    stick_ns = [1, 2, 5, 10, 20, 50, 100]
    for n in stick_ns:
        jobs.append(sim.Job(SquareWave(L, stick_eps, stick_delta, C, n), stick_law))
    breath_law, breath_delta, period = Friction(1.0, 0.5, 2.0, 4.0), 0.3, 2.0
    steps = [10, 20, 40, 80, 160] + ([] if grids.quick else [320, 640])
    for k in steps:
        jobs.append(sim.Job(Breathing(L, breath_delta, period, 1), breath_law, k / period))
    values = list(sim.displacements(jobs, progress))

    cases = []
    for friction, eps in CONVERGENCE_CASES:
        simulated = np.array([values.pop(0) for _ in ns])
        closed = th.sliding_displacement(CONVERGENCE_DELTA, L, eps, C, friction)
        errors = np.abs(simulated - closed)
        order = -np.polyfit(np.log(ns), np.log(errors), 1)[0]
        pairs = [(a, b) for a, b in zip(ns[:-1], ns[1:]) if b == 2 * a]
        extrapolated = [float(richardson(simulated[ns.index(a)], simulated[ns.index(b)]))
                        for a, b in pairs]
        cases.append({'law': law_list(friction), 'epsilon': eps, 'delta': CONVERGENCE_DELTA,
                      'segments': ns, 'simulated': simulated.tolist(), 'closed_form': closed,
                      'errors': errors.tolist(), 'order': float(order),
                      'richardson_pairs': pairs, 'richardson': extrapolated,
                      'richardson_errors': [abs(v - closed) for v in extrapolated]})
    stick_sims = [values.pop(0) for _ in stick_ns]
    stick = {'law': law_list(stick_law), 'epsilon': stick_eps, 'delta': stick_delta,
             'segments': stick_ns, 'simulated': stick_sims,
             'closed_form': th.eq_4_7(stick_delta, stick_eps),
             'errors': [abs(v - th.eq_4_7(stick_delta, stick_eps)) for v in stick_sims]}
    breath_sims = [values.pop(0) for _ in steps]
    quadrature = th.breathing_displacement(breath_delta, period, breath_law)
    over_samples = [_table1_over_samples(Breathing(L, breath_delta, period, 1), breath_law,
                                         k / period) for k in steps]
    breath_errors = np.abs(np.array(breath_sims) - quadrature)
    breath = {'law': law_list(breath_law), 'delta': breath_delta, 'period': period,
              'steps': steps, 'simulated': breath_sims, 'closed_form': quadrature,
              'errors': breath_errors.tolist(),
              'order': float(-np.polyfit(np.log(steps), np.log(breath_errors), 1)[0]),
              'table1_over_samples': over_samples,
              'diff_over_samples': [s - t for s, t in zip(breath_sims, over_samples)]}
    section.data.update(sliding=cases, stick_slip=stick, breathing=breath)

    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(12.0, 4.3), constrained_layout=True)
    ax = axes[0]
    for k, case in enumerate(cases):
        color = COLORS[k]
        ax.loglog(ns, case['errors'], 'o-', color=color,
                  label=f'{law_text(Friction(*case["law"]))}, $\\varepsilon$ = '
                  f'{case["epsilon"]:g}: order {case["order"]:.2f}')
        fine = [b for _, b in case['richardson_pairs']]
        ax.loglog(fine, log_floor(case['richardson_errors']), 's--', color=color, mfc='none')
    ax.loglog([], [], 's--', color='k', mfc='none', label='Richardson (N/2, N)')
    guide = np.array([ns[0], ns[-1]], dtype=float)
    ax.loglog(guide, 3.0 * guide[0] / guide * max(c['errors'][0] for c in cases), 'k:', lw=1,
              label='slope $-1$')
    ax.set_xticks(ns, [str(n) for n in ns])
    ax.minorticks_off()
    ax.set_xlabel('N (segments)')
    ax.set_ylabel('|$\\Delta x_1$(N) $-$ (4.22)/(4.24)| [m]')
    ax.set_title(f'sliding waves, $\\delta = {CONVERGENCE_DELTA:g}$ L: first order in L/N')
    ax.set_ylim(top=30.0 * max(c['errors'][0] for c in cases))
    ax.legend(loc='upper right', fontsize=6.5, ncol=1)
    ax = axes[1]
    ax.loglog(stick_ns, log_floor(stick['errors']), 'o-', color='tab:blue',
              label='|$\\Delta x_1$(N) $-$ (4.7)|')
    ax.axhline(1e-17, color='gray', lw=0.8, ls=':', label='exact zero (drawn at 1e-17)')
    ax.set_xlabel('N (segments)')
    ax.set_ylabel('|difference| [m]')
    ax.set_title('stick-slip, $\\delta = 0.9\\,\\delta_{max}$: exact from some N')
    ax.legend(loc='lower left')
    ax = axes[2]
    ax.loglog(steps, breath['errors'], 'o-', color='tab:green',
              label=f'|sampled $-$ Table 1 integrated|: order {breath["order"]:.2f}')
    ax.loglog(steps, log_floor(breath['diff_over_samples']), 'x', color='tab:red',
              label='|simulated $-$ Table 1 over the samples|')
    ax.set_xlabel('setpoints per period')
    ax.set_ylabel('|difference| [m]')
    ax.set_title(f'Bingham breather {law_text(breath_law)}, $\\delta$ = {breath_delta:g}')
    ax.legend(loc='center left')
    gains = [c['errors'][-1] / max(c['richardson_errors'][-1], 1e-300) for c in cases]
    section.figure(fig, 'convergence.png', 'Convergence: sliding square waves at first order '
                   f'in L/N (Richardson {min(gains):.0f}-{max(gains):.0f}x closer at the finest '
                   'N); stick-slip exact once N is large enough; the sampled breather at second '
                   'order in the step.')
    header = ['law', 'eps'] + [f'N = {n}' for n in ns] + ['order', 'Richardson error (finest)']
    rows = [[law_text(Friction(*c['law'])), number(c['epsilon'])]
            + [diff(e) for e in c['errors']] + [number(c['order'], 3),
                                                diff(c['richardson_errors'][-1])]
            for c in cases]
    section.table(header, rows, 'Error of the sliding cycle [m]:')
    section.table(['N'] + [str(n) for n in stick_ns],
                  [['|sim - (4.7)| [m]'] + [diff(e) for e in stick['errors']]],
                  'Stick-slip on N segments (law (1, 1, 0.5, 0.5), eps = 0.5, delta = 0.9 '
                  'delta_max): N = 1 is a breather, not (4.7):')
    orders = [c['order'] for c in cases]
    section.text(
        f'Fitted orders {", ".join(f"{o:.2f}" for o in orders)} (first order: the partly '
        'covered segments); Richardson removes it. The sampled breather converges at order '
        f'{breath["order"]:.2f}, and the simulator equals Table 1 over the sampled history to '
        f'{diff(max(abs(d) for d in breath["diff_over_samples"]))} m.')
    section.data['orders'] = orders
    section.add_summary('N-segment square wave vs continuum', '(4.22), (4.24), (4.7)',
                        len(jobs), None,
                        f'sliding order {min(orders):.2f}-{max(orders):.2f}; stick-slip exact '
                        'for N large enough')
    return section


def _table1_over_samples(stroke, friction, rate) -> float:
    """Table 1 over the sampled (piecewise-linear) length history: exact for breathers."""
    times = stroke.sample_times(rate)
    total = stroke.lengths(times).sum(axis=1)
    dt = np.diff(times)
    return float(np.sum(th.table1_velocity(np.diff(total) / dt, friction) * dt))
