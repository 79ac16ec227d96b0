# The benchmark map of `make sweep-bench`: 10^6 breathing cycles at N = 10 segments, 200
# setpoints/s, on Bingham laws (1000 amplitudes x 1000 yield forces). The friction axis is
# last, so that each chunk of 10^4 points holds 10 strokes (docs/sweep.md, chunks).
set:
  body.segments: 10
  friction.tau_plus: 1.0
  friction.mu_minus: 0.5
  friction.mu_plus: 0.2
axes:
  gait.amplitude: {linspace: [0.01, 0.3, 1000]}
  friction.tau_minus: {linspace: [1.0, 5.0, 1000]}
outputs: [displacement, speed, sign]
