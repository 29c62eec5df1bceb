name: inline
runs: 3
seed: 7
controllers: [proposed]
base:
  name: t
  dim: 2
  duration: 0.01
  robots:
    layout: {type: grid, counts: [2, 2], spacing: 1}
  region:
    rows: [{shape: ellipse, semi_axes: [2, 1]}]
set:
  disturbance.type: sinusoid
  disturbance.frequencies_hz: [0.5, 1]
parameters:
  disturbance.bound: {truncated_normal: {mean: 0.5, std: 0.2, min: 0}}
  controller.k_g: {choice: {values: [1, 2, 4], weights: [1, 1, 2]}}
  robots.mass: {scale_log_normal: {mu: 0, sigma: 0.1}, per_entry: false}
  disturbance.frequencies_hz: {scale_normal: {mean: 1, std: 0.1}}
