# A sinusoidal peristaltic wave: no closed form in the paper, compared with exact simulation.
/**:
  ros__parameters:
    body: {segments: 10}
    friction: {tau_minus: 3.0, tau_plus: 1.0, mu_minus: 1.0, mu_plus: 0.5}
    gait: {type: peristaltic_wave, wave_epsilon: 0.3, wave_width: 0.5, wave_speed: 1.0, cycles: 3}
