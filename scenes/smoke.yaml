# Smoke scene: three robots chase an ellipse that drifts slowly along +x for 2 s.
# Small and fast: tests, CI and the README's first example use it.
name: smoke
dim: 2
duration: 2.0
dt: 0.001
seed: 1
robots:
  layout:
    type: list
    positions: [[-2.0, -0.8], [-2.0, 0.0], [-2.0, 0.8]]
  radius: 0.1
  mass: 1.0
  damping: 0.5
region:
  rows:
    - {shape: ellipse, semi_axes: [1.0, 0.8]}
  motion:
    origin: [{ramp: {initial: 0.0, rate: 0.1}}, 0.0]
controller:
  type: proposed
  k_g: 2.0
  alpha: 1.0
  k_p: 0.5
  R: 0.6
  r: 0.3
  k_s: 10.0
  k_theta: 0.05
output:
  record_every: 10
