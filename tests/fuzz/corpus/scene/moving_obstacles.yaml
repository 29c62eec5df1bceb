# Moving obstacles: a ramp beyond the speed bound, one within it that leaves the world
# over the run, and a fast one that tunnels (a warning, not an error).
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
  - {shape: sphere, center: [0, 5], radius: 0.3, motion: {origin: [{ramp: {rate: 1e308}}, 0]}}
  - {shape: box, center: [0, -5], half_extents: [0.3, 0.3], motion: {origin: [0, {ramp: {rate: 1.0e6}}], rotation: {sinusoid: {amplitude: 1.0e6, frequency_hz: 1.0e6}}}}
#set obstacles.0.motion.origin.0.ramp.rate=1.0e4
