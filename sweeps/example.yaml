# A map of the default breather (config/crawler.yaml) over the yield force tau_- and the
# amplitude delta: `crawler sweep sweeps/example.yaml --out example.zarr` (docs/sweep.md).
params: ../config/crawler.yaml           # fixed parameters, relative to this file
axes:
  gait.amplitude: {logspace: [-3, -1, 40]}
  friction.tau_minus: {linspace: [1.0, 5.0, 50]}
outputs: [displacement, speed, predicted]
