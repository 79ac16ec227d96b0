# Section 3.1, dry friction: a breather advances (2 alpha - 1)|delta| per cycle (3.15); alpha = 0.75.
/**:
  ros__parameters:
    friction: {tau_minus: 3.0, tau_plus: 1.0, mu_minus: 0.0, mu_plus: 0.0}
    gait: {type: breathing, period: 1.0, amplitude: 0.1, cycles: 5}
