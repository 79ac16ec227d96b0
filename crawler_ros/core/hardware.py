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
What a robot can run and measure (no ROS): its actuators' limits, its sensor's bound.

The gait generator refuses a stroke past `commands.min_length`, `commands.max_length` or
`commands.max_rate` (check_limits, nothing clipped), and, when `commands.max_force` is set,
one whose peak internal force on the law it is configured with passes it (check_force);
the experiment design (core.experiment) searches only strokes it would accept, with periods
the odometry can judge (min_period).
"""

import math
from typing import Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

from . import params as schema
from .friction import Friction
from .metrics import evaluate, peak_force
from .schedule import NS, Schedule
from .strokes import Stroke

# checked on every stroke's setpoints (check_limits), and what crawler identify keeps to
LIMITS = ('commands.min_length', 'commands.max_length', 'commands.max_rate')
# checked against a law in absolute units (check_force): odometry cannot identify the law's
# scale (section 3.1), so the force of an identified, normalised law means nothing alone
FORCE_LIMIT = 'commands.max_force'
# a limit at this value or above is no limit (the parameters' defaults are 1e9)
NO_LIMIT = 1.0e9
# A cycle the odometry can judge: at least this many samples at the rate seen ...
SAMPLES_PER_CYCLE = 20
# ... and a quarter period (the estimator's rule for the samples bracketing a boundary,
# core.estimation.MAX_GAP) at least this many times the longest gap seen between samples.
GAP_MARGIN = 2.0


def limits_of(params: dict) -> dict:
    """Return the hardware limits in `params` (defaults where absent), by name."""
    return {k: float(params.get(k, schema.DEFAULTS[k])) for k in LIMITS}


def check_limits(schedule: Schedule, params: dict, what: str = 'the stroke') -> None:
    """Raise ParamError naming the first limit the stroke's setpoints would exceed."""
    stamps = [schedule.stamp_ns(j) for j in range(schedule.samples + 1)]
    # the setpoints move linearly between their stamps, the last to the next cycle's first
    check_path(stamps, np.vstack([schedule.lengths, schedule.lengths[:1]]), params, what,
               schedule.rates)


def check_path(stamps_ns: Sequence[int], lengths: npt.ArrayLike, params: dict,
               what: str = 'the stroke', rates: Optional[npt.ArrayLike] = None) -> None:
    """
    Raise ParamError naming the first limit a sequence of setpoints would exceed.

    Args:
        stamps_ns: the setpoints' stamps (K,) [ns], increasing.
        lengths: their lengths (K, N) [m]; each moves linearly to the next.
        params: the limits (commands.min_length, max_length, max_rate).
        what: what is checked, for the message ('the stroke', 'the transition').
        rates: the rates the setpoints carry (K - 1, N) [m/s], checked too if given.
    """
    lengths = np.asarray(lengths, dtype=float)
    low, high = float(lengths.min()), float(lengths.max())
    if low < params['commands.min_length']:
        raise schema.ParamError(f'{what} reaches a segment length of {low!r} m, below '
                                f'commands.min_length = {params["commands.min_length"]!r} m')
    if high > params['commands.max_length']:
        raise schema.ParamError(f'{what} reaches a segment length of {high!r} m, above '
                                f'commands.max_length = {params["commands.max_length"]!r} m')
    fastest = path_rate(stamps_ns, lengths, rates)
    if fastest > params['commands.max_rate']:
        raise schema.ParamError(f'{what} moves a segment at {fastest!r} m/s, above '
                                f'commands.max_rate = {params["commands.max_rate"]!r} m/s')


def check_force(stroke: Stroke, friction: Friction, params: dict, rate: float,
                what: str = 'the stroke') -> None:
    """
    Raise ParamError if the stroke's peak internal force passes commands.max_force.

    Nothing is checked while the limit is unset (NO_LIMIT). The force is core.metrics'
    peak |N(s, t)| of the schedule at `rate` on `friction`: a law in absolute units (N/m,
    N s/m^2), the params file's friction.* (docs/design.md, "Peak force").
    """
    limit = params[FORCE_LIMIT]
    if limit >= NO_LIMIT:
        return
    _refuse_force(float(evaluate([stroke], friction, rate).peak_force[0]), friction, limit,
                  what)


def check_path_force(lengths: npt.ArrayLike, rates: npt.ArrayLike, friction: Friction,
                     params: dict, what: str = 'the transition') -> None:
    """
    Raise ParamError if a path's internal force passes commands.max_force (if set).

    Args:
        lengths: the path's shapes (K, N) [m], each moving at the rates of its row.
        rates: the length rates (K, N) [m/s].
        friction: the law in absolute units (the params file's friction.*).
        params: commands.max_force.
        what: what is checked, for the message.
    """
    limit = params[FORCE_LIMIT]
    if limit >= NO_LIMIT:
        return
    _refuse_force(peak_force(lengths, rates, friction), friction, limit, what)


def _refuse_force(peak: float, friction, limit: float, what: str):
    if not peak <= limit:
        raise schema.ParamError(f'{what} carries an internal force of {peak!r} N on '
                                f'friction.* (tau_minus {friction.tau_minus!r}, tau_plus '
                                f'{friction.tau_plus!r}, mu_minus {friction.mu_minus!r}, '
                                f'mu_plus {friction.mu_plus!r}), above {FORCE_LIMIT} = '
                                f'{limit!r} N')


def check_stroke(params: dict) -> Tuple[Stroke, Schedule]:
    """
    Build the stroke of `params` and check it as the gait generator sends it.

    Args:
        params: resolved parameters: gait.*, body.*, commands.* and friction.* (the law
            commands.max_force is checked against).

    Returns:
        (stroke, schedule at gait.rate).

    Raises:
        ParamError: one line naming the first limit passed (nothing is clipped).
    """
    stroke = schema.build_stroke(params)
    schedule = Schedule.of(stroke, params['gait.rate'])
    check_limits(schedule, params)
    check_force(stroke, schema.build_friction(params), params, params['gait.rate'])
    return stroke, schedule


def peak_rate(schedule: Schedule) -> float:
    """Return the fastest segment length rate [m/s] of a schedule: its rates and secants."""
    stamps = [schedule.stamp_ns(j) for j in range(schedule.samples + 1)]
    return path_rate(stamps, np.vstack([schedule.lengths, schedule.lengths[:1]]),
                     schedule.rates)


def path_rate(stamps_ns: Sequence[int], lengths: npt.ArrayLike,
              rates: Optional[npt.ArrayLike] = None) -> float:
    """Return the fastest rate [m/s] of setpoints moving linearly between their stamps."""
    lengths = np.asarray(lengths, dtype=float)
    # the setpoints move linearly between their stamps: the secant rates are commanded
    secant = np.abs(np.diff(lengths, axis=0)) / (np.diff(np.asarray(stamps_ns)) / NS)[:, None]
    fastest = float(secant.max()) if len(secant) else 0.0
    if rates is not None:
        fastest = max(fastest, float(np.abs(rates).max()))
    return fastest


def min_period(rate: float, largest_gap: float) -> float:
    """
    Return the shortest period [s] whose cycles the odometry seen can judge.

    Args:
        rate: the odometry's sample rate seen [Hz].
        largest_gap: the longest interval seen between two samples [s] (drops included).

    Returns:
        max(SAMPLES_PER_CYCLE / rate, 4 GAP_MARGIN largest_gap): a boundary is judged only
        if its bracketing samples are at most T/4 apart (docs/real-robot.md).
    """
    if not (rate > 0.0 and math.isfinite(rate)):
        return 0.0
    return max(SAMPLES_PER_CYCLE / rate, 4.0 * GAP_MARGIN * max(largest_gap, 0.0))
