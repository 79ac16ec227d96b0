# Section 3.1, Newtonian friction: (beta - 1)/(beta + 1)|delta| per cycle (3.17); beta = 2.
/**:
  ros__parameters:
    friction: {tau_minus: 0.0, tau_plus: 0.0, mu_minus: 4.0, mu_plus: 1.0}
    gait: {type: breathing, period: 1.0, amplitude: 0.1, cycles: 5}
