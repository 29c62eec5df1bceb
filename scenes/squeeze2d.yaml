# A squeeze: 25 robots track a round region (radius 2 m) that moves at 0.5 m/s, without
# narrowing, through a 1.6 m gap between two walls (faces at x = -0.5 and 0.5, |y| >= 0.8 m).
# The robots fill |y| <= 1.4 m; past the walls only about |y| <= 0.45 m is free (the barrier's
# clearance r = 0.25 m plus the robots' radius), so the walls hold the outer robots back and out
# of the region while it moves on, and the region potential pulls them through (its row value f
# reaches about 0.7; in corridor2d, whose region narrows to fit the gap, it stays below 0.06).
# The proposed (ln cosh) and the conventional (quadratic) region potential then give different
# runs. Same gains for both controllers; the obstacles as in docs/obstacles.md.
name: squeeze2d
dim: 2
duration: 50.0
dt: 0.001
seed: 7
inside_tolerance: 0.1
robots:
  layout:
    type: grid
    counts: [5, 5]
    spacing: 0.7
    center: [-10.0, 0.0]
  radius: 0.1
  mass: {uniform: [1.0, 2.0]}
  damping: {uniform: [0.5, 1.5]}
region:
  rows:
    - {shape: ellipse, semi_axes: [2.0, 2.0]}
  motion:
    origin: [{ramp: {initial: -10.0, rate: 0.5}}, 0.0]
obstacles:
  # two walls, faces at x = -0.5 and 0.5, leaving the gap -0.8 < y < 0.8
  - {shape: box, center: [0.0, 3.3], half_extents: [0.5, 2.5], rotation: 0.0}
  - {shape: box, center: [0.0, -3.3], half_extents: [0.5, 2.5], rotation: 0.0}
controller:
  type: proposed
  k_g: 8.0
  alpha: 2.0
  k_p: 0.5
  R: 0.5
  r: 0.25
  k_s: 10.0
  k_beta: 0.1
  k_delta: 0.1
  k_theta: 0.05
  theta_hat0: [1.0, 1.0]
  beta_hat0: 0.0
  delta0: 1.0
  obstacle: {k: 0.5, R: 0.6, r: 0.25}
disturbance:
  type: sinusoid
  bound: 0.5
  frequencies_hz: [0.2, 0.5]
output:
  record_every: 10
