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
The paper's errors and qualified claims (docs/paper-notes.md), each with its simulation.

Every erratum shows what is printed, what is right, and the simulation that decides
between them. Units: L = 1 m, c = 1 m/s; a law is (tau_-, tau_+, mu_-, mu_+).
"""

import math

from crawler_ros.core import theory as th
from crawler_ros.core.friction import Friction
from crawler_ros.core.strokes import Breathing, SquareWave
from crawler_ros.paper import sim
from crawler_ros.paper.grids import Grids
from crawler_ros.paper.output import (diff, law_list, law_text, log_floor, number, pyplot,
                                      richardson, Section)
from crawler_ros.paper.section4 import delta_max, sliding_bound
import numpy as np

L, C = 1.0, 1.0


def errata(grids: Grids, out: str, progress: sim.Progress) -> Section:
    """Errata: the paper's errors found by the cross-checks, each with its simulation."""
    section = Section('errata', "Errata: the paper's errors, each with its simulation", out,
                      'Errata')
    section.text(
        'What the cross-checks of `test/test_theory.py` found (docs/paper-notes.md sections '
        '1 and 2), each shown here by simulation: what is printed, what is right, and the '
        'simulated value that decides.')
    plt = pyplot()
    for step in (_eq_3_12, _limit_3_17, _swap, _special_case, _table1_cancels,
                 _orientation, _fig7_maximum, _outside_table2, _minor):
        step(section, grids, progress, plt)
    return section


def _summarise(section: Section, key: str, points: list, what: str, equation: str,
               verdict: str) -> None:
    """Keep an erratum's points and its worst |diff| (the simulation's); add its summary row."""
    worst = max(abs(p['diff']) for p in points)
    section.data[key] = {'points': points, 'worst': worst}
    section.add_summary(what, equation, len(points), worst, verdict)


# ----------------------------------------------------------------------------------------


def _eq_3_12(section, grids, progress, plt):
    friction, length = Friction(1.0, 0.5, 2.0, 1.0), 1.0
    rates = np.geomspace(1e-2, 1e2, 4 * grids.errata_points)
    velocities = sim.velocities([([length], [r], friction) for r in rates])
    points = []
    for ldot, u in zip(rates, velocities):
        tau_1, mu_1, tau_2, mu_2 = th.eq_3_5(ldot, friction)
        # the discriminant that the simulated velocity implies through the root (3.10)
        root = mu_2 + (tau_1 - tau_2) / ldot - (mu_1 - mu_2) * u / ldot
        a = (tau_1 - tau_2) / length
        low, high = th.eq_3_12(ldot, tau_1, tau_2, mu_1, mu_2)
        points.append({'ldot': float(ldot), 'simulated_velocity': float(u),
                       'delta_from_simulation': float(root * root),
                       'delta_3_9': float(th.eq_3_9(ldot, tau_1, tau_2, mu_1, mu_2)),
                       'printed_bounds': [(min(mu_1, mu_2) + a) ** 2, (max(mu_1, mu_2) + a) ** 2],
                       'corrected_bounds': [low, high]})
    for p in points:
        lo, hi = p['printed_bounds']
        p['printed_holds'] = bool(lo < p['delta_3_9'] < hi)
        lo, hi = p['corrected_bounds']
        p['corrected_holds'] = bool(lo <= p['delta_3_9'] * (1 + 1e-12)
                                    and p['delta_3_9'] <= hi * (1 + 1e-12))
    fig, ax = plt.subplots(figsize=(7.0, 4.2), constrained_layout=True)
    ax.loglog(rates, [p['delta_3_9'] for p in points], 'k-', label='$\\Delta$ of (3.9)')
    ax.loglog(rates, [p['delta_from_simulation'] for p in points], 'o', mfc='none',
              color='tab:blue', label='$\\Delta$ implied by the simulated $\\dot x_1$ via (3.10)')
    ax.loglog(rates, [p['corrected_bounds'][0] for p in points], '-', color='tab:green',
              label='(3.12) corrected, $(\\tau_1-\\tau_2)/\\dot l$: bounds')
    ax.loglog(rates, [p['corrected_bounds'][1] for p in points], '-', color='tab:green')
    ax.loglog(rates, [p['printed_bounds'][0] for p in points], '--', color='tab:red',
              label='(3.12) printed, $(\\tau_1-\\tau_2)/l$, $l = 1$: bounds')
    ax.loglog(rates, [p['printed_bounds'][1] for p in points], '--', color='tab:red')
    ax.set_xlabel('$\\dot l$ [m/s] (elongation)')
    ax.set_ylabel('$\\Delta$ [(N s/m$^2$)$^2$]')
    ax.set_title(f'(3.12): bounds on the discriminant, law {law_text(friction)}, $l$ = 1 m')
    ax.legend(loc='upper right')
    tau_1, mu_1, tau_2, mu_2 = th.eq_3_5(0.1, friction)
    printed = ((min(mu_1, mu_2) + (tau_1 - tau_2)) ** 2, (max(mu_1, mu_2) + tau_1 - tau_2) ** 2)
    disc = th.eq_3_9(0.1, tau_1, tau_2, mu_1, mu_2)
    corrected = th.eq_3_12(0.1, tau_1, tau_2, mu_1, mu_2)
    wrong = sum(not p['printed_holds'] for p in points)
    section.text(
        '### (3.12): (tau_1 - tau_2)/l must be (tau_1 - tau_2)/ldot\n\n'
        'Printed: (min{mu_1, mu_2} + (tau_1 - tau_2)/l)^2 < Delta < (max{mu_1, mu_2} + '
        '(tau_1 - tau_2)/l)^2. Right: /ldot (tau/l does not even have the dimension of mu). '
        f'Law {law_text(friction)}, l = 1, ldot = 0.1: Delta = {number(disc)}; printed bounds '
        f'({number(printed[0])}, {number(printed[1])}), false; corrected '
        f'({number(corrected[0])}, {number(corrected[1])}). Over ldot in [1e-2, 1e2] the '
        f'printed bounds fail at {wrong} of {len(points)} rates, the corrected ones at '
        f'{sum(not p["corrected_holds"] for p in points)}; the simulated velocity implies '
        'the Delta of (3.9) (to '
        f'{diff(max(abs(p["delta_from_simulation"] / p["delta_3_9"] - 1) for p in points))} '
        'relative), so the root selection x1dot^- that follows is right.')
    section.figure(fig, 'errata_3_12.png', '(3.12): the discriminant of (3.9) (line), as '
                   'implied by the simulated velocity (circles), between the corrected bounds '
                   '(green) and outside the printed ones (red, dashed).')
    section.data['eq_3_12'] = {'law': law_list(friction), 'length': length, 'points': points,
                               'at_0_1': {'delta': disc, 'printed': printed,
                                          'corrected': corrected}}
    section.add_summary('(3.12) bounds: printed /l vs corrected /ldot', '(3.12)', len(points),
                        None, f'printed wrong at {wrong}/{len(points)} rates; corrected hold')


def _limit_3_17(section, grids, progress, plt):
    delta = 0.3
    ratios = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6]
    laws = [Friction(0.0, 0.0, r, 1.0) for r in ratios] + [Friction(0.0, 0.0, 1.0, 0.0)]
    simulated = sim.displacements([sim.Job(Breathing(L, delta, 0.5, 1), f) for f in laws],
                                  progress)
    points = [{'law': law_list(f), 'mu_ratio': f.mu_minus / f.mu_plus if f.mu_plus else None,
               'beta': f.beta, 'delta': delta, 'simulated': float(s),
               'closed_form': th.eq_3_17(delta, f.beta),
               'diff': float(s - th.eq_3_17(delta, f.beta))}
              for f, s in zip(laws, simulated)]
    fig, ax = plt.subplots(figsize=(6.5, 3.8), constrained_layout=True)
    dense = np.geomspace(1.0, 1e7, 200)
    beta = np.sqrt(dense)
    ax.semilogx(dense, (beta - 1) / (beta + 1), 'k-', label='(3.17): $(\\beta-1)/(\\beta+1)$')
    ax.semilogx(ratios, [p['simulated'] / delta for p in points[:-1]], 'o', mfc='none',
                color='tab:blue', label='simulated breather, $\\delta$ = 0.3')
    ax.axhline(points[-1]['simulated'] / delta, color='tab:green', ls='--',
               label='simulated, $\\mu_+ = 0$ ($\\beta = \\infty$)')
    ax.set_xlabel('$\\mu_-/\\mu_+ = \\beta^2$ (Newtonian: $\\tau_\\pm = 0$)')
    ax.set_ylabel('$\\Delta_N x_1 / |\\delta|$')
    ax.set_title('After (3.17): the limit is $\\mu_-/\\mu_+\\to\\infty$, not $\\tau_-/\\tau_+$')
    ax.legend(loc='lower right')
    section.text(
        '### After (3.17): tau_-/tau_+ -> infinity must be mu_-/mu_+ -> infinity\n\n'
        'Printed: "infinite contrast ... (tau_-/tau_+ -> infinity, and hence beta -> '
        '+infinity) leads to Delta_N x1 -> delta". In the Newtonian case the tau vanish and '
        'beta = sqrt(mu_-/mu_+); the sentence is copied from the dry case after (3.15). '
        'Simulated Newtonian breathers (delta = 0.3) reach delta as mu_-/mu_+ grows:')
    section.table(['law', 'mu_-/mu_+', 'simulated', '(3.17)', 'simulated / delta'],
                  [[law_text(Friction(*p['law'])), number(p['mu_ratio']),
                    number(p['simulated'], 8), number(p['closed_form'], 8),
                    number(p['simulated'] / delta, 8)] for p in points])
    section.figure(fig, 'errata_3_17.png', "After (3.17): the Newtonian breather's "
                   'displacement per |delta| tends to 1 as mu_-/mu_+ -> infinity; simulated '
                   '(circles) on (3.17) (line).')
    _summarise(section, 'limit_3_17', points, 'Newtonian breather as mu_-/mu_+ -> inf',
               '(3.17), text', 'text names tau_-/tau_+, must be mu_-/mu_+')


def _swap(section, grids, progress, plt):
    n, delta = grids.errata_segments, 0.25
    cases = [('Newtonian', Friction(0.0, 0.0, 4.0, 1.0), (-0.95, -0.05)),
             ('Bingham', Friction(0.0, 0.8, 2.0, 1.0), (-0.95, -0.15))]
    points, jobs = [], []
    for name, friction, (low, high) in cases:
        for eps in np.unique(np.round(np.linspace(low, high, grids.errata_points) * 20) / 20):
            eps = float(eps)
            full = th.sliding_displacement(delta, L, eps, C, friction)
            half = th.eq_4_22(delta, L, eps, C, -friction.tau_plus, friction.mu_plus,
                              friction.mu_plus)
            points.append({'case': name, 'law': law_list(friction), 'epsilon': eps,
                           'delta': delta, 'segments': [n, 2 * n], 'full_swap': full,
                           'half_swap': half, 'closed_form': full,
                           'regime': th.table2_regime(eps, delta, L, C, friction)})
            jobs += [sim.Job(SquareWave(L, eps, delta, C, m), friction) for m in (n, 2 * n)]
    values = sim.displacements(jobs, progress).reshape(-1, 2)
    for p, (coarse, fine) in zip(points, values):
        p.update(simulated_n=[float(coarse), float(fine)],
                 simulated=float(richardson(coarse, fine)))
        p.update(diff=p['simulated'] - p['full_swap'], diff_half=p['simulated'] - p['half_swap'])
    fig, axes = plt.subplots(1, 2, figsize=(10.5, 4.0), constrained_layout=True)
    for ax, (name, friction, (low, high)) in zip(axes, cases):
        dense = np.linspace(low, high, 200)
        ax.plot(dense, [th.sliding_displacement(delta, L, e, C, friction) for e in dense],
                'k-', label='full swap $(\\tau_-,\\mu_-)\\leftrightarrow(-\\tau_+,\\mu_+)$ '
                '(corrected)')
        ax.plot(dense, [th.eq_4_22(delta, L, e, C, -friction.tau_plus, friction.mu_plus,
                                   friction.mu_plus) for e in dense], '--', color='tab:red',
                label='half swap as printed: $\\tau_-\\to-\\tau_+$, $\\mu_-\\to\\mu_+$')
        sel = [p for p in points if p['case'] == name]
        ax.plot([p['epsilon'] for p in sel], [p['simulated'] for p in sel], 'o', mfc='none',
                color='tab:blue', label=f'simulated, Richardson N = {n}, {2 * n}')
        ax.set_xlabel('$\\varepsilon$ (contraction wave)')
        ax.set_ylabel('$\\Delta x_1$ [m]')
        ax.set_title(f'(4.22) for contraction waves, {name} law {law_text(friction)}, '
                     f'$\\delta$ = {delta:g}', fontsize=8.5)
        ax.legend(loc='best')
    section.text(
        '### After (4.22): the contraction-wave rule names only half the swap\n\n'
        'Printed: "the formulae above can still be applied, provided that we replace tau_- '
        'with -tau_+ and mu_- with mu_+". Right: the full swap (tau_-, mu_-) <-> (-tau_+, '
        'mu_+), i.e. (tau_-, tau_+, mu_-, mu_+) -> (-tau_+, -tau_-, mu_+, mu_-) in (4.12)-'
        '(4.22): with eps < 0 the deformed part slides forward and the rest backward. The '
        "paper's own (4.23) and its beta -> 1/beta for (4.24) are the full swap. Sliding "
        f'contraction waves of width delta = {delta} simulated on N = {n}, {2 * n} segments '
        'and extrapolated:')
    table = []
    for name, _, _ in cases:
        sel = [p for p in points if p['case'] == name]
        for target in (-0.9, -0.5, -0.2):
            best = min(sel, key=lambda p: abs(p['epsilon'] - target))
            if best not in table:
                table.append(best)
    section.table(['law', 'eps', 'simulated (Richardson)', 'full swap', 'half swap (printed)',
                   'sim - full', 'sim - half'],
                  [[law_text(Friction(*p['law'])), number(p['epsilon']),
                    number(p['simulated'], 7), number(p['full_swap'], 7),
                    number(p['half_swap'], 7), diff(p['diff']), diff(p['diff_half'])]
                   for p in table])
    section.figure(fig, 'errata_swap.png', 'After (4.22): contraction waves, simulated '
                   '(circles) on the full swap (line), away from the printed half swap '
                   '(dashed).')
    worst = max(abs(p['diff']) for p in points)
    worst_half = min(abs(p['diff_half']) for p in points)
    section.data['swap'] = {'points': points, 'worst_full': worst, 'closest_half': worst_half}
    section.add_summary('contraction waves: full vs printed half swap', '(4.22) for eps < 0',
                        len(points), worst,
                        f'printed rule wrong (off by >= {diff(worst_half)} m); full swap holds')


def _special_case(section, grids, progress, plt):
    eps, delta, tau = 0.5, 0.3, 0.4
    mu_minus, mu_plus = 2.0, 3.0            # (1 + eps) mu_- = mu_+ exactly
    args = (delta, L, eps, C, tau)
    star = th.eq_4_22_star(*args, mu_minus, mu_plus)
    offsets = np.geomspace(1e-1, 1e-13, 4 * grids.errata_points)
    points = []
    for offset in offsets:
        mm = mu_minus * (1.0 + offset)
        points.append({'offset': float(offset), 'mu_minus': mm,
                       'printed': th.eq_4_22_printed(*args, mm, mu_plus),
                       'stable': th.eq_4_22(*args, mm, mu_plus)})
    n = 5 * (grids.errata_segments // 5)
    checked = [0.0, 1e-9, 1e-6, 1e-3]
    jobs = [sim.Job(SquareWave(L, eps, delta, C, m),
                    Friction(tau, 0.0, mu_minus * (1 + off), mu_plus))
            for off in checked for m in (n, 2 * n)]
    values = sim.displacements(jobs, progress).reshape(-1, 2)
    sims = []
    for off, (coarse, fine) in zip(checked, values):
        mm = mu_minus * (1.0 + off)
        with np.errstate(all='ignore'):
            try:
                printed = th.eq_4_22_printed(*args, mm, mu_plus)
            except ZeroDivisionError:
                printed = None
        sims.append({'offset': off, 'segments': [n, 2 * n], 'simulated_n': [coarse, fine],
                     'simulated': float(richardson(coarse, fine)),
                     'stable': th.eq_4_22(*args, mm, mu_plus), 'printed': printed,
                     'closed_form': th.eq_4_22(*args, mm, mu_plus), 'star': star})
    for s in sims:
        s['diff'] = s['simulated'] - s['stable']
    fig, ax = plt.subplots(figsize=(6.8, 4.0), constrained_layout=True)
    ax.loglog(offsets, log_floor([p['printed'] - star for p in points]), 'o-', color='tab:red',
              mfc='none', label='|(4.22) printed $-$ (4.22*)|')
    ax.loglog(offsets, log_floor([p['stable'] - star for p in points]), 's-',
              color='tab:blue', mfc='none', label='|(4.22) stable form $-$ (4.22*)|')
    ax.loglog(offsets, 0.1 * offsets, 'k:', lw=1, label='O(offset): the true change')
    ax.set_xlabel('relative offset of $\\mu_-$ from $(1+\\varepsilon)\\mu_- = \\mu_+$')
    ax.set_ylabel('|difference| [m]')
    ax.set_title(f'(4.22) near footnote 2: law ({tau:g}, 0, $2(1+$offset$)$, 3), '
                 f'$\\varepsilon$ = {eps:g}, $\\delta$ = {delta:g}')
    ax.legend(loc='upper right')
    section.text(
        '### (4.15), (4.21), (4.22), (4.24): right, but unusable near (1 + eps) mu_- = mu_+\n\n'
        'The printed forms are correct, but their first and log terms cancel as k = (1 + eps) '
        'mu_- - mu_+ -> 0 (the log term is O(1/k^2)); theory.py uses an equivalent stable '
        'form (docs/paper-notes.md 1.4), which is (4.22*) of footnote 2 at k = 0. Simulated '
        f'(Richardson N = {n}, {2 * n}) at and near the special case:')
    section.table(['offset of mu_-', 'simulated', 'stable form', 'printed (4.22)',
                   'sim - stable'],
                  [[number(s['offset']), number(s['simulated'], 10), number(s['stable'], 10),
                    number(s['printed'], 10) if s['printed'] is not None else
                    'division by zero', diff(s['diff'])] for s in sims])
    section.figure(fig, 'errata_4_22.png', '(4.22) near the special case of footnote 2: the '
                   'printed form (red) departs from (4.22*) by far more than the true O(offset) '
                   'change as the offset shrinks; the stable form (blue) does not.')
    worst = max(abs(s['diff']) for s in sims)
    section.data['special_case'] = {'law': [tau, 0.0, mu_minus, mu_plus], 'epsilon': eps,
                                    'delta': delta, 'star': star, 'offsets': points,
                                    'simulated': sims, 'worst': worst}
    section.add_summary('sliding wave at (1 + eps) mu_- = mu_+', '(4.22), (4.22*)', len(sims),
                        worst, 'printed form cancels; stable form = simulation')


def _table1_cancels(section, grids, progress, plt):
    ldot = 0.01
    offsets = np.geomspace(1e-1, 1e-13, 4 * grids.errata_points)
    laws = [Friction(1.0, 0.5, 1.0 + off, 1.0) for off in offsets]
    exact = sim.velocities([([1.0], [ldot], f) for f in laws])
    rates = np.geomspace(1e-9, 1.0, 4 * grids.errata_points)
    law = Friction(1.0, 0.5, 2.0, 1.0)
    exact_rates = sim.velocities([([1.0], [r], law) for r in rates])
    near, slow = [], []
    for off, f, u in zip(offsets, laws, exact):
        near.append({'offset': float(off), 'law': law_list(f), 'ldot': ldot,
                     'simulated': float(u), 'closed_form': th.table1_velocity(ldot, f),
                     'printed': th.table1_printed(ldot, f)})
    for r, u in zip(rates, exact_rates):
        slow.append({'ldot': float(r), 'law': law_list(law), 'simulated': float(u),
                     'closed_form': th.table1_velocity(r, law),
                     'printed': th.table1_printed(r, law)})
    fig, axes = plt.subplots(1, 2, figsize=(10.5, 3.9), constrained_layout=True)
    for ax, data, key, label in ((axes[0], near, 'offset', '$\\mu_-/\\mu_+ - 1$'),
                                 (axes[1], slow, 'ldot', '$\\dot l$ [m/s]')):
        xs = [p[key] for p in data]
        ax.loglog(xs, log_floor([(p['printed'] - p['simulated']) / p['simulated']
                                 for p in data]), 'o-', mfc='none', color='tab:red',
                  label='Table 1 printed (right column)')
        ax.loglog(xs, log_floor([(p['closed_form'] - p['simulated']) / p['simulated']
                                 for p in data]), 's-', mfc='none', color='tab:blue',
                  label='Table 1 stable form (theory.table1_velocity)')
        ax.set_xlabel(label)
        ax.set_ylabel('relative difference to the exact balance')
        ax.legend(loc='upper right')
    axes[0].set_title(f'Table 1 right column: law (1, 0.5, 1 + offset, 1), '
                      f'$\\dot l$ = {ldot:g}', fontsize=8.5)
    axes[1].set_title(f'Table 1 right column: law {law_text(law)}, '
                      '$\\tau/|\\dot l| \\gg \\mu$', fontsize=8.5)
    pick = min(near, key=lambda p: abs(p['offset'] - 1e-9))
    section.text(
        '### Table 1, right column: right, but cancelling\n\n'
        'Both columns are the root x1dot^- of (3.7) and right for either orientation; the '
        'printed right column cancels when mu_- ~ mu_+ or tau/|ldot| >> mu. '
        f'Law (1, 0.5, 1 + {number(pick["offset"], 2)}, 1), ldot = {ldot}: exact balance '
        f'{number(pick["simulated"], 15)}, stable form {number(pick["closed_form"], 15)}, '
        f'printed {number(pick["printed"], 15)} (relative error '
        f'{diff((pick["printed"] - pick["simulated"]) / pick["simulated"])}).')
    section.figure(fig, 'errata_table1.png', 'Table 1, right column: the printed form (red) '
                   'loses digits against the exact balance as mu_- -> mu_+ (left) or ldot -> 0 '
                   '(right); the rationalised form (blue) does not.')
    worst = max(abs(p['closed_form'] - p['simulated']) / abs(p['simulated'])
                for p in near + slow)
    section.data['table1_cancels'] = {'near_equal_mu': near, 'slow': slow, 'worst': worst}
    section.add_summary('Table 1 right column near mu_- = mu_+', 'Table 1', len(near + slow),
                        worst, 'printed cancels; stable form exact (relative)')


def _orientation(section, grids, progress, plt):
    friction, delta = Friction(0.3, 0.5, 4.0, 1.0), 0.3
    periods = np.geomspace(0.01, 100.0, 2 * grids.errata_points)
    jobs = [sim.Job(Breathing(L, delta, float(t), 1), friction, 400.0 / t) for t in periods]
    simulated = sim.displacements(jobs, progress)
    points = [{'law': law_list(friction), 'delta': delta, 'period': float(t),
               'samples_per_period': 400, 'simulated': float(s),
               'closed_form': th.breathing_displacement(delta, float(t), friction)}
              for t, s in zip(periods, simulated)]
    for p in points:
        p['diff'] = p['simulated'] - p['closed_form']
    fig, ax = plt.subplots(figsize=(6.8, 4.0), constrained_layout=True)
    dense = np.geomspace(0.01, 100.0, 200)
    ax.semilogx(dense, [th.breathing_displacement(delta, t, friction) for t in dense], 'k-',
                label='Table 1 integrated over the $\\sin^2$ stroke')
    ax.semilogx(periods, simulated, 'o', mfc='none', color='tab:blue',
                label='simulated (400 setpoints per period)')
    ax.axhline(0.0, color='k', lw=0.6)
    ax.set_xlabel('period $T$ [s]')
    ax.set_ylabel('$\\Delta x_1$ per cycle [m]')
    ax.set_title(f'Bingham breather {law_text(friction)} (oriented by $\\mu$, (3.13)), '
                 f'$\\delta$ = {delta:g}', fontsize=8.5)
    ax.legend(loc='upper right')
    negative = [p for p in points if p['simulated'] < 0.0]
    section.text(
        '### Section 3.3: "both produce a positive displacement" holds for dry and Newtonian '
        'laws only\n\n'
        'Printed: the breather and the constant-length crawler "both produce a positive '
        'displacement, namely, a net displacement in the direction of least frictional '
        'resistance". For a Bingham law (3.13) orients the axis by mu alone when mu_- != '
        "mu_+; if then tau_- < tau_+, the breather's direction depends on its speed. "
        f'Law {law_text(friction)}, delta = {delta}: the simulated cycle is negative for '
        f'{len(negative)} of {len(points)} periods (the slow ones) and positive for the fast '
        'ones.')
    section.figure(fig, 'errata_orientation.png', 'Section 3.3: a Bingham breather oriented by '
                   '(3.13) moves backwards when slow; simulated (circles) on Table 1 '
                   'integrated (line).')
    _summarise(section, 'orientation', points, 'Bingham breather vs period: sign changes',
               'Table 1, sec. 3.3', 'claim fails for Bingham laws (negative when slow)')


def _fig7_maximum(section, grids, progress, plt):
    n, beta2, eps = grids.errata_segments, 4.0, 0.5
    friction = Friction(0.0, 0.0, beta2, 1.0)
    deltas = np.round(np.arange(1, 20) * 0.05, 2)
    jobs = [sim.Job(SquareWave(L, eps, float(d), C, m), friction)
            for d in deltas for m in (n, 2 * n)]
    values = sim.displacements(jobs, progress).reshape(-1, 2)
    points = [{'law': law_list(friction), 'epsilon': eps, 'delta': float(d),
               'segments': [n, 2 * n], 'simulated_n': [float(a), float(b)],
               'simulated': float(richardson(a, b)),
               'closed_form': th.eq_4_24(float(d), L, eps, math.sqrt(beta2))}
              for d, (a, b) in zip(deltas, values)]
    for p in points:
        p['diff'] = p['simulated'] - p['closed_form']
    fig, ax = plt.subplots(figsize=(6.5, 3.8), constrained_layout=True)
    dense = np.linspace(0.005, 0.995, 200)
    ax.plot(dense, [th.eq_4_24(d, L, eps, 2.0) for d in dense], 'k-', label='(4.24)')
    ax.plot(deltas, [p['simulated'] for p in points], 'o', mfc='none', color='tab:blue',
            label=f'simulated, Richardson N = {n}, {2 * n}')
    ax.axvline(0.25, color='tab:red', ls=':', label='$\\delta/L$ = 0.25 of Fig. 7')
    ax.set_xlabel('$\\delta / L$ (wave width)')
    ax.set_ylabel('$\\Delta_N x_1 / L$')
    ax.set_title(f'Fig. 7 caption: no maximum at $\\delta/L$ = 0.25 ($\\beta^2$ = {beta2:g}, '
                 f'$\\varepsilon$ = {eps:g})')
    ax.legend(loc='lower right')
    section.text(
        '### Fig. 7 caption: "maximum displacement" is the displacement at delta/L = 0.25\n\n'
        'Newtonian sliding has no bound on delta (Table 2) and |Delta| grows with delta, so '
        'Fig. 7 shows the displacement at delta/L = 0.25, not a maximum (Fig. 6\'s "maximum" '
        f'is right: it is -eps delta_max). beta^2 = {beta2:g}, eps = {eps}: simulated '
        f'{number(points[4]["simulated"], 5)} at delta = 0.25, '
        f'{number(points[-1]["simulated"], 5)} at delta = {number(points[-1]["delta"])}.')
    section.figure(fig, 'errata_fig7.png', 'Fig. 7 caption: the Newtonian sliding displacement '
                   'keeps growing with the wave width; simulated (circles) on (4.24) (line).')
    _summarise(section, 'fig7_maximum', points, 'Newtonian sliding vs width', 'Fig. 7 caption',
               'wording: not a maximum')


def _outside_table2(section, grids, progress, plt):
    n = 20 * max(1, grids.errata_segments // 20)
    slide_law, slide_eps = Friction(0.5, 0.0, 1.0, 2.0), 0.5
    dry_law, dry_eps = Friction(1.0, 1.0), 0.5
    bound = sliding_bound(slide_law, slide_eps)
    dmax = delta_max(dry_law, dry_eps)
    grid = np.round(np.linspace(0.05, 0.95, 2 * grids.errata_points + 1), 3)
    grid = np.unique(np.round(grid * 20) / 20)
    # not at a bound itself: there the continuum motion is not unique (notes 2.6)
    slide_deltas = grid[np.abs(grid - bound) > 0.01]
    dry_deltas = grid[np.abs(grid - dmax) > 0.01]
    jobs = []
    for friction, eps, deltas in ((slide_law, slide_eps, slide_deltas),
                                  (dry_law, dry_eps, dry_deltas)):
        jobs += [sim.Job(SquareWave(L, eps, float(d), C, m), friction)
                 for d in deltas for m in (n, 2 * n)]
    values = sim.displacements(jobs, progress).reshape(-1, 2)
    values = (values[:len(slide_deltas)], values[len(slide_deltas):])
    saturated = th.sliding_beyond_bound(L, slide_eps, C, slide_law)
    jump = th.dry_wave_beyond_stick_slip(L, dry_eps, C, dry_law.tau_minus, dry_law.tau_plus)
    slide_points, dry_points = [], []
    for d, (a, b) in zip(slide_deltas, values[0]):
        inside = d < bound
        slide_points.append({
            'law': law_list(slide_law), 'epsilon': slide_eps, 'delta': float(d),
            'segments': [n, 2 * n], 'simulated_n': [float(a), float(b)],
            'simulated': float(richardson(a, b)), 'inside': bool(inside),
            'regime': th.table2_regime(slide_eps, d, L, C, slide_law),
            'closed_form': th.sliding_displacement(float(d), L, slide_eps, C, slide_law)
            if inside else saturated,
            'carried_on': th.sliding_displacement(float(d), L, slide_eps, C, slide_law)})
    for d, (a, b) in zip(dry_deltas, values[1]):
        inside = d <= dmax
        dry_points.append({
            'law': law_list(dry_law), 'epsilon': dry_eps, 'delta': float(d),
            'segments': [n, 2 * n], 'simulated_n': [float(a), float(b)],
            'simulated': float(richardson(a, b)), 'inside': bool(inside),
            'regime': th.table2_regime(dry_eps, d, L, C, dry_law),
            'closed_form': th.eq_4_7(float(d), dry_eps) if inside else jump})
    for p in slide_points + dry_points:
        p['diff'] = p['simulated'] - p['closed_form']
        p['diff_finest'] = p['simulated_n'][1] - p['closed_form']
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.2), constrained_layout=True)
    ax = axes[0]
    inside = np.linspace(0.01, bound, 100)
    beyond = np.linspace(bound, 0.99, 100)
    ax.plot(inside, [th.sliding_displacement(d, L, slide_eps, C, slide_law) for d in inside],
            'k-', label='(4.22), sliding (Table 2)')
    ax.plot(beyond, [th.sliding_displacement(d, L, slide_eps, C, slide_law) for d in beyond],
            ':', color='tab:red', label='(4.22) carried past its bound')
    ax.plot(beyond, np.full_like(beyond, saturated), '--', color='tab:green',
            label='saturated: (4.22) at the bound (not in the paper)')
    ax.axvline(bound, color='gray', lw=0.8)
    ax.plot(slide_deltas, [p['simulated'] for p in slide_points], 'o', mfc='none',
            color='tab:blue', label=f'simulated, Richardson N = {n}, {2 * n}')
    ax.set_title(f'past the sliding bound (4.14): law {law_text(slide_law)}, '
                 f'$\\varepsilon$ = {slide_eps:g}', fontsize=8.5)
    ax.set_xlabel('$\\delta / L$ (bound %.3f)' % bound)
    ax.set_ylabel('$\\Delta x_1$ per wave [m]')
    ax.legend(loc='lower right')
    ax = axes[1]
    inside = np.linspace(0.01, dmax, 100)
    beyond = np.linspace(dmax, 0.99, 100)
    ax.plot(inside, -dry_eps * inside, 'k-', label='(4.7), stick-slip (Table 2)')
    ax.plot(beyond, np.full_like(beyond, jump), '--', color='tab:green',
            label='$\\varepsilon(L - 2\\delta_{max})$ (not in the paper)')
    ax.axvline(dmax, color='gray', lw=0.8)
    ax.plot(dry_deltas, [p['simulated'] for p in dry_points], 'o', mfc='none', color='tab:blue',
            label=f'simulated, Richardson N = {n}, {2 * n}')
    ax.axhline(0.0, color='k', lw=0.6)
    ax.set_title(f'past $\\delta_{{max}}$ (4.9): dry law {law_text(dry_law)}, '
                 f'$\\varepsilon$ = {dry_eps:g}', fontsize=8.5)
    ax.set_xlabel('$\\delta / L$ ($\\delta_{max}$ = %.3f)' % dmax)
    ax.set_ylabel('$\\Delta x_1$ per wave [m]')
    ax.legend(loc='center right')
    section.text(
        "### Outside Table 2: the modes mix, and the paper's working assumption fails\n\n"
        'The paper assumes "only one of the two modes of locomotion can be activated" and '
        'leaves the rest of Table 2 blank. Simulated past the bounds: a sliding wave wider '
        'than the bound of (4.14) anchors its deformed part for part of the cycle, and the '
        'displacement saturates at (4.22) at the bound, whatever delta (not (4.22) carried '
        'on); a dry wave wider than delta_max of (4.9) jumps from -eps delta_max to eps (L - '
        '2 delta_max), of the other sign when delta_max < L/2. Both are mixed motions '
        '(regime "neither"; see the Table 2 map), and (4.4)-(4.5)\'s "inverted stick-slip" '
        'is what the motion does over parts of such cycles. Near the bound the N-segment '
        'body has not yet converged (a few L/N).')
    section.figure(fig, 'errata_outside_table2.png', 'Outside Table 2: past the sliding bound '
                   'the displacement saturates (left); past delta_max a dry wave jumps to eps '
                   '(L - 2 delta_max) (right); simulated (circles).')
    far = [p for p in slide_points + dry_points
           if min(abs(p['delta'] - bound), abs(p['delta'] - dmax)) > 0.06]
    worst = max(abs(p['diff']) for p in far)
    section.table(['law', 'eps', 'delta', 'Table 2', 'simulated', 'closed form', 'difference'],
                  [[law_text(Friction(*p['law'])), number(p['epsilon']), number(p['delta']),
                    p['regime'], number(p['simulated'], 7), number(p['closed_form'], 7),
                    diff(p['diff'])] for p in far
                   if round(p['delta'], 2) in (0.1, 0.3, 0.5, 0.7, 0.9)],
                  'Away from the bounds (closed form: (4.22)/(4.7) inside, the saturated or '
                  'jumped value outside):')
    section.data['outside_table2'] = {'sliding': slide_points, 'dry': dry_points,
                                      'bound': bound, 'delta_max': dmax,
                                      'saturated': saturated, 'jump': jump, 'worst_far': worst}
    section.add_summary('square waves past the Table 2 bounds', 'Table 2, (4.4)-(4.5)',
                        len(slide_points + dry_points), worst,
                        'modes mix; saturation and jump (not in the paper)')


def _minor(section, grids, progress, plt):
    rows, data = [], []
    # alpha = 1 and beta = inf: (3.15), (3.17) reach |delta|
    for friction, what in ((Friction(1.0, 0.0), 'alpha = 1 (tau_+ = 0): (3.15) = |delta|'),
                           (Friction(0.0, 0.0, 1.0, 0.0), 'beta = inf (mu_+ = 0): (3.17) = '
                            '|delta|')):
        value = float(sim.displacements([sim.Job(Breathing(L, 0.3, 2.0, 1), friction)])[0])
        closed = (th.eq_3_15(0.3, friction.alpha) if friction.is_dry
                  else th.eq_3_17(0.3, friction.beta))
        rows.append(['"alpha in (0, 1)", "beta in (0, +inf)": closed at the top', what,
                     law_text(friction), number(value, 12), number(closed, 12)])
        data.append({'claim': what, 'law': law_list(friction), 'simulated': value,
                     'closed_form': closed})
    # a Newtonian law with mu_- mu_+ = 0: Delta = 0, a double root (still the right one)
    friction, ldot = Friction(0.0, 0.0, 3.0, 0.0), -0.5
    tau_1, mu_1, tau_2, mu_2 = th.eq_3_5(ldot, friction)
    u = float(sim.velocities([([1.0], [ldot], friction)])[0])
    root = float(th.eq_3_10(ldot, tau_1, tau_2, mu_1, mu_2))
    rows.append(['after (3.9): "two distinct real solutions"',
                 f'Delta = {number(th.eq_3_9(ldot, tau_1, tau_2, mu_1, mu_2))}: a double root',
                 law_text(friction), number(u, 12), number(root, 12)])
    data.append({'claim': 'Delta can vanish', 'law': law_list(friction), 'ldot': ldot,
                 'simulated': u, 'closed_form': root})
    # (3.11): C in [-1, 0], closed: no motion on elongation when one side is frictionless
    friction, ldot = Friction(1.0, 0.0, 1.0, 0.0), 0.5
    u = float(sim.velocities([([1.0], [ldot], friction)])[0])
    rows.append(['(3.11): "C in (-1, 0)", "ldot > 0 => x1dot < 0"',
                 'C = 0: x1dot = 0 on elongation', law_text(friction), number(u, 12),
                 number(th.table1_velocity(ldot, friction), 12)])
    data.append({'claim': 'C can be 0', 'law': law_list(friction), 'ldot': ldot,
                 'simulated': u, 'closed_form': th.table1_velocity(ldot, friction)})
    # Table 1 left column: tau_- >= tau_+ is not needed
    friction, ldot = Friction(0.3, 1.0, 0.5, 0.5), -0.7
    u = float(sim.velocities([([1.0], [ldot], friction)])[0])
    rows.append(['Table 1 left column: "tau_- >= tau_+"', 'holds for tau_- < tau_+ too',
                 law_text(friction), number(u, 12),
                 number(th.table1_printed(ldot, friction), 12)])
    data.append({'claim': 'left column for any tau', 'law': law_list(friction), 'ldot': ldot,
                 'simulated': u, 'closed_form': th.table1_printed(ldot, friction)})
    section.text('### Minor\n\nEach claim with the simulated value beside the closed form '
                 '(breathers: delta = 0.3; velocities at ldot = -0.5, 0.5, -0.7):')
    section.table(['printed', 'right', 'law', 'simulated', 'closed form'], rows)
    section.text(
        'Also (docs/paper-notes.md 2.4, 2.6): stick-slip on N segments is exact only where '
        'the N-segment ansatz balances, a few L/N below delta_max (see Fig. 6 and the '
        'convergence item); a dry wave at delta = delta_max exactly does not move uniquely '
        '(the core takes the least motion, consistent with (4.7) and the "<=" of (4.9)).')
    worst = max(abs(d['simulated'] - d['closed_form']) for d in data)
    section.data['minor'] = {'points': data, 'worst': worst}
    section.add_summary('minor: closed ranges, double root, C = 0, tau order', '(3.9)-(3.17)',
                        len(data), worst, 'wording; formulas hold')
