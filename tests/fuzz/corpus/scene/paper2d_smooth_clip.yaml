# The paper's 2D simulation (Fu, Lv & Yu 2023, Appendix C): 49 robots with unknown masses and
# damping and bounded sinusoidal input disturbances track an elliptical region that translates,
# rotates and stretches. Same gains for `proposed` and `conventional` (only the region potential
# differs), so the peak-input comparison is fair.
name: paper2d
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
disturbance:
  type: sinusoid
  bound: 0.5
  frequencies_hz: [0.2, 0.5]
output:
  record_every: 10
#set controller.collision_potential=smooth
#set controller.region_smoothing=cubic_blend
#set robots.max_force={uniform: [20, 40]}
