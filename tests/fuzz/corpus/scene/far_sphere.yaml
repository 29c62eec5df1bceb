# A sphere beyond the world bound (refused at its centre).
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
obstacles:
  - {shape: sphere, center: [1e300, 0], radius: 1.0}
