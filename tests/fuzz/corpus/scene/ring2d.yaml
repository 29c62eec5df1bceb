# An annulus (ring) region: two rows, inside the outer ellipse and outside the inner one. The
# robots start in a block beside the ring and spread along it while the ring moves and turns.
name: ring2d
dim: 2
duration: 30.0
dt: 0.001
seed: 11
inside_tolerance: 0.1
robots:
  layout:
    type: grid
    counts: [6, 5]
    spacing: 1.0
    center: [-9.0, 0.0]
  radius: 0.1
  mass: {uniform: [1.0, 2.0]}
  damping: {uniform: [0.5, 1.5]}
region:
  rows:
    - {shape: annulus, inner: [2.5, 2.0], outer: [4.5, 4.0], center: [0.0, 0.0]}
  motion:
    origin: [{ramp: {initial: 0.0, rate: 0.2}}, 0.0]
    rotation: {ramp: {initial: 0.0, rate: 0.05}}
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
disturbance:
  type: random
  bound: 0.5
  components: 8
  frequency_min_hz: 0.1
  frequency_max_hz: 1.0
output:
  record_every: 10
