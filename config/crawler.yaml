# crawler_ros defaults, read by every node (and by `crawler simulate`).
# Doubles keep a decimal point: ROS 2 rejects `4` for a double parameter as INTEGER.
/**:
  ros__parameters:
    body:
      length: 1.0             # reference length L [m]
      segments: 1             # actuated segments N
    friction:
      tau_minus: 3.0          # yield force per unit length against motion towards -x
      tau_plus: 1.0           # yield force per unit length against motion towards +x
      mu_minus: 0.0           # viscous coefficient, motion towards -x
      mu_plus: 0.0            # viscous coefficient, motion towards +x
    gait:
      type: breathing         # breathing, constant_length, composite_stride, square_wave
      period: 1.0             # T [s], one cycle
      amplitude: 0.1          # delta [m], peak length change; negative = contraction
      segment_fraction: 0.5   # constant_length: first segment's reference length / L
      stride_delta: 0.1       # composite_stride: delta of the A-B-C-D polygon (section 3.3)
      stride_lambda: 0.2      # composite_stride: lambda
      stride_h: 2.0           # composite_stride: h
      wave_epsilon: 0.2       # square_wave: epsilon (> -1, != 0) (section 4)
      wave_width: 0.25        # square_wave: delta (< L)
      wave_speed: 1.0         # square_wave: c > 0
      cycles: 0               # cycles to run; 0 = forever
      rate: 200.0             # setpoints per second
    frames:                   # the simulator's REP 105 frames (docs/interfaces.md)
      odom_frame_id: odom     # parent on /tf; frame of the odometry and markers
      base_frame_id: base_link  # child on /tf, at x1; the odometry's child_frame_id
      tf_frame_prefix: ''     # r1 gives r1/odom and r1/base_link; empty = no prefix
      publish_tf: true        # odom -> base_link on /tf (needs tf2_msgs)
    estimator:
      tolerance: 0.01         # relative error above which a cycle is a WARN
    recorder:
      output: ''              # bag directory; empty = bags/<time>
      storage: mcap           # mcap or sqlite3
      topics: ''              # more to record: topics, namespaces ending in /, or *
      max_bag_size: 0         # bytes of a bag file before the next; 0 = one file
      max_bag_duration: 0     # seconds of a bag file before the next; 0 = one file
