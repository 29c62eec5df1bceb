# A forest: 16 robots track a round region (radius 2.2 m) that sweeps at 0.4 m/s straight over a
# field of 14 circular obstacles (radii 0.2..0.45 m, at least 1.6 m apart surface to surface,
# drawn once with Python's random.Random(2026) in x -6..6, y -2.5..2.5 and listed explicitly).
# The robots give way around the trees through the barrier potential (docs/obstacles.md) and are
# pulled back into the region behind them. Same gains for both controllers.
name: forest2d
dim: 2
duration: 60.0
dt: 0.001
seed: 11
inside_tolerance: 0.1
robots:
  layout:
    type: grid
    counts: [4, 4]
    spacing: 0.8
    center: [-12.0, 0.0]
  radius: 0.1
  mass: {uniform: [1.0, 2.0]}
  damping: {uniform: [0.5, 1.5]}
region:
  rows:
    - {shape: ellipse, semi_axes: [2.2, 2.2]}
  motion:
    origin: [{ramp: {initial: -12.0, rate: 0.4}}, 0.0]
obstacles:
  - {shape: sphere, center: [-4.571, 0.013], radius: 0.328}
  - {shape: sphere, center: [4.32, -1.987], radius: 0.256}
  - {shape: sphere, center: [1.212, 0.283], radius: 0.396}
  - {shape: sphere, center: [5.759, 2.147], radius: 0.401}
  - {shape: sphere, center: [-1.915, 0.287], radius: 0.273}
  - {shape: sphere, center: [0.929, -2.376], radius: 0.378}
  - {shape: sphere, center: [-0.367, 2.147], radius: 0.447}
  - {shape: sphere, center: [3.401, 2.075], radius: 0.277}
  - {shape: sphere, center: [-3.64, -2.429], radius: 0.227}
  - {shape: sphere, center: [-3.224, 2.268], radius: 0.42}
  - {shape: sphere, center: [-5.815, -2.018], radius: 0.206}
  - {shape: sphere, center: [-5.634, 2.355], radius: 0.362}
  - {shape: sphere, center: [5.898, -0.291], radius: 0.215}
  - {shape: sphere, center: [-1.356, -2.034], radius: 0.265}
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
