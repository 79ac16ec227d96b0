# Section 3.2: two segments of constant total length (3.18) move like the first one alone.
/**:
  ros__parameters:
    body: {segments: 2}
    friction: {tau_minus: 3.0, tau_plus: 1.0, mu_minus: 0.0, mu_plus: 0.0}
    gait: {type: constant_length, period: 1.0, amplitude: 0.1, segment_fraction: 0.5, cycles: 5}
