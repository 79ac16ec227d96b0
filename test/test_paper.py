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
`crawler paper --quick --json`: the installed executable, its figures and its numbers.

The report is run once (about half a minute); its paper.json is then checked against the
closed forms of crawler_ros.core.theory at a handful of points per item, special cases
included, and every figure it lists must be a PNG that README.md embeds.
"""

import json
import math
import os
import subprocess

from ament_index_python.packages import get_package_prefix
from crawler_ros.core import theory as th
from crawler_ros.core.friction import Friction
import pytest

CRAWLER = os.path.join(get_package_prefix('crawler_ros'), 'lib', 'crawler_ros', 'crawler')
PNG = b'\x89PNG\r\n\x1a\n'
L = 1.0
# docs/interfaces.md: exact to 1e-12 relative; docs/paper/README.md measures at most 5.2e-14
EXACT = 1e-12


@pytest.fixture(scope='module')
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp('paper')
    # a hang guard, not a claim: --quick takes 15 s of CPU, but 220 s on the wall at a load
    # of 14 on 2 cores (it ran out of 140 s there)
    result = subprocess.run([CRAWLER, 'paper', '--quick', '--json', '--out', str(out)],
                            cwd=out, capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr
    with open(out / 'paper.json', encoding='utf-8') as stream:
        document = json.load(stream)
    return out, document, result.stderr


def law(point) -> Friction:
    return Friction(*point['law'])


def close(got, want, scale, rel=EXACT):
    return abs(got - want) <= rel * max(abs(want), scale)


def test_progress_and_files(report):
    out, document, stderr = report
    assert document['quick'] is True
    items = ['table1', 'breathing', 'composite', 'fig6', 'fig7', 'table2', 'convergence',
             'errata']
    assert list(document['items']) == items
    for i in range(1, len(items) + 1):
        assert f'[{i}/{len(items)}]' in stderr
    assert 'elapsed' in stderr
    readme = (out / 'README.md').read_text(encoding='utf-8')
    assert len(document['figures']) >= 10
    for name in document['figures']:
        path = out / name
        assert path.read_bytes()[:8] == PNG, name
        assert path.stat().st_size < 400_000, name
        assert f']({name})' in readme, name
    assert sorted(p.name for p in out.glob('*.png')) == sorted(document['figures'])
    for heading in ('## Summary', '## Table 1', '## Fig. 6', '## Fig. 7', '## Table 2',
                    '## Errata'):
        assert heading in readme


def test_table1(report):
    points = report[1]['items']['table1']['points']
    chosen = [p for p in points if p['ldot'] == 0.0 or abs(p['ldot']) in (1e-4, 1e3)
              or p['law'] in ([1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 3.0, 0.0], [0.0, 0.0, 0.0, 3.0])]
    assert len(chosen) > 50
    for p in chosen:
        want = th.table1_velocity(p['ldot'], law(p))
        assert close(p['simulated'], want, abs(p['ldot'])), p
        assert p['closed_form'] == want
        if p['ldot'] == 0.0:
            assert p['simulated'] == 0.0
    assert report[1]['items']['table1']['worst_relative'] < 1e-12


def test_breathing(report):
    points = report[1]['items']['breathing']['points']
    for p in points:
        if p['kind'] == 'dry':
            want = th.eq_3_15(p['delta'], p['alpha'])
        else:
            beta = math.inf if p['beta'] is None else p['beta']
            want = th.eq_3_17(p['delta'], beta)
        assert close(p['simulated'], want, abs(p['delta'])), p
    # the special cases: no motion on odd laws, |delta| for alpha = 1 and beta = inf
    for p in points:
        if p.get('alpha') == 0.5 or p.get('beta') == 1.0:
            assert abs(p['simulated']) <= EXACT * abs(p['delta'])
        if p.get('alpha') == 1.0 or (p['kind'] == 'newtonian' and p['beta'] is None):
            assert close(p['simulated'], abs(p['delta']), 1.0)


def test_composite_stride(report):
    item = report[1]['items']['composite']
    for p in item['points'][::7] + item['limits']:
        delta, lam, h = p['delta'], p['lam'], p['h']
        if p['kind'] == 'dry':
            want = th.eq_3_26(delta, lam, h, p['alpha'])
            negative = th.eq_3_27(delta, lam, h, p['alpha'])[0]
        else:
            want = th.eq_3_29(delta, lam, h, p['beta'])
            negative = th.eq_3_30(delta, lam, h, p['beta'])[0]
        assert close(p['simulated'], want, delta + lam * h), p
        assert (p['simulated'] < 0.0) == negative, p
    # near the boundary: the closest strides still get the sign of (3.27)/(3.30)
    nearest = sorted(item['points'], key=lambda p: abs(p['margin']))[:10]
    for p in nearest:
        if abs(p['margin']) > 1e-12:           # on the boundary the sign is rounding's
            assert p['negative_simulated'] == p['negative_closed'], p
    assert item['mismatches'] == 0
    # the limits: negative only for alpha < 2/3 and beta < 2
    for p in item['limits']:
        edge = 2.0 / 3.0 if p['kind'] == 'dry' else 2.0
        value = p['alpha'] if p['kind'] == 'dry' else p['beta']
        assert (p['simulated'] < 0.0) == (value < edge)


def test_fig6(report):
    points = report[1]['items']['fig6']['points']
    assert {p['alpha'] for p in points} == {0.25, 0.5, 0.75}
    for p in points:
        friction, eps = law(p), p['epsilon']
        dmax = (th.eq_4_9(L, eps, 1.0, friction.tau_minus, friction.tau_plus, 0.0) if eps > 0
                else th.eq_4_10(L, eps, 1.0, friction.tau_minus, friction.tau_plus, 0.0))
        assert p['delta_max'] == pytest.approx(dmax, rel=EXACT, abs=0.0)   # the same formula
        assert 0.5 * dmax <= p['delta'] < dmax
        assert p['exact']
        assert close(p['simulated'], th.eq_4_7(p['delta'], eps), p['delta'])
        assert p['closed_form'] == pytest.approx(th.eq_4_11(L, eps, p['alpha']), rel=EXACT,
                                                 abs=0.0)
        # the gap to (4.11) is exactly eps (delta_max - delta), a few segments wide
        gap = eps * (dmax - p['delta'])
        assert abs(p['simulated'] - p['closed_form'] - gap) <= EXACT * L
        assert (p['simulated'] < 0.0) == (eps > 0.0)


def test_fig7(report):
    points = report[1]['items']['fig7']['points']
    assert {p['beta2'] for p in points} == {0.25, 0.5, 1.0, 2.0, 4.0}
    for p in points:
        eps, n2 = p['epsilon'], p['segments'][1]
        want = th.eq_4_24(p['delta'], L, eps, math.sqrt(p['beta2']))
        assert p['closed_form'] == pytest.approx(want, rel=EXACT, abs=1e-15)
        # first order in L/N (test_theory.assert_converges); Richardson removes its term
        coarse, fine = p['simulated_n']
        assert abs(fine - want) <= 5.0 * abs(eps) * L / n2, p
        assert abs(p['simulated'] - want) <= 0.25 * abs(fine - want) + 1e-6, p
    # footnote 2: zero at (1 + eps) b = 1, simulated too
    special = [p for p in points if p['special']]
    assert {(p['beta2'], p['epsilon']) for p in special} == {(0.25, -0.75), (0.5, -0.5),
                                                             (0.5, 1.0)}
    for p in special:
        assert abs(p['closed_form']) < 1e-14      # (4.22*) with tau = 0 is 0 identically
        assert abs(p['simulated']) <= 0.25 * abs(p['simulated_n'][1]) + 1e-6
    # the sign rule: negative iff beta^2 - 1 < eps < 1/beta^2 - 1
    for p in points:
        if not p['special'] and abs(p['closed_form']) > 1e-3:
            inside = p['beta2'] - 1.0 < p['epsilon'] < 1.0 / p['beta2'] - 1.0
            assert (p['simulated'] < 0.0) == inside, p


def test_table2(report):
    item = report[1]['items']['table2']
    points = item['points']
    far = [p for p in points if p['boundary_distance_segments'] is None
           or p['boundary_distance_segments'] > 3.0]
    assert len(far) > 0.8 * len(points)
    assert {p['simulated_regime'] for p in far} == {'stick-slip', 'sliding', 'none'}
    for p in far:
        friction, eps, delta = law(p), p['epsilon'], p['delta']
        regime = th.table2_regime(eps, delta, L, 1.0, friction)
        assert p['table2_regime'] == regime
        assert p['simulated_regime'] == regime, p
        if regime == 'stick-slip':
            assert close(p['simulated'], th.eq_4_7(delta, eps), delta), p
            assert p['rest_undeformed'] == pytest.approx(1.0, abs=1e-9)   # all the period
        elif regime == 'sliding':
            want = th.sliding_displacement(delta, L, eps, 1.0, friction)
            # the continuum value: first order in L/N (test_theory.assert_converges)
            assert abs(p['simulated'] - want) <= 5.0 * abs(eps) * L / p['segments'], p
            # sliding: no part at rest but for 1e-3 of the period (section4.SHARE)
            assert p['rest_undeformed'] + p['rest_deformed'] <= 1e-3
        else:
            assert p['closed_form'] is None
    assert item['agree'] >= 0.9 * item['total']


def test_convergence(report):
    item = report[1]['items']['convergence']
    for case in item['sliding']:
        friction, eps = law(case), case['epsilon']
        want = th.sliding_displacement(case['delta'], L, eps, 1.0, friction)
        assert case['closed_form'] == pytest.approx(want, rel=EXACT, abs=0.0)
        assert 0.8 < case['order'] < 1.3, case       # first order in L/N
        errors = [abs(s - want) for s in case['simulated']]
        # the same differences but for the closed form's rounding
        assert errors == pytest.approx(case['errors'], rel=0.0, abs=EXACT * case['delta'])
        assert case['richardson_errors'][-1] <= 0.1 * errors[-1]
    stick = item['stick_slip']
    for n, error in zip(stick['segments'], stick['errors']):
        if n >= 50:
            assert error <= EXACT * stick['delta']     # exact once the ansatz balances
        if n == 1:
            assert error > 1e-3                   # a breather, not (4.7)
    assert stick['closed_form'] == th.eq_4_7(stick['delta'], stick['epsilon'])
    breath = item['breathing']
    assert 1.8 < breath['order'] < 2.2                # second order in the sampling step
    assert max(abs(d) for d in breath['diff_over_samples']) <= EXACT * abs(breath['delta'])
    assert breath['closed_form'] == pytest.approx(
        th.breathing_displacement(breath['delta'], breath['period'], law(breath)), rel=EXACT,
        abs=0.0)


def test_errata(report):
    errata = report[1]['items']['errata']
    # (3.12): the printed bounds fail at ldot = 0.1, the corrected ones hold everywhere
    item = errata['eq_3_12']
    assert item['at_0_1']['delta'] == pytest.approx(267.0, rel=1e-12, abs=0.0)
    low, high = item['at_0_1']['printed']
    assert not low < 267.0 < high
    assert all(p['corrected_holds'] for p in item['points'])
    # (3.9)'s Delta from the simulated velocity: through (3.10) squared, so a relative error
    # of the velocity grows by the ratio of the terms (README: 4.4e-16 relative measured)
    assert all(p['delta_from_simulation'] == pytest.approx(p['delta_3_9'], rel=1e-10, abs=0.0)
               for p in item['points'])
    # after (3.17): the Newtonian breather tends to delta as mu_-/mu_+ grows
    points = errata['limit_3_17']['points']
    for p in points:
        beta = math.inf if p['beta'] is None else p['beta']
        assert close(p['simulated'], th.eq_3_17(p['delta'], beta), p['delta'])
    assert close(points[-1]['simulated'], points[-1]['delta'], 1.0)
    # contraction waves: the simulation follows the full swap, not the printed half swap
    for p in errata['swap']['points']:
        friction = law(p)
        full = th.sliding_displacement(p['delta'], L, p['epsilon'], 1.0, friction)
        half = th.eq_4_22(p['delta'], L, p['epsilon'], 1.0, -friction.tau_plus,
                          friction.mu_plus, friction.mu_plus)
        assert p['regime'] == 'sliding'
        # Richardson-extrapolated (first order removed): 20x nearer the full swap at least
        assert abs(p['simulated'] - full) <= 0.05 * abs(p['simulated'] - half), p
    # footnote 2: at (1 + eps) mu_- = mu_+ the simulation is (4.22*)
    special = errata['special_case']
    at_zero = special['simulated'][0]
    assert at_zero['offset'] == 0.0 and at_zero['printed'] is None
    star = th.eq_4_22_star(special['delta'], L, special['epsilon'], 1.0, 0.4, 2.0, 3.0)
    assert at_zero['stable'] == pytest.approx(star, rel=1e-13, abs=0.0)   # the series at k = 0
    for s in special['simulated']:
        # first order in L/N, and Richardson at least 10x closer (test_theory.assert_converges)
        fine = s['simulated_n'][1] - s['stable']
        assert abs(fine) <= 5.0 * special['epsilon'] * L / s['segments'][1], s
        assert abs(s['simulated'] - s['stable']) <= 0.1 * abs(fine) + 1e-6 * L, s
    near = special['simulated'][1]
    assert near['offset'] == 1e-9 and abs(near['printed'] - near['stable']) > 1.0
    # Table 1 printed: cancels near mu_- = mu_+, the stable form does not
    cancels = errata['table1_cancels']
    assert cancels['worst'] <= 1e-13       # the stable form against the balance: rounding
    tightest = cancels['near_equal_mu'][-1]
    assert abs(tightest['printed'] / tightest['simulated'] - 1.0) > 1e-6
    # a Bingham breather oriented by mu goes backwards when slow, forwards when fast
    for p in errata['orientation']['points']:
        want = th.breathing_displacement(p['delta'], p['period'], law(p))
        # the sampled stroke against the sin^2 one: second order in the step (README:
        # 1.7e-6 at worst)
        assert abs(p['simulated'] - want) <= 1e-4 * p['delta']
        if p['period'] >= 10.0:
            assert p['simulated'] < 0.0
        if p['period'] <= 0.1:
            assert p['simulated'] > 0.0
    # past the Table 2 bounds: saturation (sliding) and jump (dry)
    outside = errata['outside_table2']
    for p in outside['sliding'] + outside['dry']:
        friction, eps, delta = law(p), p['epsilon'], p['delta']
        edge = outside['bound'] if p in outside['sliding'] else outside['delta_max']
        if delta > edge + 0.1:
            assert p['regime'] == 'none'
            if p in outside['sliding']:
                want = th.sliding_beyond_bound(L, eps, 1.0, friction)
            else:
                want = th.dry_wave_beyond_stick_slip(L, eps, 1.0, friction.tau_minus,
                                                     friction.tau_plus)
            # away from the bounds, first order in L/N: |eps| L/N <= 5e-3 at N = 100
            assert abs(p['simulated'] - want) <= 1e-3, p
    for p in errata['minor']['points']:
        assert close(p['simulated'], p['closed_form'], 1.0)
