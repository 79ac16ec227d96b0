# Section 4.1: a contraction wave below delta_max (4.10) advances along the wave, -epsilon delta (4.7).
/**:
  ros__parameters:
    body: {segments: 100}
    friction: {tau_minus: 3.0, tau_plus: 1.0, mu_minus: 0.0, mu_plus: 0.0}
    gait: {type: square_wave, wave_epsilon: -0.3, wave_width: 0.2, wave_speed: 1.0, rate: 50.0, cycles: 3}
