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
What a sweep can store per point: a registry, one entry per output.

Each output reads the evaluated points (evaluate.Points: displacement, period, the closed
forms and core.metrics' figures, each computed once, when an output first asks for it)
and gives one value per point. No NaN is stored: where the paper has no closed form, or
its assumptions fail (Table 2), `predicted` and `difference` hold 0.0 and the mask
`admissible` holds 0; it is stored whenever either is. The simulated regime is read off
square waves only: elsewhere `simulated_regime` holds -1, the shares at rest 0.0 and the
mask `classified` 0. A chunk never written reads as the fill value (NaN for the doubles,
the `fill` of the integers); the store's chunk record says which chunks are done.
"""

from dataclasses import dataclass
from typing import Callable, Iterable, Tuple

from crawler_ros.core import wave_regime
import numpy as np

REGIMES = wave_regime.REGIMES   # Table 2: none (the paper's blank), stick-slip, sliding


@dataclass(frozen=True)
class Output:
    """One stored variable: its type, fill value, units and how it is computed."""

    name: str
    dtype: str
    fill: object
    units: str
    description: str
    compute: Callable


def _predicted(points) -> np.ndarray:
    return np.array([p.displacement if _usable(p) else 0.0 for p in points.predictions])


def _usable(prediction) -> bool:
    return prediction.admissible and prediction.displacement is not None


def _admissible(points) -> np.ndarray:
    return np.array([_usable(p) for p in points.predictions], dtype=np.uint8)


def _difference(points) -> np.ndarray:
    mask = _admissible(points).astype(bool)
    return np.where(mask, points.displacement - _predicted(points), 0.0)


def _regime(points) -> np.ndarray:
    return np.array([REGIMES.index(p.regime) for p in points.predictions], dtype=np.int8)


_LIST = [
    Output('displacement', 'f8', np.nan, 'm', 'displacement of x1 over one cycle, '
           'simulated exactly (the batch kernel)', lambda p: p.displacement),
    Output('period', 'f8', np.nan, 's', 'the period T of the stroke', lambda p: p.period),
    Output('speed', 'f8', np.nan, 'm/s', 'mean speed of x1: displacement / period',
           lambda p: p.displacement / p.period),
    Output('sign', 'i1', -128, '1', 'sign of the displacement: -1, 0 or +1',
           lambda p: np.sign(p.displacement).astype(np.int8)),
    Output('predicted', 'f8', np.nan, 'm', "the paper's closed form for the displacement "
           '(theory.predict); 0.0 where admissible is 0', _predicted),
    Output('difference', 'f8', np.nan, 'm', 'displacement - predicted; 0.0 where '
           'admissible is 0', _difference),
    Output('admissible', 'u1', 255, '1', '1 where a closed form exists and its assumptions '
           'hold (Table 2 for square waves), else 0', _admissible),
    Output('regime', 'i1', -128, '1', "the paper's regime: 0 none (Table 2's blank), 1 "
           'stick-slip, 2 sliding (theory.predict)', _regime),
    # the simulated cycle's motion (core.wave_regime), square waves only
    Output('simulated_regime', 'i1', -128, '1', 'regime of the simulated square-wave cycle: '
           '0 none, 1 stick-slip, 2 sliding; -1 where classified is 0 (core.wave_regime)',
           lambda p: p.wave_regimes.regime),
    Output('rest_undeformed', 'f8', np.nan, '1', 'share of the period with the undeformed '
           'part at rest; 0.0 where classified is 0', lambda p: p.wave_regimes.rest_undeformed),
    Output('rest_deformed', 'f8', np.nan, '1', 'share of the period with the deformed part '
           'at rest; 0.0 where classified is 0', lambda p: p.wave_regimes.rest_deformed),
    Output('classified', 'u1', 255, '1', '1 where the stroke is a square wave (its simulated '
           'regime is classified), else 0', lambda p: p.square_wave.astype(np.uint8)),
    # core.metrics (the balance at Gauss nodes of every setpoint interval)
    Output('dissipation', 'f8', np.nan, 'J', 'energy the substrate takes in a cycle (= the '
           "actuators' work; core.metrics)", lambda p: p.metrics['dissipation']),
    Output('efficiency', 'f8', np.nan, 'm/J', 'displacement / dissipation, 0 where nothing '
           'moves (core.metrics)', lambda p: p.metrics['efficiency']),
    Output('travel', 'f8', np.nan, 'm', 'actuator travel: the sum over segments of int '
           '|dl_i/dt| dt (core.metrics)', lambda p: p.metrics['travel']),
    Output('stick_fraction', 'f8', np.nan, '1', "time average of the body's fraction at rest "
           '(core.metrics)', lambda p: p.metrics['stick_fraction']),
    Output('peak_force', 'f8', np.nan, 'N', 'largest internal force |N(s, t)| over the body '
           'and the cycle (core.metrics)', lambda p: p.metrics['peak_force']),
]
OUTPUTS = {o.name: o for o in _LIST}
# the mask stored with each output that holds a fill value where the mask is 0
MASKS = {'predicted': 'admissible', 'difference': 'admissible',
         'simulated_regime': 'classified', 'rest_undeformed': 'classified',
         'rest_deformed': 'classified'}
WAVE_REGIME = ('simulated_regime', 'rest_undeformed', 'rest_deformed')


def stored(names: Iterable[str]) -> Tuple[str, ...]:
    """Return the outputs stored for the names a spec asks for (their masks added)."""
    names = list(names)
    for name in list(names):
        if name in MASKS and MASKS[name] not in names:
            names.append(MASKS[name])
    return tuple(names)


def classifies(names: Iterable[str]) -> bool:
    """Return whether any of the outputs named needs the square waves' simulated regime."""
    return any(name in WAVE_REGIME for name in names)
