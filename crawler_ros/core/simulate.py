"""Run a stroke through the exact integrator, cycle by cycle (no ROS)."""

import numpy as np

from .friction import Friction
from .integrate import integrate_samples


def samples_per_cycle(stroke, rate: float) -> int:
    """Count the setpoint intervals in one period (grid plus kinks)."""
    return len(stroke.sample_times(rate, 1)) - 1


def sampled_run(stroke, friction: Friction, rate: float, cycles: int = 1):
    """Sample times, lengths (K, N) and x1 at every sample over `cycles` periods."""
    times = stroke.sample_times(rate, cycles)
    lengths = stroke.lengths(times)
    return times, lengths, integrate_samples(times, lengths, friction)


def cycle_displacements(stroke, friction: Friction, rate: float,
                        cycles: int = 1) -> np.ndarray:
    """Displacement of x1 in each cycle; cycle boundaries are samples by construction."""
    _, _, x = sampled_run(stroke, friction, rate, cycles)
    per_cycle = samples_per_cycle(stroke, rate)
    return np.diff(x[::per_cycle])
