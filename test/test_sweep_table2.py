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
`crawler sweep sweeps/table2.yaml` against the paper's Table 2 and its closed forms.

`make test` runs the spec on a coarse grid (20 x 19 waves x 6 laws, in this process);
`make table2` (CRAWLER_TABLE2=full) runs the file as it is (100 x 99 x 6, a LocalCluster).
The oracles are the paper's, computed here (core.theory's closed forms, not the kernel nor
the classifier): Table 2's regions; stick-slip (4.6), exact on N segments below the bound
delta_N derived below, with (4.7) = -eps delta; sliding (4.22) within the first-order bound
of docs/paper-notes.md; and the blank's motion of paper-notes 2.5 (not in the paper).
"""

import os
from pathlib import Path

from crawler_ros.cli import main
from crawler_ros.core import theory as th
from crawler_ros.core.friction import Friction
import numpy as np
import pytest
import xarray as xr
import yaml

SPEC = Path(__file__).resolve().parents[1] / 'sweeps' / 'table2.yaml'
FULL = os.environ.get('CRAWLER_TABLE2') == 'full'
COARSE = {'gait.wave_width': {'linspace': [0.05, 0.95, 19]},
          'gait.wave_epsilon': {'linspace': [-0.95, 0.95, 20]}}
CODES = {'none': 0, 'stick-slip': 1, 'sliding': 2}     # the stored codes
L, C = 1.0, 1.0         # the spec's body.length, gait.wave_speed [m, m/s]
EXACT = 1e-12           # (4.7) on N segments, relative to delta
SLIDING = 5.0           # (4.22): |error| <= SLIDING |eps| L / N (paper-notes 4)
EDGE = 2.0              # segments: sliding and the blank are checked this far from any edge
BLANK_EDGE = 4.0        # segments: the blank's shares are checked this far past its boundary
BLANK_SHARE = 4.0       # the blank's shares: |error| <= BLANK_SHARE (L / N) / (L + delta)
BLANK_MOVE = 2.0        # its displacement: |error| <= BLANK_MOVE |eps| L / N


@pytest.fixture(scope='module')
def table2(tmp_path_factory):
    document = yaml.safe_load(SPEC.read_text())
    if not FULL:
        document['axes'].update(COARSE)
    path = tmp_path_factory.mktemp('table2') / 'table2.yaml'
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    out = path.with_suffix('.zarr')
    workers = [] if FULL else ['--workers', '0']
    assert main(['sweep', str(path), '--out', str(out), *workers]) == 0
    return document, xr.open_zarr(str(out)).load()


def waves(dataset):
    """Yield (Friction, eps, delta, the point's stored values) over the whole map."""
    laws = np.stack([dataset[f'friction.{k}'].values
                     for k in ('tau_minus', 'tau_plus', 'mu_minus', 'mu_plus')], axis=1)
    names = ('displacement', 'regime', 'simulated_regime', 'rest_undeformed', 'rest_deformed')
    values = {n: dataset[n].transpose('gait.wave_width', 'gait.wave_epsilon', 'law').values
              for n in names}
    for i, delta in enumerate(dataset['gait.wave_width'].values.tolist()):
        for j, eps in enumerate(dataset['gait.wave_epsilon'].values.tolist()):
            for k, law in enumerate(laws.tolist()):
                yield Friction(*law), eps, delta, {n: v[i, j, k] for n, v in values.items()}


def sides(friction: Friction, eps: float):
    """
    Return (tau_s, F_m): the yield of the part at rest, the friction on the moving one.

    In stick-slip (4.6) the deformed part moves at -eps c: backwards on tau_- + mu_- eps c
    for extension waves, forwards on tau_+ - mu_+ eps c for contraction waves, against the
    undeformed part's yield tau_+ (resp. tau_-) [N/m].
    """
    if eps > 0.0:
        return friction.tau_plus, friction.tau_minus + friction.mu_minus * eps * C
    return friction.tau_minus, friction.tau_plus - friction.mu_plus * eps * C


def delta_n(friction: Friction, eps: float, n: int) -> float:
    """
    Return the width [m] below which (4.6) balances on n affine segments (h = L / n).

    Continuum (4.9)/(4.10): F_m (1 + eps) delta <= tau_s (L - delta). On n segments a partly
    covered segment slips over its whole length (its velocity is affine, zero at one end
    only), so the moving part is the covered one plus less than 2h undeformed: F_m ((1 +
    eps) delta + 2h) <= tau_s (L - delta - 2h) suffices, at every instant of the cycle.
    """
    tau_s, f_m = sides(friction, eps)
    h = L / n
    return (tau_s * (L - 2.0 * h) - 2.0 * h * f_m) / (f_m * (1.0 + eps) + tau_s)


def edges(friction: Friction, eps: float) -> list:
    """Return Table 2's boundaries in delta [m] at eps: delta_max (4.9)/(4.10), sliding's."""
    tau_s, f_m = sides(friction, eps)
    found = [tau_s * L / (f_m * (1.0 + eps) + tau_s)] if tau_s > 0.0 else []
    bound = th.sliding_delta_max(L, eps, C, *friction.law)
    return found + ([bound] if bound is not None and np.isfinite(bound) else [])


def blank_motion(friction: Friction, eps: float, delta: float):
    """
    Return the blank's motion where paper-notes 2.5 has it, else None.

    Returns (rest_undeformed, rest_deformed, displacement [m]). Dry past delta_max: stick-slip
    while the deformed part is narrower than delta_max (entering, leaving), anchored while it
    is wider; tau_+ = 0 (tau_- = 0 for contraction) past the sliding bound b: sliding, the
    deformed part anchored while wider than b. The period is (L + delta) / c.
    """
    tau_s, _ = sides(friction, eps)
    dry = friction.mu_minus == friction.mu_plus == 0.0
    if dry and tau_s > 0.0:
        bound = edges(friction, eps)[0]
        moved = th.dry_wave_beyond_stick_slip(L, eps, C, friction.tau_minus, friction.tau_plus)
        return 2.0 * bound / (L + delta), 1.0 - 2.0 * bound / (L + delta), moved
    if tau_s == 0.0 and edges(friction, eps):
        bound = edges(friction, eps)[0]
        return 0.0, 1.0 - 2.0 * bound / (L + delta), th.sliding_beyond_bound(L, eps, C, friction)
    return None


def test_table2_regimes_and_their_motion(table2):
    document, dataset = table2
    n = document['set']['body.segments']
    h = L / n
    seen, counts, worst = set(), {'stick-slip': 0, 'sliding': 0, 'blank': 0}, 0.0
    for friction, eps, delta, got in waves(dataset):
        regime = th.table2_regime(eps, delta, L, C, friction)
        assert got['regime'] == CODES[regime]
        near = min([abs(delta - b) for b in edges(friction, eps)] + [delta]) / h
        if regime == 'stick-slip':
            if delta > delta_n(friction, eps, n):
                continue                      # within O(L/N) of delta_max: either
            assert got['simulated_regime'] == CODES['stick-slip'], (friction, eps, delta)
            assert (got['rest_undeformed'], got['rest_deformed']) == (1.0, 0.0)
            assert abs(got['displacement'] - th.eq_4_7(delta, eps)) <= EXACT * delta  # (4.7)
            worst = max(worst, abs(got['displacement'] - th.eq_4_7(delta, eps)) / delta)
        elif near <= EDGE:
            continue
        elif regime == 'sliding':
            assert got['simulated_regime'] == CODES['sliding'], (friction, eps, delta)
            assert (got['rest_undeformed'], got['rest_deformed']) == (0.0, 0.0)
            want = th.sliding_displacement(delta, L, eps, C, friction)          # (4.22)
            assert abs(got['displacement'] - want) <= SLIDING * abs(eps) * h, (eps, delta)
        else:
            assert got['simulated_regime'] == CODES['none'], (friction, eps, delta)
            motion = blank_motion(friction, eps, delta)
            if motion is None or near <= BLANK_EDGE:
                continue
            share = BLANK_SHARE * h / (L + delta)
            assert abs(got['rest_undeformed'] - motion[0]) <= share, (friction, eps, delta)
            assert abs(got['rest_deformed'] - motion[1]) <= share, (friction, eps, delta)
            assert abs(got['displacement'] - motion[2]) <= BLANK_MOVE * abs(eps) * h, (eps, delta)
            counts['blank'] += 1
        if regime != 'none':
            counts[regime] += 1
        seen.add((regime, eps > 0.0))
    # every cell of Table 2 (stick-slip, sliding; extension, contraction) and the blank
    assert seen == {(r, e) for r in CODES for e in (True, False)}
    assert min(counts.values()) >= (200 if not FULL else 2000), counts
    assert worst <= EXACT


def test_simulated_regime_is_table2s_but_in_the_bands(table2):
    """Everywhere but within O(L/N) of Table 2's boundaries, the simulation shows its regime."""
    document, dataset = table2
    n = document['set']['body.segments']
    h = L / n
    differ = total = 0
    for friction, eps, delta, got in waves(dataset):
        regime = th.table2_regime(eps, delta, L, C, friction)
        total += 1
        if got['simulated_regime'] == CODES[regime]:
            continue
        differ += 1
        near = min([abs(delta - b) for b in edges(friction, eps)] + [delta]) / h
        # the bands: delta_N < delta <= delta_max below delta_max, EDGE segments elsewhere
        band = delta > delta_n(friction, eps, n) if regime == 'stick-slip' else near <= EDGE
        assert band, (friction, eps, delta, regime, got['simulated_regime'])
    assert differ <= 0.1 * total, (differ, total)
