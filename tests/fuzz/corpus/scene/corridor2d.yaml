# A gap between two walls: 25 robots track a round region (radius 2 m) that, before the walls,
# narrows and stretches to an ellipse of semi-axes 4 m x 1 m (scale x 2, y 0.5), passes the 2.4 m
# gap (the robots fill |y| <= 1.4 m before the narrowing, 0.7 m after), and recovers beyond. The walls are world-space obstacles avoided through the barrier potential of
# docs/obstacles.md (clearance r = 0.25 m, sensing R = 0.6 m). Same gains for both controllers.
name: corridor2d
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
    # narrow and stretch over t = 4..8 s (centre at x = -8..-6), recover over t = 32..36 s
    # (centre at x = 6..8, the tail past the walls)
    scale:
      - [1.0, {smooth_step: {from: 0.0, to: 1.0, t0: 4.0, t1: 8.0}},
         {smooth_step: {from: 0.0, to: -1.0, t0: 32.0, t1: 36.0}}]
      - [1.0, {smooth_step: {from: 0.0, to: -0.5, t0: 4.0, t1: 8.0}},
         {smooth_step: {from: 0.0, to: 0.5, t0: 32.0, t1: 36.0}}]
obstacles:
  # two walls, faces at x = -0.5 and 0.5, leaving the gap -1.2 < y < 1.2
  - {shape: box, center: [0.0, 3.7], half_extents: [0.5, 2.5], rotation: 0.0}
  - {shape: box, center: [0.0, -3.7], half_extents: [0.5, 2.5], rotation: 0.0}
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
