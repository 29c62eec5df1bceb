# Smoke scene: three robots chase an ellipse that drifts and turns slowly for 2 s.
# Small and fast: the tests use it (tests/app/cli_test.cpp edits it to make bad scenes).
name: smoke
dim: 2
duration: 2.0
dt: 0.001
seed: 1
robots:
  layout:
    type: grid
    counts: [3, 1]
    spacing: 1.0
    center: [-2.0, 0.0]
  radius: 0.1
  mass: 1.5
  damping: {uniform: [0.5, 1.5]}
region:
  rows:
    - {shape: ellipse, semi_axes: [2.0, 1.5], center: [0.0, 0.0]}
  motion:
    origin: [{ramp: {initial: 0.0, rate: 0.2}}, 0.0]
    rotation: {ramp: {initial: 0.0, rate: 0.1}}
    scale: [1.0, 1.0]
controller:
  type: proposed
  k_g: 8.0
  alpha: 2.0
  k_p: 0.5
  R: 0.6
  r: 0.3
  k_s: 10.0
  k_theta: 0.05
disturbance:
  type: sinusoid
  bound: 0.3
  frequencies_hz: [0.5]
output:
  record_every: 10
