# Numbers at the edge of the world bound (1e6 in their unit) and just beyond it.
name: bound
dim: 2
duration: 1.0
robots:
  layout: {type: grid, counts: [3, 1], spacing: 1.0, center: [-2.0, 0.0]}
region:
  rows:
    - {shape: ellipse, semi_axes: [2.0, 1.5]}
  motion:
    origin: [{ramp: {initial: 0.0, rate: 0.2}}, 0.0]
controller: {k_s: 1.0e6, k_g: 1.0000000000000002e6}
disturbance: {type: sinusoid, bound: 1.0e6, frequencies_hz: [1.0e6]}
monitor: {bounds: 1.0e300}
