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
The batch API and the fast paths equal the general integrator to 1e-12 relative.

batch.step against integrate_interval row by row (rigid segments, free-side laws, dry and
Newtonian laws, rows with and without a change of state inside the interval); the
constant-velocity shortcuts against the event-split integral; one segment against the
general balance of the same body in two halves; every balance against the stable
`force_bounds`; an interval against its two halves; whole cycles against the schedule.
"""

from crawler_ros.core import batch, jit, kernel
from crawler_ros.core.balance import force_bounds, single_velocity, solve_velocity
from crawler_ros.core.friction import Friction
from crawler_ros.core.integrate import general_interval, integrate_interval
from crawler_ros.core.schedule import batch_cycle_displacements, run_cycles, Schedule
from crawler_ros.core.strokes import (Breathing, composite_stride, ConstantLength,
                                      PeristalticWave, SquareWave)
import numpy as np
import pytest

EXACT = 1e-12
# dry, Newtonian, Bingham; each side free in turn
LAWS = np.array([[3.0, 1.0, 0.0, 0.0], [0.0, 0.0, 4.0, 1.0], [1.0, 0.5, 2.0, 0.7],
                 [1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 2.0], [0.5, 0.0, 1.0, 2.0],
                 [0.0, 0.8, 2.0, 1.0], [0.3, 0.3, 1.0, 1.0]])


def random_laws(rng, rows: int) -> np.ndarray:
    laws = rng.uniform(0.0, 2.0, (rows, 4)) * (rng.uniform(size=(rows, 4)) < 0.7)
    laws[~laws.any(axis=1)] = [1.0, 0.5, 0.0, 0.0]
    laws[:len(LAWS)] = LAWS
    return laws


def random_intervals(rng, rows: int, segments: int):
    """Return starts, ends and durations of every kind: large, small, proportional, rigid."""
    start = rng.uniform(0.1, 1.0, (rows, segments))
    kind = rng.integers(4, size=rows)
    moving = rng.uniform(size=(rows, segments)) < 0.7
    end = start * np.exp(0.3 * rng.normal(size=(rows, segments)) * moving)
    small = kind == 1
    end[small] = start[small] * np.exp(1e-3 * rng.normal(size=(small.sum(), segments)))
    scaled = kind == 2
    end[scaled] = start[scaled] * rng.uniform(0.5, 1.5, (scaled.sum(), 1))
    still = kind == 3
    end[still] = start[still]
    end[still, 0] *= 1.1
    return start, end, rng.uniform(0.001, 1.0, rows)


def assert_rows_close(got, want, start, end):
    scale = np.maximum(np.abs(want), 1e-3 * np.abs(end - start).sum(axis=1)) + 1e-300
    error = np.abs(got - want) / scale
    worst = int(np.argmax(error))
    assert error[worst] <= EXACT, (worst, got[worst], want[worst])


@pytest.mark.parametrize('segments', [1, 2, 3, 5, 10, 30])
def test_step_equals_integrate_interval(segments):
    rng = np.random.default_rng(segments)
    rows = 160
    laws = random_laws(rng, rows)
    start, end, durations = random_intervals(rng, rows, segments)
    got = batch.step(start, end, durations, laws)
    want = np.array([integrate_interval(start[i], end[i], durations[i], Friction(*laws[i]))
                     for i in range(rows)])
    assert_rows_close(got, want, start, end)


def test_step_with_many_state_changes():
    # large changes: most rows cross breakpoints, the vectorised multi-part path
    rng = np.random.default_rng(7)
    rows, segments = 300, 6
    laws = random_laws(rng, rows)
    start = rng.uniform(0.1, 1.0, (rows, segments))
    end = start * np.exp(rng.normal(size=(rows, segments)))
    durations = rng.uniform(0.1, 2.0, rows)
    got = batch.step(start, end, durations, laws)
    want = np.array([integrate_interval(start[i], end[i], durations[i], Friction(*laws[i]))
                     for i in range(rows)])
    assert_rows_close(got, want, start, end)


def test_step_on_smooth_strokes_and_one_law():
    # the common case of a sampled stroke: short steps, one law for all rows
    law = Friction(1.0, 0.5, 2.0, 0.7)
    for stroke in (PeristalticWave(1.0, 0.3, 0.7, 1.0, 10), SquareWave(1.0, 0.4, 0.2, 1.0, 10),
                   composite_stride(0.1, 0.2, 2.0, 1.0)):
        times = stroke.sample_times(97.0)
        lengths = stroke.lengths(times)
        got = batch.step(lengths[:-1], lengths[1:], np.diff(times), law)
        want = np.array([integrate_interval(a, b, t, law) for a, b, t in
                         zip(lengths[:-1], lengths[1:], np.diff(times))])
        assert_rows_close(got, want, lengths[:-1], lengths[1:])


def test_long_bodies_go_row_by_row():
    rng = np.random.default_rng(3)
    law = Friction(0.5, 0.0, 1.0, 2.0)
    for segments, moving in ((40, 40), (300, 2)):
        start = rng.uniform(0.1, 1.0, (12, segments))
        end = start.copy()
        columns = rng.choice(segments, moving, replace=False)
        end[:, columns] *= np.exp(0.01 * rng.normal(size=(12, moving)))
        got = batch.step(start, end, 0.01, law)
        want = np.array([integrate_interval(a, b, 0.01, law) for a, b in zip(start, end)])
        assert_rows_close(got, want, start, end)


def test_cycles_equal_the_schedule():
    law = Friction(1.0, 0.5, 2.0, 0.7)
    strokes = [Breathing(1.0, 0.1, 1.0, 1), Breathing(1.0, -0.2, 0.5, 4),
               ConstantLength(1.0, 0.1, 1.0), composite_stride(0.1, 0.2, 2.0, 1.0),
               SquareWave(1.0, 0.5, 0.25, 1.0, 20), PeristalticWave(1.0, 0.3, 0.7, 1.0, 5)]
    got = batch_cycle_displacements(strokes, law, 50.0)
    for stroke, value in zip(strokes, got):
        schedule = Schedule.of(stroke, 50.0)
        want = run_cycles(schedule, law, 1)[-1]
        assert abs(value - want) <= EXACT * max(abs(want), 1e-12), stroke.kind


def test_law_arrays_are_checked():
    start = np.ones((2, 3))
    with pytest.raises(ValueError, match='all zero'):
        batch.step(start, 1.1 * start, 1.0, [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match='>= 0'):
        batch.step(start, 1.1 * start, 1.0, [-1.0, 0.0, 0.0, 0.0])
    for bad in (np.nan, np.inf):
        with pytest.raises(ValueError, match='finite and >= 0'):
            batch.step(start, 1.1 * start, 1.0, [[1.0, 0.5, 0.0, 0.0], [1.0, bad, 0.0, 0.0]])
    # a row of zeros is found where the least value is 0 (and only there can one be)
    with pytest.raises(ValueError, match='all zero'):
        batch.velocities(start, 0.1 * start, np.array([[0.0] * 4, [1.0, 2.0, 3.0, 4.0]]))
    laws = [Friction(1.0, 0.5), Friction(0.0, 0.0, 1.0, 2.0)]
    assert batch.law_array(laws, 2).tolist() == [[1.0, 0.5, 0.0, 0.0], [0.0, 0.0, 1.0, 2.0]]
    # the caller's float array is used as it is (the kernel only reads it), and left as it was
    given = np.array([[1.0, 0.5, 0.0, 0.0], [0.0, 0.0, 1.0, 2.0]])
    assert batch.law_array(given, 2) is given
    assert given.tolist() == [[1.0, 0.5, 0.0, 0.0], [0.0, 0.0, 1.0, 2.0]]


# ----------------------------------------------------------------------------------------
# Fast paths against the general path
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize('law', LAWS.tolist())
def test_constant_velocity_shortcuts_equal_the_event_split(law):
    friction = Friction(*law)
    rng = np.random.default_rng(11)
    for _ in range(40):
        segments = int(rng.integers(1, 12))
        start = rng.uniform(0.1, 1.0, segments)
        if rng.uniform() < 0.5:
            start[:] = start[0]          # a breather of equal segments
        end = start * rng.uniform(0.3, 2.0)
        duration = rng.uniform(0.01, 1.0)
        fast = integrate_interval(start, end, duration, friction)
        general = general_interval(start, (end - start) / duration, duration, friction)
        scale = max(abs(general), 1e-3 * np.abs(end - start).sum())
        assert abs(fast - general) <= EXACT * scale, (segments, fast, general)


def test_one_segment_is_the_general_balance():
    # a segment in two halves at half the rate each is the same body, balanced in general
    for law in LAWS:
        friction = Friction(*law)
        for rate in (-3.0, -0.01, 0.0, 1e-9, 0.2, 7.0):
            one = single_velocity(rate, friction.law)
            halves = solve_velocity([0.35, 0.35], [0.5 * rate, 0.5 * rate], friction)
            assert abs(one - halves) <= EXACT * max(abs(rate), 1e-300), (law, rate)


@pytest.mark.parametrize('seed', range(3))
def test_every_balance_holds(seed):
    # few elements, many, tied breakpoints: 0 is in F(u) by the stable evaluation
    rng = np.random.default_rng(50 + seed)
    for _ in range(120):
        law = Friction(*random_laws(rng, 9)[int(rng.integers(9))])
        segments = int(rng.choice([2, 5, 12, 24, 60, 300]))
        lengths = rng.uniform(0.1, 1.0, segments)
        rates = rng.normal(size=segments) * (rng.uniform(size=segments) < 0.7)
        if rng.uniform() < 0.3:
            rates = rng.choice([-1.0, 0.0, 0.5, 1.0], segments)     # tied breakpoints
        u = solve_velocity(lengths, rates, law)
        low, high = force_bounds(lengths, rates, law, u)
        scale = lengths.sum() * (law.tau_minus + law.tau_plus + (law.mu_minus + law.mu_plus)
                                 * (abs(u) + np.abs(rates).sum()))
        assert low <= 1e-12 * scale and high >= -1e-12 * scale


def test_an_interval_is_its_two_halves():
    # the event split does not depend on where the interval is cut
    rng = np.random.default_rng(5)
    for _ in range(60):
        law = Friction(*random_laws(rng, 9)[int(rng.integers(9))])
        segments = int(rng.integers(2, 10))
        start = rng.uniform(0.1, 1.0, segments)
        end = start * np.exp(0.3 * rng.normal(size=segments) * (rng.uniform(size=segments) < 0.7))
        rates = (end - start) / 0.3
        whole = general_interval(start, rates, 0.3, law)
        middle = start + 0.1 * rates
        parts = (general_interval(start, rates, 0.1, law)
                 + general_interval(middle, rates, 0.2, law))
        assert abs(whole - parts) <= EXACT * max(abs(whole), 1e-3 * np.abs(end - start).sum())


def test_integrate_interval_has_no_memory():
    # the simulator and `crawler simulate` must get the same bits whatever ran before
    rng = np.random.default_rng(9)
    law = Friction(1.0, 0.5, 2.0, 0.7)
    cases = [(rng.uniform(0.1, 1.0, n), rng.uniform(0.1, 1.0, n)) for n in (1, 3, 10, 40)]
    first = [integrate_interval(a, b, 0.01, law) for a, b in cases]
    for a, b in cases[::-1]:
        integrate_interval(b, a, 0.02, Friction(0.0, 0.0, 4.0, 1.0))
    again = [integrate_interval(a, b, 0.01, law) for a, b in cases]
    assert first == again
    rows = np.array([np.resize(a, 10) for a, _ in cases])
    ends = np.array([np.resize(b, 10) for _, b in cases])
    assert np.array_equal(batch.step(rows, ends, 0.01, law), batch.step(rows, ends, 0.01, law))


def test_the_kernel_cache_is_only_used_where_it_can_be_written(tmp_path):
    # a directory that cannot be made (under a file) is not writable: no cache, still correct
    blocker = tmp_path / 'file'
    blocker.write_text('')
    assert not jit._writable(str(blocker / 'cache'))
    assert jit._writable(str(tmp_path / 'cache'))


def test_threads_claim_every_row_once_and_an_error_in_any_block_reaches_the_caller(monkeypatch):
    monkeypatch.setenv('CRAWLER_THREADS', '2')
    rows = 4 * batch.ROWS_PER_THREAD + 3
    values = np.arange(rows, dtype=float)
    claims = []

    def copy(part, out):
        claims.append(len(out))
        out[:] = 2.0 * part
    out = np.full(rows, np.nan)
    batch._by_blocks(copy, (values,), out)
    assert np.array_equal(out, 2.0 * values)
    assert sum(claims) == rows and len(claims) > 2     # guided: blocks shrink as rows run out
    # only the last block claimed may be smaller (the threads' appends may come in any order)
    assert sorted(claims)[1] >= batch.SMALLEST_CHUNK

    def failing(part, out):
        if part[0] > 0.0:
            raise RuntimeError('block failed')
    with pytest.raises(RuntimeError, match='block failed'):
        batch._by_blocks(failing, (values,), np.empty(rows))


def test_a_batch_split_over_threads_is_the_same_bits(monkeypatch):
    rng = np.random.default_rng(11)
    rows = 2 * batch.ROWS_PER_THREAD + 7     # blocks of unequal size
    start = rng.uniform(0.1, 1.0, (rows, 6))
    end = start * np.exp(0.3 * rng.normal(size=(rows, 6)))
    durations = rng.uniform(1e-3, 1e-1, rows)
    laws = rng.uniform(0.0, 2.0, (rows, 4))
    monkeypatch.setenv('CRAWLER_THREADS', '1')
    one = batch.step(start, end, durations, laws)
    speeds_one = batch.velocities(start, end - start, laws)
    monkeypatch.setenv('CRAWLER_THREADS', '3')
    assert batch.threads() == 3
    assert np.array_equal(batch.step(start, end, durations, laws), one)
    assert np.array_equal(batch.velocities(start, end - start, laws), speeds_one)
    monkeypatch.setenv('CRAWLER_THREADS', 'many')
    with pytest.raises(ValueError, match='CRAWLER_THREADS'):
        batch.step(start, end, durations, laws)


def test_read_only_inputs_reuse_the_compiled_kernel():
    # a bag's bytes (np.frombuffer) and broadcast views are read-only: a type of their own
    # to numba, which would compile the whole kernel again (tens of seconds)
    law = Friction(1.0, 0.5, 2.0, 0.7)
    start = np.array([[0.5, 0.3, 0.2], [0.4, 0.4, 0.2]])
    end = start * np.array([1.1, 1.0, 0.9])
    integrate_interval(start[0], end[0], 0.01, law)
    solve_velocity(start[0], end[0] - start[0], law)
    batch.step(start, end, np.full(2, 0.01), [law, law])
    entries = (kernel.integrate_rows, kernel.solve, kernel.split)
    general_interval(start[0], end[0] - start[0], 0.01, law)
    before = [len(entry.signatures) for entry in entries]

    def frozen(values):
        return np.frombuffer(np.asarray(values, dtype=float).tobytes()).reshape(np.shape(values))
    assert not frozen(start).flags.writeable
    integrate_interval(frozen(start[0]), frozen(end[0]), 0.01, law)
    solve_velocity(frozen(start[0]), frozen(end[0] - start[0]), law)
    general_interval(frozen(start[0]), frozen(end[0] - start[0]), 0.01, law)
    batch.step(frozen(start), frozen(end), frozen([0.01, 0.02]), frozen([law.law, law.law]))
    assert [len(entry.signatures) for entry in entries] == before
