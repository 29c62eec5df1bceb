# The paper's 2D simulation (scenes/paper2d.yaml: 49 robots, the same region motion, gains and
# disturbances) with two obstacles in the swarm's path: a rotated box the region passes over and
# a pentagon that drifts across the region's path while spinning. Corners of the box and the
# pentagon are where the nearest feature of the distance changes; the robots enter and leave the
# barrier's sensing clearance many times. Used by tools/smoothness_table.py to measure the input
# jumps of the paper's and the smooth obstacle potential (docs/obstacles.md section 2a).
name: paper2d_obstacles
dim: 2
duration: 40.0
dt: 0.001
seed: 2023
inside_tolerance: 0.1
robots:
  layout:
    type: grid
    counts: [7, 7]
    spacing: 1.0
    center: [-9.0, 0.0]
  radius: 0.1
  mass: {uniform: [1.0, 2.0]}
  damping: {uniform: [0.5, 1.5]}
region:
  rows:
    - {shape: ellipse, semi_axes: [4.0, 3.0], center: [0.0, 0.0]}
  motion:
    origin: [{ramp: {initial: 0.0, rate: 0.3}}, {sinusoid: {offset: 0.0, amplitude: 1.5, frequency_hz: 0.05, phase: 0.0}}]
    rotation: {ramp: {initial: 0.0, rate: 0.05}}
    scale: [{sinusoid: {offset: 1.1, amplitude: 0.1, frequency_hz: 0.05, phase: 0.0}}, 1.0]
obstacles:
  # a box rotated by 0.6 rad, 1.2 m x 0.6 m, in the region's path at x = 4 m
  - {shape: box, center: [4.0, 0.5], half_extents: [0.6, 0.3], rotation: 0.6}
  # a pentagon of circumradius 0.5 m that moves from (9, -4) towards (9, 2) over the run and
  # spins at 0.3 rad/s
  - shape: polygon
    vertices: [[0.5, 0.0], [0.1545, 0.4755], [-0.4045, 0.2939], [-0.4045, -0.2939], [0.1545, -0.4755]]
    motion:
      origin: [9.0, {ramp: {initial: -4.0, rate: 0.15}}]
      rotation: {ramp: {initial: 0.0, rate: 0.3}}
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
