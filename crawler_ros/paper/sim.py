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
Every simulation of `crawler paper` goes through this module.

The sweeps hand over lists of jobs and get arrays back. Every cycle is sampled by the
setpoint schedule the nodes send (schedule.Schedule, integer nanoseconds) and integrated
by the batch kernel, CHUNK strokes a task, through the engine of `crawler sweep` in this
process (sweep.engine.InProcess and sweep.evaluate: the same path as a sweep's chunks),
into the sweep's outputs (the displacement; Table 2's simulated regime). `runs` gives x1
at every setpoint of a few cycles (the composite stride's legs), not a map.
Square waves and polygons are piecewise linear, so their simulated cycles are exact for
any sampling rate; breathers are sampled at `rate` setpoints per second plus their kinks.
"""

from typing import Dict, Iterable, List, NamedTuple, Optional, Sequence, Tuple

from crawler_ros.core.arrays import FloatArray
from crawler_ros.core.balance import solve_velocity
from crawler_ros.core.friction import Friction
from crawler_ros.core.schedule import sampled_run
from crawler_ros.core.strokes import Stroke
from crawler_ros.sweep.engine import InProcess
from crawler_ros.sweep.evaluate import job_outputs
from crawler_ros.sweep.outputs import OUTPUTS
import numpy as np
import numpy.typing as npt

RATE = 10.0     # setpoints per second besides the kinks, as in test/test_theory.py
CHUNK = 64      # strokes per task (progress is reported between tasks)


class Job(NamedTuple):
    """One cycle of `stroke` on `friction`, sampled at `rate` setpoints per second."""

    stroke: Stroke
    friction: Friction
    rate: float = RATE


class Progress:
    """Receive job counts from long sweeps; the command line prints them (no-op here)."""

    def tick(self, done: int, total: int) -> None:
        """Report `done` of `total` jobs finished."""


_QUIET = Progress()


def displacements(jobs: Sequence[Job], progress: Optional[Progress] = None) -> FloatArray:
    """Return the displacement [m] of x1 over the first cycle of every job."""
    return outputs(jobs, ('displacement',), progress)['displacement']


def outputs(jobs: Sequence[Job], names: Iterable[str],
            progress: Optional[Progress] = None) -> Dict[str, np.ndarray]:
    """
    Return the sweep's outputs of the first cycle of every job.

    Args:
        jobs: the Jobs.
        names: outputs of sweep.outputs.OUTPUTS (`displacement`, `simulated_regime`, ...).
        progress: told the jobs done after every task.

    Returns:
        {name: (len(jobs),) array}, the stored types (a regime as its code).
    """
    progress = progress or _QUIET
    out = {name: np.empty(len(jobs), dtype=OUTPUTS[name].dtype) for name in names}
    tasks = [slice(lo, min(lo + CHUNK, len(jobs))) for lo in range(0, len(jobs), CHUNK)]
    done = 0
    with InProcess() as engine:
        for region, values in engine.results(_task, (jobs, tuple(names)), tasks):
            for name, value in values.items():
                out[name][region] = value
            done += region.stop - region.start
            progress.tick(done, len(jobs))
    return out


def _task(shared, region: slice):
    """One task: the jobs of `region` through the sweep's evaluator."""
    jobs, names = shared
    return region, job_outputs(jobs[region], names)


def runs(jobs: Sequence[Job],
         progress: Optional[Progress] = None) -> List[Tuple[FloatArray, FloatArray]]:
    """Return (sample times [s], x1 [m] at every sample) over the first cycle of every job."""
    progress = progress or _QUIET
    out = []
    for k, job in enumerate(jobs):
        times, _, x = sampled_run(job.stroke, job.friction, job.rate, 1)
        out.append((times, x))
        progress.tick(k + 1, len(jobs))
    return out


def velocities(cases: Iterable[Tuple[npt.ArrayLike, npt.ArrayLike, Friction]]) -> FloatArray:
    """
    Return the left-end velocity u [m/s] of the exact force balance (2.6) of each case.

    Args:
        cases: (lengths [m], rates [m/s], law) of each body.
    """
    return np.array([solve_velocity(lengths, rates, friction)
                     for lengths, rates, friction in cases])
