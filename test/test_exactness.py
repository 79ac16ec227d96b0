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

"""The exact core: force balance on random inputs, resampling invariance, determinism."""

from crawler_ros.core.balance import force_bounds, solve_velocity
from crawler_ros.core.friction import Friction
from crawler_ros.core.integrate import integrate_interval
from crawler_ros.core.schedule import run_cycles, Schedule
from crawler_ros.core.strokes import Breathing, SquareWave
import numpy as np
import pytest


def random_law(rng):
    while True:
        values = rng.uniform(0.0, 2.0, 4) * (rng.uniform(size=4) < 0.7)
        if values.any():
            return Friction(*values)


def random_body(rng, segments):
    lengths = rng.uniform(0.1, 1.0, segments)
    rates = rng.normal(size=segments) * (rng.uniform(size=segments) < 0.7)  # rigid too
    return lengths, rates


@pytest.mark.parametrize('seed', range(5))
def test_solver_satisfies_the_force_balance(seed):
    rng = np.random.default_rng(seed)
    for _ in range(300):
        law = random_law(rng)
        lengths, rates = random_body(rng, int(rng.integers(1, 200)))
        u = solve_velocity(lengths, rates, law)
        low, high = force_bounds(lengths, rates, law, u)  # F(u+), F(u-), independently
        # the terms of F are at most scale: 0 in F to 1e-12 of it (docs/interfaces.md)
        scale = lengths.sum() * (law.tau_minus + law.tau_plus + (
            law.mu_minus + law.mu_plus) * (abs(u) + np.abs(rates).sum()))
        assert np.isfinite(u)
        assert low <= 1e-12 * scale and high >= -1e-12 * scale, (law, u, low, high)


def test_breather_velocities_of_the_paper():
    # (3.14) with alpha = 3/4 and (3.16) with beta = 2: closed forms, to rounding
    dry, newtonian = Friction(3.0, 1.0), Friction(0.0, 0.0, 4.0, 1.0)
    assert solve_velocity([1.0], [1.0], dry) == pytest.approx(-0.25, abs=1e-15)
    assert solve_velocity([1.0], [-1.0], dry) == pytest.approx(0.75, abs=1e-15)
    assert solve_velocity([1.0], [1.0], newtonian) == pytest.approx(-1.0 / 3.0, abs=1e-15)
    assert solve_velocity([1.0], [-1.0], newtonian) == pytest.approx(2.0 / 3.0, abs=1e-15)
    assert solve_velocity([0.3, 0.7], [0.0, 0.0], dry) == 0.0  # rigid at rest: it sticks


def test_a_free_side_gives_the_least_motion():
    # no resistance towards +x: the body slides there until every point moves forward
    law = Friction(0.0, 0.0, 1.0, 0.0)
    assert solve_velocity([1.0], [1.0], law) == 0.0
    assert solve_velocity([1.0], [-1.0], law) == 1.0


@pytest.mark.parametrize('seed', range(4))
def test_resampling_a_linear_history_finer_changes_nothing(seed):
    rng = np.random.default_rng(100 + seed)
    for _ in range(60):
        law = random_law(rng)
        segments = int(rng.integers(1, 30))
        start = rng.uniform(0.1, 1.0, segments)
        moving = rng.uniform(size=segments) < 0.7
        end = start * np.exp(rng.normal(size=segments) * 0.3 * moving)
        duration = rng.uniform(0.01, 1.0)
        whole = integrate_interval(start, end, duration, law)
        parts = int(rng.integers(2, 7))
        points = [start + (end - start) * w for w in np.linspace(0.0, 1.0, parts + 1)]
        points[-1] = end
        split = sum(integrate_interval(points[i], points[i + 1], duration / parts, law)
                    for i in range(parts))
        # exact to 1e-12 relative either way (docs/interfaces.md), so they agree to it; a
        # nil step (all rigid) is compared against a thousandth of the lengths' change
        scale = max(abs(whole), 1e-3 * np.abs(end - start).sum(), 1e-300)
        assert abs(whole - split) <= 1e-12 * scale, (law, whole, split)


def test_rounding_noise_on_a_rigid_segment_is_no_rate():
    # a square wave's rigid neighbours of a kink differ by ~1e-16 m between samples; that
    # noise made the event split miss the cut where the stick moves (1.7e-5 per cycle)
    law = Friction(1.0, 0.5)
    start = np.concatenate([np.full(78, 0.01), [0.019], np.full(21, 0.019)])
    end = start.copy()
    end[78] = 0.01
    clean = integrate_interval(start, end, 0.01, law)
    noisy_end = end.copy()
    noisy_end[77] -= 1.0e-16
    noisy_end[79] -= 1.0e-16
    assert abs(clean - 0.9 * 0.01) > 1e-6    # the stick moves inside the interval
    # noise below 8 ulp of the body is no rate (kernel.NOISE): the same interval, to 1e-12
    noisy = integrate_interval(start, noisy_end, 0.01, law)
    assert noisy == pytest.approx(clean, rel=1e-12, abs=0.0)
    stroke = SquareWave(1.0, 0.9, 0.35, 1.0, 100)
    # a dry law is rate independent: the sampling does not matter but for rounding
    cycles = [run_cycles(Schedule.of(stroke, rate), law, 1)[-1] for rate in (10.0, 997.0)]
    assert cycles[0] == pytest.approx(cycles[1], rel=1e-12, abs=0.0)


def test_every_cycle_is_the_same_number():
    # the schedule sends the same table each cycle: cycles agree to the last bit
    law = Friction(1.0, 0.5, 2.0, 0.7)
    for stroke in (Breathing(1.0, 0.1, 1.0, 3), SquareWave(1.0, 0.2, 0.1, 1.0, 20)):
        x = run_cycles(Schedule.of(stroke, 50.0), law, 3)
        steps = Schedule.of(stroke, 50.0).samples
        cycles = np.diff(x[::steps])
        assert np.all(np.isfinite(x))
        # the same steps summed on a larger x1: rounding of the running sum only
        assert cycles[0] == pytest.approx(cycles[1], rel=1e-13, abs=0.0)
