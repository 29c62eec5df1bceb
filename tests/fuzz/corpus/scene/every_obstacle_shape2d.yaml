name: shapes2d
dim: 2
duration: 1.0
robots:
  layout: {type: grid, counts: [3, 3], spacing: 0.8, center: [-6.0, 0.0]}
  max_force: 30
region:
  rows:
    - {shape: ellipse, semi_axes: [2.0, 2.0]}
  motion:
    origin: [{ramp: {initial: -6.0, rate: 0.4}}, 0.0]
    rotation: {sinusoid: {amplitude: 0.2, frequency_hz: 0.1}}
obstacles:
  - {shape: sphere, center: [4.0, 0.5], radius: 0.6}
  - {shape: box, center: [6.0, -2.0], half_extents: [0.5, 2.0], rotation: 0.3}
  - {shape: capsule, from: [0, 4], to: [3, 5], radius: 0.2}
  - {shape: polygon, vertices: [[8, 1], [9, 1], [8.5, 2.5]]}
  - shape: box
    center: [0, 0]
    half_extents: [0.3, 0.3]
    motion:
      origin: [{ramp: {rate: 0.5, initial: 3.0}}, -4.0]
      rotation: {ramp: {rate: 1.0}}
controller:
  saturation: freeze_adaptation
  obstacle: {k: 0.5, R: 0.6, r: 0.25}
