# Section 3.1, a general Bingham law: Table 1 integrated over the sin^2 stroke; contraction first.
/**:
  ros__parameters:
    body: {segments: 3}
    friction: {tau_minus: 3.0, tau_plus: 1.0, mu_minus: 2.0, mu_plus: 0.5}
    gait: {type: breathing, period: 1.0, amplitude: -0.2, cycles: 5}
