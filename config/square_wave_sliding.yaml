# Section 4.2: an extension wave sliding on a Newtonian substrate, (4.24) with beta^2 = 4 (the continuum; the
# N-segment body converges at first order: N = 200 is within 1%).
/**:
  ros__parameters:
    body: {segments: 200}
    friction: {tau_minus: 0.0, tau_plus: 0.0, mu_minus: 4.0, mu_plus: 1.0}
    gait: {type: square_wave, wave_epsilon: 0.5, wave_width: 0.25, wave_speed: 1.0, rate: 50.0, cycles: 3}
