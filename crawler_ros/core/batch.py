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
Many crawlers, or many intervals, integrated in one compiled call.

step() is integrate_interval over B rows: row b moves its N lengths linearly from
lengths_start[b] to lengths_end[b] over durations[b] on its own friction law, and the
displacement of its left end is returned. Each row goes through the same kernel code as
a single interval (kernel.integrate_rows), so the results equal integrate_interval row by
row to the last bit.

Large batches are split over threads: the rows are independent and the compiled kernel
releases the GIL (jit.py's nogil), so each thread runs kernel.integrate_rows on the
blocks of rows it claims and the bits are the same as in one call. CRAWLER_THREADS sets
how many (default: the cores this process may run on; 1 turns it off).
"""

import _thread
import math
import os
from typing import Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

from . import kernel
from .arrays import FloatArray
from .friction import Friction

# One law for every row, a law per row, or their (4,) or (rows, 4) array (law_array)
Laws = Union[Friction, Sequence[Friction], npt.ArrayLike]


def law_array(frictions: Laws, rows: int) -> FloatArray:
    """
    Return the laws as a (rows, 4) array: tau_minus, tau_plus, mu_minus, mu_plus.

    `frictions` is one Friction for every row, a sequence of Friction, or an array (4,)
    or (rows, 4); every row is checked as Friction checks one law.
    """
    if isinstance(frictions, Friction):
        # checked when it was made: one row, repeated
        laws = np.empty((rows, 4))
        laws[:] = frictions.law
        return laws
    if len(frictions) and isinstance(frictions[0], Friction):
        frictions = [f.law for f in frictions]
    laws = _shaped(frictions, (rows, 4))
    if laws.size == 0:
        return laws
    least = laws.min()
    if not (least >= 0.0 and laws.max() < math.inf):    # a NaN fails both
        raise ValueError('friction: every tau and mu must be finite and >= 0')
    # a row of non-negative numbers is all zero iff it sums to 0 (a matrix product: numpy's
    # reductions along rows of four are slow); none is where the least value is positive
    if least == 0.0 and not (laws @ np.ones(4) > 0.0).all():
        raise ValueError('friction: tau_minus, tau_plus, mu_minus, mu_plus are all zero '
                         '(no interaction with the substrate, footnote 1)')
    return laws


# Rows per thread below which one thread is as fast: starting a thread costs tens of
# microseconds, a row of ten segments about 0.3 us.
ROWS_PER_THREAD = 2048
# The least rows a thread takes at once (`_by_blocks`): a claim costs a few microseconds.
SMALLEST_CHUNK = 512


def threads() -> int:
    """Return the threads a large batch uses: CRAWLER_THREADS, else the usable cores."""
    wanted = os.environ.get('CRAWLER_THREADS', '')
    if wanted.strip():
        try:
            return max(1, int(wanted))
        except ValueError:
            raise ValueError(f'CRAWLER_THREADS={wanted!r}: expected a whole number of threads')
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:     # not on Linux
        return max(1, os.cpu_count() or 1)


def _by_blocks(function, inputs, out) -> None:
    """
    Run function(*inputs, out) over blocks of rows, on several threads, into out.

    Each thread claims the next block when it is done with its last, half of the rest
    shared out (guided scheduling): on a host whose cores run at different speeds from
    one moment to the next, equal blocks leave the fast thread idle. Measured here at
    B = 10^4: median 1.80 ms against 2.14 ms for two equal blocks.
    """
    rows = len(out)
    count = min(threads(), rows // ROWS_PER_THREAD)
    if count <= 1:
        function(*inputs, out)
        return
    claim = _thread.allocate_lock()
    claimed = [0]
    errors = []

    def work(done: Optional[_thread.LockType] = None) -> None:
        """Claim blocks of rows and run them until none is left; release `done` after."""
        try:
            while not errors:
                with claim:
                    lo = claimed[0]
                    hi = min(rows, lo + max(SMALLEST_CHUNK, (rows - lo) // (2 * count)))
                    claimed[0] = hi
                if lo >= rows:
                    break
                function(*(a[lo:hi] for a in inputs), out[lo:hi])
        except BaseException as error:    # re-raised in the caller below
            errors.append(error)
        finally:
            if done is not None:
                done.release()
    # threads of this call only, none left idle after it: a process forked while a pool
    # thread waits (multiprocessing, as flake8 runs) can deadlock in the child. _thread,
    # not threading.Thread, whose start() waits until the thread runs: 0.1 to 0.2 ms here.
    # The caller works too, then waits on each thread's lock.
    finished = []
    for _ in range(count - 1):
        done = _thread.allocate_lock()
        done.acquire()
        _thread.start_new_thread(work, (done,))
        finished.append(done)
    work()
    for done in finished:
        done.acquire()
    if errors:
        raise errors[0]


def _shaped(values, shape) -> np.ndarray:
    """
    Return values as a float64 array of `shape` for the kernel, copied only if it must be.

    The caller's own array where it is one already (the kernel only reads it: a copy of
    10^4 laws costs 8 us and a cold cache for the kernel); a copy where it is broadcast
    (broadcast_to gives a read-only view, a type of its own to numba).
    """
    values = np.asarray(values, dtype=float)
    if values.shape != shape:
        values = np.array(np.broadcast_to(values, shape))
    return kernel.array(values)


def _rows(values) -> np.ndarray:
    return kernel.array(np.atleast_2d(np.asarray(values, dtype=float)))


def velocities(lengths: npt.ArrayLike, rates: npt.ArrayLike, frictions: Laws) -> FloatArray:
    """
    Return the balanced left-end velocity [m/s] of each row, shape (B,) (solve_velocity).

    lengths: (B, N) [m] > 0; rates: (B, N) [m/s]; frictions: see law_array.
    """
    lengths, rates = _rows(lengths), _rows(rates)
    if rates.shape != lengths.shape:
        raise ValueError(f'rates has shape {rates.shape}, lengths {lengths.shape}')
    out = np.empty(lengths.shape[0])
    _by_blocks(kernel.solve_rows, (lengths, rates, law_array(frictions, lengths.shape[0])), out)
    return out


def step(lengths_start: npt.ArrayLike, lengths_end: npt.ArrayLike, durations: npt.ArrayLike,
         frictions: Laws) -> FloatArray:
    """
    Return the displacement [m] of x1 of each row over its interval, shape (B,).

    lengths_start, lengths_end: (B, N) lengths [m] at the ends of the interval; durations:
    (B,) [s], > 0; frictions: see law_array. Equal to integrate_interval row by row.
    """
    start, end = _rows(lengths_start), _rows(lengths_end)
    rows = start.shape[0]
    if end.shape != start.shape:
        raise ValueError(f'lengths_end has shape {end.shape}, lengths_start {start.shape}')
    laws = law_array(frictions, rows)
    out = np.empty(rows)
    _by_blocks(kernel.integrate_rows, (start, end, _shaped(durations, (rows,)), laws), out)
    return out
