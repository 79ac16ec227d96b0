# Section 3.3, the A-B-C-D stride on dry friction, moving forward (3.26); alpha = 0.75 > 2/3.
/**:
  ros__parameters:
    body: {segments: 2}
    friction: {tau_minus: 3.0, tau_plus: 1.0, mu_minus: 0.0, mu_plus: 0.0}
    gait: {type: composite_stride, period: 1.0, stride_delta: 0.1, stride_lambda: 0.2, stride_h: 2.0, cycles: 5}
