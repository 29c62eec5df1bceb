# A region too small for all robots: 25 robots need about 0.87 R^2 each in T space (5.4 m^2
# here) but the ellipse has 2.4 m^2. They must spread around it with the region force balanced
# by the collision force (the paper's dxi != 0 case): |dzeta| -> 0 while dxi stays non-zero.
name: tight2d
dim: 2
duration: 30.0
dt: 0.001
seed: 5
inside_tolerance: 0.1
robots:
  layout:
    type: grid
    counts: [5, 5]
    spacing: 1.0
    center: [-4.0, 0.0]
  radius: 0.1
  mass: {uniform: [1.0, 2.0]}
  damping: {uniform: [0.5, 1.5]}
region:
  rows:
    - {shape: ellipse, semi_axes: [1.0, 0.75], center: [0.0, 0.0]}
  motion:
    origin: [{ramp: {initial: 0.0, rate: 0.1}}, 0.0]
controller:
  type: proposed
  k_g: 1.0
  alpha: 2.0
  k_p: 0.5
  R: 0.5
  r: 0.25
  k_s: 10.0
  k_beta: 0.1
  k_delta: 0.1
  k_theta: 0.05
disturbance:
  type: sinusoid
  bound: 0.3
  frequencies_hz: [0.2]
output:
  record_every: 10
