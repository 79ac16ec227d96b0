# Section 3.3: riding against the largest friction. alpha = 0.55 meets (3.27) with h = 4, lambda/delta = 0.1.
/**:
  ros__parameters:
    body: {segments: 2}
    friction: {tau_minus: 1.1, tau_plus: 0.9, mu_minus: 0.0, mu_plus: 0.0}
    gait: {type: composite_stride, period: 1.0, stride_delta: 0.1, stride_lambda: 0.01, stride_h: 4.0, cycles: 5}
