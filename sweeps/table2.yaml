# Table 2 of the paper as a map: the regime of a square wave on N = 40 segments over its width
# delta and strain epsilon, for the six laws of `crawler paper`'s Table 2 (dry; Bingham with
# tau_+ = 0, then with tau_- = 0; Bingham both ways; Newtonian; tau_+ = mu_- = 0): its four
# cells (stick-slip and sliding, extension and contraction waves) and the blank. `regime` is
# Table 2's (the continuum), `simulated_regime` the one the simulated motion shows, with the
# shares of the period at rest (on N segments the boundaries lie O(L/N) from the continuum's;
# `make table2` checks this map against the paper's closed forms). Plot it with
#   crawler sweep plot table2.zarr --x gait.wave_epsilon --y gait.wave_width --z simulated_regime --at law=1
set:
  gait.type: square_wave
  body.segments: 40
axes:
  gait.wave_width: {linspace: [0.01, 0.99, 99]}
  gait.wave_epsilon: {linspace: [-0.99, 0.99, 100]}   # an even count: epsilon = 0 is no wave
  law:
    friction.tau_minus: [1.0, 0.5, 0.0, 1.0, 0.0, 1.0]
    friction.tau_plus: [0.5, 0.0, 0.8, 0.5, 0.0, 0.0]
    friction.mu_minus: [0.0, 1.0, 2.0, 0.5, 4.0, 0.0]
    friction.mu_plus: [0.0, 2.0, 1.0, 0.5, 1.0, 1.0]
outputs: [displacement, predicted, difference, regime, simulated_regime, rest_undeformed,
          rest_deformed, sign]
chunk: 6000
