# A moving obstacle crosses the region's path: 27 robots (3 x 3 x 3) track a sphere of radius
# 2 m that moves along x at 0.4 m/s, while a rock (a closed OBJ mesh, meshes/rock.obj, about
# 1.5 m across) crosses the path along -y at 0.5 m/s, tumbling about x, and passes through the
# front half of the region around t = 16 s. The robots give way to it (barrier potential,
# docs/obstacles.md) and close up again behind it. Same gains for both controllers.
name: gate3d
dim: 3
duration: 40.0
dt: 0.001
seed: 3
inside_tolerance: 0.1
robots:
  layout:
    type: grid
    counts: [3, 3, 3]
    spacing: 0.8
    center: [-8.0, 0.0, 0.0]
  radius: 0.1
  mass: {uniform: [1.0, 2.0]}
  damping: {uniform: [0.5, 1.5]}
region:
  rows:
    - {shape: ellipsoid, semi_axes: [2.0, 2.0, 2.0]}
  motion:
    origin: [{ramp: {initial: -8.0, rate: 0.4}}, 0.0, 0.0]
obstacles:
  - shape: mesh
    file: meshes/rock.obj
    motion:
      origin: [-0.8, {ramp: {initial: 8.0, rate: -0.5}}, 0.3]
      rotation: {ramp: {initial: 0.0, rate: 0.3}}
      axis: [1.0, 0.0, 0.0]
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
