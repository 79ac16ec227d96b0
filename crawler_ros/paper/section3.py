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
Section 3 of the paper by simulation: Table 1, the breathers (3.15), (3.17), the stride.

Units: L = 1, lengths in m, times in s. A law is written (tau_-, tau_+, mu_-, mu_+).
"""

import math

from crawler_ros.core import theory as th
from crawler_ros.core.friction import Friction
from crawler_ros.core.strokes import Breathing, composite_stride
from crawler_ros.paper import sim
from crawler_ros.paper.grids import Grids
from crawler_ros.paper.output import (comparison_figure, diff, law_list, law_text, log_floor,
                                      number, pyplot, Section)
import numpy as np

L = 1.0

# Laws of every kind, as test/test_theory.py: dry, Newtonian, Bingham; oriented (3.13) or
# not; one side frictionless.
LAWS = [
    Friction(1.0, 0.4), Friction(0.3, 1.0), Friction(1.0, 1.0), Friction(1.0, 0.0),
    Friction(0.0, 0.0, 4.0, 1.0), Friction(0.0, 0.0, 0.5, 2.0), Friction(0.0, 0.0, 1.0, 1.0),
    Friction(0.0, 0.0, 3.0, 0.0), Friction(0.0, 0.0, 0.0, 3.0),
    Friction(1.0, 0.5, 2.0, 4.0), Friction(0.2, 1.0, 0.1, 3.0), Friction(0.3, 0.5, 4.0, 1.0),
    Friction(1.0, 0.3, 2.0, 0.5), Friction(0.7, 0.7, 1.0, 1.0), Friction(0.5, 0.0, 0.0, 2.0),
]
CHECK_RATES = np.concatenate([-np.logspace(-4, 3, 15), [0.0], np.logspace(-4, 3, 15)])
TABLE1_PANELS = [
    ('left column: $\\mu_- = \\mu_+$', [Friction(1.0, 0.4, 0.5, 0.5), Friction(1.0, 0.4)]),
    ('right column: $\\mu_- > \\mu_+$', [Friction(1.0, 0.5, 2.0, 1.0),
                                         Friction(0.0, 0.0, 4.0, 1.0)]),
    ('general Bingham law, (3.13) violated',
     [Friction(0.2, 1.0, 0.1, 3.0), Friction(1.0, 0.5, 2.0, 4.0)]),
]
COLORS = ['tab:blue', 'tab:orange', 'tab:green', 'tab:red', 'tab:purple', 'tab:brown']


def _column(friction: Friction) -> str:
    if friction.mu_minus == friction.mu_plus:
        return 'left'
    return 'right' if friction.is_oriented() else 'right (mirrored)'


def table1(grids: Grids, out: str, progress: sim.Progress) -> Section:
    """Table 1: the breather's left-end velocity against ldot, balance against closed form."""
    section = Section('table1', "Table 1: velocity of a breather's left end", out, 'Table 1')
    section.text(
        'The exact force balance (2.6) of a breather (`balance.solve_velocity`, one segment '
        'and four segments scaling together) against Table 1 (`theory.table1_velocity`, the '
        'root x1dot^- of (3.7) in a form without cancellation) and against Table 1 as printed '
        '(`theory.table1_printed`). The velocity depends on ldot only, not on the length '
        '(here l = 0.7).')
    plotted = np.linspace(-3.0, 3.0, grids.table1_rates)
    points, cases = [], []
    for _, laws in TABLE1_PANELS:
        for friction in laws:
            for ldot in plotted:
                for n in (1, 4):
                    points.append({'law': law_list(friction), 'ldot': float(ldot),
                                   'segments': n, 'plotted': True})
                    cases.append((np.full(n, 0.7 / n), np.full(n, ldot / n), friction))
    for friction in LAWS:
        for ldot in CHECK_RATES:
            for n in (1, 4):
                points.append({'law': law_list(friction), 'ldot': float(ldot),
                               'segments': n, 'plotted': False})
                cases.append((np.full(n, 0.7 / n), np.full(n, ldot / n), friction))
    simulated = sim.velocities(cases)
    for point, value, case in zip(points, simulated, cases):
        friction = case[2]
        closed = th.table1_velocity(point['ldot'], friction)
        printed = th.table1_printed(point['ldot'], friction)
        point.update(simulated=float(value), closed_form=float(closed),
                     printed=float(printed), diff=float(value - closed))
    section.data['points'] = points

    fig, axes = comparison_figure(3, (11.5, 6.2))
    dense = np.linspace(-3.0, 3.0, 601)
    k = 0
    for col, (title, laws) in enumerate(TABLE1_PANELS):
        top, bottom = axes[0, col], axes[1, col]
        for friction in laws:
            color = COLORS[k % len(COLORS)]
            k += 1
            mine = [p for p in points if p['plotted'] and p['law'] == law_list(friction)]
            top.plot(dense, th.table1_velocity(dense, friction), color=color,
                     label=f'Table 1, law {law_text(friction)}')
            for n, marker in ((1, 'o'), (4, 'x')):
                sel = [p for p in mine if p['segments'] == n]
                top.plot([p['ldot'] for p in sel], [p['simulated'] for p in sel], marker,
                         color=color, ls='none', mfc='none' if n == 1 else color)
                bottom.semilogy([p['ldot'] for p in sel], log_floor([p['diff'] for p in sel]),
                                marker, color=color, ls='none', mfc='none' if n == 1 else color)
        top.plot([], [], 'o', mfc='none', color='k', label='exact balance (2.6), N = 1')
        top.plot([], [], 'x', color='k', label='exact balance (2.6), N = 4')
        top.set_title(f'Table 1, {title}')
        top.set_ylabel('$\\dot x_1$ [m/s]')
        top.legend(loc='upper right')
        bottom.set_xlabel('$\\dot l$ [m/s]')
        bottom.set_ylabel('|balance $-$ Table 1| [m/s]\n(exact zeros at 1e-17)')
        bottom.set_ylim(1e-18, 1e-12)
    section.figure(fig, 'table1.png', 'Table 1: x1dot against ldot, exact balance (markers, '
                   'N = 1 and 4 segments) and the closed form (lines); below, their '
                   'difference (exact zeros drawn at 1e-17).')

    rows, worst, worst_printed = [], 0.0, 0.0
    for friction in LAWS:
        mine = [p for p in points if not p['plotted'] and p['law'] == law_list(friction)]
        scale = [max(abs(p['ldot']), 1e-300) for p in mine]
        rel = max(abs(p['diff']) / s for p, s in zip(mine, scale))
        window = [p for p in mine if 1e-2 < abs(p['ldot']) < 1e2]
        printed = max(abs(p['printed'] - p['closed_form']) / abs(p['ldot']) for p in window)
        worst, worst_printed = max(worst, rel), max(worst_printed, printed)
        rows.append([law_text(friction), number(friction.is_oriented()), _column(friction),
                     diff(rel), diff(printed)])
    section.table(['law', 'oriented (3.13)', 'Table 1 column', 'max |balance - Table 1| / '
                   '|ldot|', 'max |printed - Table 1| / |ldot| (1e-2 < |ldot| < 1e2)'], rows,
                  f'Every law of the cross-checks, {len(CHECK_RATES)} rates ldot in '
                  '[-1e3, 1e3] (0 included), N = 1 and 4:')
    section.text(
        f'Worst relative difference {diff(worst)}: Table 1 is the force balance, for both '
        'columns and for laws that violate the orientation (3.13) (the formula is the same '
        'root). The printed right column agrees to '
        f'{diff(worst_printed)} on this range; it loses digits when mu_- ~ mu_+ '
        '(see the errata below).')
    section.data.update(worst_relative=worst, worst_printed_relative=worst_printed)
    section.add_summary('breather velocity, all laws and rates', 'Table 1', len(points), worst,
                        'exact (rounding)')
    return section


def _dry(alpha: float) -> Friction:
    return Friction(alpha, 1.0 - alpha) if alpha < 1.0 else Friction(1.0, 0.0)


def _newtonian(beta: float) -> Friction:
    return Friction(0.0, 0.0, 1.0, 0.0) if math.isinf(beta) else Friction(0.0, 0.0,
                                                                          beta * beta, 1.0)


ALPHAS = (0.5, 0.6, 0.75, 0.9, 1.0)
BETAS = (1.0, 1.5, 2.0, 4.0, math.inf)


def breathing(grids: Grids, out: str, progress: sim.Progress) -> Section:
    """(3.15) and (3.17): net displacement per breathing cycle against delta."""
    section = Section('breathing', 'Breathers: (3.15) dry and (3.17) Newtonian', out,
                      'Breathers')
    section.text(
        'One cycle of l(t) = L + delta sin^2(pi t/T) (T = 2 s, sampled at 10 setpoints/s '
        'plus the peak), simulated exactly, against (3.15) (2 alpha - 1)|delta| and (3.17) '
        '(beta - 1)/(beta + 1)|delta|. delta < 0 is a contraction first. Dry laws '
        '(alpha, 1 - alpha), Newtonian (0, 0, beta^2, 1); beta = inf is mu_+ = 0.')
    deltas = np.linspace(-0.9, 2.0, grids.breathing_deltas)
    deltas = deltas[np.abs(deltas) > 1e-9]
    jobs, points = [], []
    for kind, values in (('dry', ALPHAS), ('newtonian', BETAS)):
        for value in values:
            friction = _dry(value) if kind == 'dry' else _newtonian(value)
            for delta in deltas:
                jobs.append(sim.Job(Breathing(L, float(delta), 2.0, 1), friction))
                closed = (th.eq_3_15(delta, value) if kind == 'dry'
                          else th.eq_3_17(delta, value))
                points.append({'kind': kind, 'alpha' if kind == 'dry' else 'beta': value,
                               'law': law_list(friction), 'delta': float(delta),
                               'period': 2.0, 'segments': 1, 'closed_form': float(closed),
                               'equation': '(3.15)' if kind == 'dry' else '(3.17)'})
    for point, value in zip(points, sim.displacements(jobs, progress)):
        point.update(simulated=float(value), diff=float(value - point['closed_form']))
    section.data['points'] = points

    fig, axes = comparison_figure(2, (10.5, 6.2))
    dense = np.linspace(-0.9, 2.0, 300)
    kinds = (('dry', ALPHAS, 'alpha', '(3.15)'), ('newtonian', BETAS, 'beta', '(3.17)'))
    for col, (kind, values, key, eq) in enumerate(kinds):
        top, bottom = axes[0, col], axes[1, col]
        for k, value in enumerate(values):
            color = COLORS[k]
            sel = [p for p in points if p['kind'] == kind and p[key] == value]
            closed = ([th.eq_3_15(d, value) for d in dense] if kind == 'dry'
                      else [th.eq_3_17(d, value) for d in dense])
            symbol = '\\alpha' if kind == 'dry' else '\\beta'
            shown = '\\infty' if math.isinf(value) else f'{value:g}'
            top.plot(dense, closed, color=color, label=f'{eq}, ${symbol} = {shown}$')
            top.plot([p['delta'] for p in sel], [p['simulated'] for p in sel], 'o', mfc='none',
                     color=color)
            bottom.semilogy([p['delta'] for p in sel], log_floor([p['diff'] for p in sel]),
                            'o', mfc='none', color=color)
        top.plot([], [], 'o', mfc='none', color='k', label='simulated')
        top.set_title(f'{eq}: net displacement per breathing cycle, '
                      + ('dry friction' if kind == 'dry' else 'Newtonian friction'))
        top.set_ylabel('$\\Delta x_1$ [m] (L = 1 m)')
        top.legend(loc='upper left')
        bottom.set_xlabel('$\\delta$ [m] (peak length change; < 0: contraction)')
        bottom.set_ylabel('|simulated $-$ closed form| [m]\n(exact zeros at 1e-17)')
        bottom.set_ylim(1e-18, 1e-12)
    section.figure(fig, 'breathing.png', '(3.15) and (3.17): displacement per breathing cycle '
                   'against delta, simulated (circles) and closed form (lines); below, their '
                   'difference (exact zeros drawn at 1e-17).')
    rows, worst = [], 0.0
    for kind, values, key, eq in (('dry', ALPHAS, 'alpha', '(3.15)'),
                                  ('newtonian', BETAS, 'beta', '(3.17)')):
        for value in values:
            sel = [p for p in points if p['kind'] == kind and p[key] == value]
            coefficient = (2.0 * value - 1.0 if kind == 'dry'
                           else (1.0 if math.isinf(value) else (value - 1.0) / (value + 1.0)))
            fitted = np.polyfit([abs(p['delta']) for p in sel], [p['simulated'] for p in sel],
                                1)[0]
            err = max(abs(p['diff']) for p in sel)
            worst = max(worst, err)
            rows.append([eq, f'{key} = {number(value)}', law_text(_dry(value) if kind == 'dry'
                                                                  else _newtonian(value)),
                         number(coefficient), number(fitted, 12), diff(err)])
    section.table(['equation', 'parameter', 'law', 'coefficient of |delta|',
                   'fitted slope of simulated vs |delta|', 'max |sim - closed|'], rows)
    section.text(f'Exact: worst difference {diff(worst)} m over {len(points)} cycles, '
                 'extension and contraction first alike. alpha = 1 (tau_+ = 0) gives '
                 '|delta| and beta = inf (mu_+ = 0) gives |delta|: the ranges "(0, 1)" and '
                 '"(0, +inf)" of the paper are closed at the top (errata).')
    section.data['worst'] = worst
    section.add_summary('breathing cycle vs delta', '(3.15), (3.17)', len(points), worst,
                        'exact (rounding)')
    return section


LAM_RATIOS = (0.01, 0.1, 0.5)
STRIDE_DELTA = 0.2


def _stride_threshold(kind, lam, h):
    if kind == 'dry':
        return th.eq_3_27(STRIDE_DELTA, lam, h, 0.5)[1]
    return th.eq_3_30(STRIDE_DELTA, lam, h, 1.0)[1]


def composite(grids: Grids, out: str, progress: sim.Progress) -> Section:
    """Section 3.3: sign of the composite stride's displacement over (alpha or beta, h, lam)."""
    section = Section('composite', 'Section 3.3: the composite stride A-B-C-D', out,
                      'Sec. 3.3 stride')
    section.text(
        f'The stride A = (lam + delta, lam) -> B = (lam, lam + delta) -> C = h B -> D = h A '
        f'(delta = {STRIDE_DELTA} m, legs at one speed, period 3 s) simulated exactly over '
        '(alpha or beta, h, lam/delta); the sign of the simulated net displacement against '
        '(3.26)/(3.27) (dry, law (alpha, 1 - alpha)) and (3.29)/(3.30) (Newtonian, law '
        '(0, 0, beta^2, 1)).')
    n = grids.stride_points
    hs = np.geomspace(1.02, 1000.0, n)
    params = {'dry': np.linspace(0.5, 0.75, n), 'newtonian': np.linspace(1.0, 2.3, n)}
    jobs, points = [], []
    for kind in ('dry', 'newtonian'):
        for ratio in LAM_RATIOS:
            lam = ratio * STRIDE_DELTA
            for h in hs:
                for value in params[kind]:
                    friction = (Friction(value, 1.0 - value) if kind == 'dry'
                                else Friction(0.0, 0.0, value * value, 1.0))
                    jobs.append(sim.Job(composite_stride(STRIDE_DELTA, lam, float(h), 3.0),
                                        friction, 1e-9))
                    if kind == 'dry':
                        closed = th.eq_3_26(STRIDE_DELTA, lam, h, value)
                        negative, threshold = th.eq_3_27(STRIDE_DELTA, lam, h, value)
                        margin = 2.0 * value - 1.0 - threshold
                    else:
                        closed = th.eq_3_29(STRIDE_DELTA, lam, h, value)
                        negative, threshold = th.eq_3_30(STRIDE_DELTA, lam, h, value)
                        margin = value - 1.0 - threshold
                    points.append({'kind': kind, 'alpha' if kind == 'dry' else 'beta': value,
                                   'law': law_list(friction), 'h': float(h),
                                   'lam_over_delta': ratio, 'delta': STRIDE_DELTA,
                                   'lam': lam, 'closed_form': float(closed),
                                   'negative_closed': negative, 'threshold': threshold,
                                   'margin': float(margin)})
    # the limits h -> inf, lam/delta -> 0 of (3.27) and (3.30): alpha < 2/3, beta < 2
    limits = []
    for kind, edge in (('dry', 2.0 / 3.0), ('newtonian', 2.0)):
        for offset in (-0.01, 0.01):
            value = edge + offset
            friction = (Friction(value, 1.0 - value) if kind == 'dry'
                        else Friction(0.0, 0.0, value * value, 1.0))
            lam, h = 1e-4 * STRIDE_DELTA, 1e4
            jobs.append(sim.Job(composite_stride(STRIDE_DELTA, lam, h, 3.0), friction, 1e-9))
            closed = (th.eq_3_26(STRIDE_DELTA, lam, h, value) if kind == 'dry'
                      else th.eq_3_29(STRIDE_DELTA, lam, h, value))
            limits.append({'kind': kind, 'alpha' if kind == 'dry' else 'beta': value,
                           'law': law_list(friction), 'h': h, 'lam_over_delta': 1e-4,
                           'delta': STRIDE_DELTA, 'lam': lam, 'closed_form': float(closed)})
    simulated = sim.displacements(jobs, progress)
    for point, value in zip(points + limits, simulated):
        point.update(simulated=float(value), diff=float(value - point['closed_form']),
                     negative_simulated=bool(value < 0.0))
    legs = _legs(section)
    section.data.update(points=points, limits=limits, legs=legs)

    plt = pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(11.5, 7.0), sharex=True, constrained_layout=True)
    dense_h = np.geomspace(1.02, 1000.0, 300)
    for row, (kind, symbol, limit, eq) in enumerate((('dry', '\\alpha', 2.0 / 3.0, '(3.27)'),
                                                     ('newtonian', '\\beta', 2.0, '(3.30)'))):
        key = 'alpha' if kind == 'dry' else 'beta'
        for col, ratio in enumerate(LAM_RATIOS):
            ax = axes[row, col]
            sel = [p for p in points if p['kind'] == kind and p['lam_over_delta'] == ratio]
            for negative, marker, color, label in ((True, 'v', 'tab:blue', 'simulated < 0'),
                                                   (False, '^', 'tab:orange', 'simulated > 0')):
                chosen = [p for p in sel if p['negative_simulated'] == negative]
                ax.semilogx([p['h'] for p in chosen], [p[key] for p in chosen], marker,
                            color=color, ls='none', label=label, ms=4)
            wrong = [p for p in sel if p['negative_simulated'] != p['negative_closed']
                     and abs(p['margin']) > 1e-12]
            if wrong:
                ax.semilogx([p['h'] for p in wrong], [p[key] for p in wrong], 'o', ms=9,
                            mfc='none', color='red', label='sign differs from ' + eq)
            lam = ratio * STRIDE_DELTA
            edge = [_stride_threshold(kind, lam, h) for h in dense_h]
            curve = ((1.0 + np.array(edge)) / 2.0 if kind == 'dry' else 1.0 + np.array(edge))
            ax.semilogx(dense_h, curve, 'k-', label=f'boundary {eq}')
            ax.axhline(limit, color='k', ls='--', lw=1.0,
                       label=f'limit ${symbol} = {"2/3" if kind == "dry" else "2"}$')
            ax.set_title(f'{"dry" if kind == "dry" else "Newtonian"}, '
                         f'$\\lambda/\\delta = {ratio:g}$: sign of $\\Delta x_1$ vs {eq}')
            ax.set_ylabel(f'${symbol}$' + (' = $\\tau_-/(\\tau_-+\\tau_+)$' if kind == 'dry'
                                           else ' = $\\sqrt{\\mu_-/\\mu_+}$'))
            if row == 1:
                ax.set_xlabel('$h$ (scale factor of C, D)')
            if col == 0:
                ax.legend(loc='upper right' if kind == 'dry' else 'upper right')
    fig.suptitle(f'Section 3.3: composite stride A-B-C-D, $\\delta$ = {STRIDE_DELTA:g} m: sign of '
                 'the simulated net displacement, boundaries (3.27) and (3.30)')
    section.figure(fig, 'composite_stride.png', 'Section 3.3: sign of the simulated net '
                   'displacement of the composite stride (triangles) over h and alpha (top, '
                   'dry) or beta (bottom, Newtonian), with the boundaries (3.27), (3.30) '
                   '(solid) and their limits alpha = 2/3, beta = 2 (dashed).')
    rows, worst, mismatches = [], 0.0, 0
    for kind, eq in (('dry', '(3.26)/(3.27)'), ('newtonian', '(3.29)/(3.30)')):
        for ratio in LAM_RATIOS:
            sel = [p for p in points if p['kind'] == kind and p['lam_over_delta'] == ratio]
            scale = max(STRIDE_DELTA + p['lam'] * p['h'] for p in sel)
            err = max(abs(p['diff']) for p in sel)
            wrong = sum(p['negative_simulated'] != p['negative_closed']
                        and abs(p['margin']) > 1e-12 for p in sel)
            worst, mismatches = max(worst, err / scale), mismatches + wrong
            rows.append([eq, number(ratio), str(len(sel)),
                         str(sum(p['negative_simulated'] for p in sel)), str(wrong),
                         diff(err), diff(err / scale)])
    section.table(['closed form', 'lam/delta', 'strides', 'negative (simulated)',
                   'sign differs', 'max |sim - closed| [m]', 'relative to delta + h lam'],
                  rows)
    section.table(['law', 'alpha or beta', 'h', 'lam/delta', 'simulated', 'closed form',
                   'sign'],
                  [[law_text(Friction(*p['law'])), number(p.get('alpha', p.get('beta'))),
                    number(p['h']), number(p['lam_over_delta']), number(p['simulated'], 8),
                    number(p['closed_form'], 8), '-' if p['simulated'] < 0 else '+']
                   for p in limits],
                  'The limit h -> inf, lam/delta -> 0 (h = 1e4, lam/delta = 1e-4): a negative '
                  'displacement only for alpha < 2/3 (tau_-/tau_+ < 2) and beta < 2 '
                  '(mu_-/mu_+ < 4):')
    section.table(['law', 'leg', 'simulated', 'closed form (3.25)/(3.28)', 'difference'],
                  [[law_text(Friction(*leg['law'])), leg['leg'], number(leg['simulated'], 10),
                    number(leg['closed_form'], 10), diff(leg['diff'])] for leg in legs],
                  'The four legs of one stride (delta = 0.2, lam = 0.3, h = 2):')
    agreement = ('agrees with (3.27)/(3.30) at every stride: the conditions are necessary '
                 'and sufficient, not only "only if"' if mismatches == 0 else
                 f'differs from (3.27)/(3.30) at {mismatches} strides (circled)')
    section.text(f'The simulated sign {agreement}. Net displacement exact to {diff(worst)} '
                 'relative.')
    section.data.update(worst_relative=worst, mismatches=mismatches)
    section.add_summary('composite stride: sign map and net displacement',
                        '(3.25)-(3.30)', len(points) + len(limits), worst,
                        f'exact; sign matches the boundary ({mismatches} mismatches)')
    return section


def _legs(section):
    legs = []
    delta, lam, h = 0.2, 0.3, 2.0
    stroke = composite_stride(delta, lam, h, 3.0)
    for friction, closed in ((Friction(0.6, 0.4), th.eq_3_25(delta, lam, h, 0.6)),
                             (Friction(0.0, 0.0, 2.25, 1.0), th.eq_3_28(delta, lam, h, 1.5))):
        times, x = sim.runs([sim.Job(stroke, friction, 1e-9)])[0]
        for name, value, want in zip(('AB', 'BC', 'CD', 'DA'), np.diff(x), closed):
            legs.append({'law': law_list(friction), 'leg': name, 'simulated': float(value),
                         'closed_form': float(want), 'diff': float(value - want)})
    return legs
