# Table 2 of the paper as a map: the regime of a square wave on N = 40 segments over its
# strain epsilon and width delta, law (0.5, 0, 1, 2): sliding for extension waves, stick-slip
# for contraction waves, neither in the blank. Plot it with
#   crawler sweep plot table2.zarr --x gait.wave_epsilon --y gait.wave_width --z regime
set:
  gait.type: square_wave
  body.segments: 40
  friction.tau_minus: 0.5
  friction.tau_plus: 0.0
  friction.mu_minus: 1.0
  friction.mu_plus: 2.0
axes:
  gait.wave_width: {linspace: [0.01, 0.99, 99]}
  gait.wave_epsilon: {linspace: [-0.99, 0.99, 100]}   # an even count: epsilon = 0 is no wave
outputs: [displacement, predicted, difference, regime, sign]
chunk: 1000
