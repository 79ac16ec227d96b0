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
The live loop's decision: design for the law identified so far, and say whether to switch.

The designer node (nodes/designer.py) only wires this: it hands the last
/crawler/identified law and the running gait to `consider`, and sends the design's gait.*
to the gait generator when the answer says to. No ROS here.

A switch is proposed when the law is narrow enough (every free coefficient's 95 % interval
at most `max_width` wide, relative to max(|value|, 1)) and the design's predicted gain over
the running stroke passes `min_gain`: (new - running) / |running|, both the same measure
of the objective on the same laws (the nominal identified law, or with `robust` the low
QUANTILE over laws drawn within its intervals, as the design itself is scored).
"""

from dataclasses import dataclass
import math
from typing import Optional

from crawler_ros.core import params as schema
from crawler_ros.core.contract import IdentifiedLaw
from crawler_ros.core.friction import Friction
from crawler_ros.core.identify import MODELS, NAMES
from crawler_ros.core.strokes import Stroke
from crawler_ros.design import designer
from crawler_ros.design.evaluate import evaluate_metrics
from crawler_ros.design.families import Body, Limits
import numpy as np

# A coefficient's interval open above is drawn up to this many times its value.
UNBOUNDED = 10.0


@dataclass(frozen=True)
class Proposal:
    """
    What `consider` concludes.

    Attributes:
        switch: send `gait` to the gait generator.
        reason: one line saying why (or why not).
        gain: the predicted relative gain over the running stroke; None if not designed.
        running: the running stroke's objective, as the design's is measured.
        value: the design's objective; None if not designed.
        gait: the design's gait.* parameters ({} if not designed).
        design: the Design (None if not designed).
    """

    switch: bool
    reason: str
    gain: Optional[float] = None
    running: Optional[float] = None
    value: Optional[float] = None
    gait: dict = None
    design: object = None


def law_set(identified: IdentifiedLaw, where: str = 'the identified law') -> designer.LawSet:
    """
    Return the LawSet of an identified law: its values, and the intervals of its free ones.

    Args:
        identified: a fitted law (core.contract.IdentifiedLaw).
        where: what to name in an error.

    Raises:
        ParamError: no fit, or coefficients that are not a law.
    """
    if identified.model not in MODELS or not identified.fitted:
        raise schema.ParamError(f'{where}: no fitted law (model {identified.model!r}'
                                f'{": " + identified.reason if identified.reason else ""})')
    values, intervals = {}, {}
    for name in ('tau_minus', 'tau_plus', 'mu_minus', 'mu_plus'):
        coefficient = identified.law.get(name)
        if coefficient is None:
            values[name] = 0.0
            continue
        value, low, high = coefficient.value, coefficient.low, coefficient.high
        if not (math.isfinite(value) and 0.0 <= low <= value <= high):
            raise schema.ParamError(f'{where}: law.{name} needs 0 <= low <= value <= high, '
                                    f'got {low!r}, {value!r}, {high!r}')
        values[name] = value
        if name in NAMES[identified.model]:
            intervals[name] = (low, min(high, UNBOUNDED * max(value, low)))
    try:
        nominal = Friction(**values)
    except ValueError as error:
        raise schema.ParamError(f'{where}: {error}') from None
    return designer.LawSet(nominal, intervals, identified.model, 'identified')


def widest(identified: IdentifiedLaw) -> tuple:
    """Return (name, relative width) of the widest free coefficient's interval."""
    widths = {name: (c.high - c.low) / max(abs(c.value), 1.0)
              for name, c in identified.law.items() if name in NAMES[identified.model]}
    name = max(widths, key=widths.get)
    return name, widths[name]


def unready(identified: IdentifiedLaw, max_width: float) -> str:
    """Return why the law cannot be designed for yet ('' if it can)."""
    if not identified.fitted:
        return f'no law yet: {identified.reason or "not identified"}'
    name, width = widest(identified)
    if width > max_width:
        return (f'the law is not narrow enough: {name} interval {width:.3g} wide, '
                f'designer.max_width {max_width:g}')
    return ''


def due(cycles: int, designed_for: int) -> bool:
    """
    Tell whether a law fitted on `cycles` cycles is worth a new design.

    The first narrow law is; after that, one fitted on at least twice the cycles of the
    last design (its intervals about 1/sqrt(2) as wide): a design takes seconds of CPU, so
    the designs thin out as the law settles instead of following every cycle.
    """
    return designed_for <= 0 or cycles >= 2 * designed_for


def objective_of(stroke: Stroke, law: designer.LawSet, rate: float, objective: str,
                 robust: bool, seed: int = 0) -> float:
    """Return a stroke's objective as a design is scored: nominal, or the low quantile."""
    laws = (law.draws(designer.ROBUST_LAWS, seed) if robust and law.intervals
            else np.array([law.nominal.law]))
    values = evaluate_metrics([stroke], laws, rate).objective(objective)[0]
    return float(values[0] if len(values) == 1 else np.quantile(values, designer.QUANTILE))


def consider(identified: IdentifiedLaw, running: dict, body: Body, limits: Limits,
             objective: str = 'speed', min_gain: float = 0.05, max_width: float = 0.2,
             robust: bool = True, family: Optional[str] = None, restarts: int = 1,
             seed: int = 0) -> Proposal:
    """
    Design for the identified law and say whether to switch from the running stroke.

    Args:
        identified: the last /crawler/identified law.
        running: the running stroke's parameters (the gait description's params).
        body: N, L and gait.rate.
        limits: the hardware's (commands.*).
        objective: what the design maximises.
        min_gain: the relative gain a switch needs (> 0).
        max_width: the widest relative interval a law may have to be designed for.
        robust: design for the low quantile over the law's intervals.
        family: one family (designer.FAMILIES), None for all.
        restarts: of each family's search.
        seed: of the search and of the laws drawn.

    Returns:
        The proposal (`switch` False with the reason when the law is not ready, or the
        gain too small).
    """
    why = unready(identified, max_width)
    if why:
        return Proposal(False, why)
    law = law_set(identified)
    robust = robust and bool(law.intervals)
    now = objective_of(schema.build_stroke(dict(schema.DEFAULTS, **running)), law,
                       body.setpoint_rate, objective, robust, seed)
    found = designer.design(body, law, limits, objective, family, robust, seed,
                            restarts=restarts, baseline=False)
    gain = (found.value - now) / abs(now) if now != 0.0 else math.inf
    words = (f'{objective} {found.value:.6g} ({found.family}) against {now:.6g} running: '
             f'gain {gain:+.1%}')
    if not gain >= min_gain:
        return Proposal(False, f'{words}, below designer.min_gain {min_gain:g}', gain, now,
                        found.value, dict(found.gait), found)
    return Proposal(True, words, gain, now, found.value, dict(found.gait), found)
