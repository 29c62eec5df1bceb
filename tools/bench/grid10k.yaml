# A benchmark scene, not a shipped one: 10,000 robots on a 100 x 100 grid at spacing 0.45 (every
# robot with neighbours inside R = 0.5) next to a moving, rotating ellipse, the scene of
# step_benchmark's WholeStep/10000 as a file (README "Performance").
#   build/app/regiontrack run tools/bench/grid10k.yaml --no-robots-csv --quiet --profile
name: grid10k
dim: 2
duration: 1.0
dt: 0.001
robots:
  layout: {type: grid, counts: [100, 100], spacing: 0.45, center: [0.0, 0.0]}
  radius: 0.1
  mass: {uniform: [1.0, 2.0]}
  damping: {uniform: [0.5, 1.5]}
region:
  rows: [{shape: ellipse, semi_axes: [22.5, 22.5], center: [22.5, 0.0]}]
  motion: {origin: [{ramp: {initial: 0.0, rate: 0.3}}, 0.0], rotation: {ramp: {initial: 0.0, rate: 0.05}}}
controller: {k_g: 8.0, alpha: 2.0, k_p: 0.5, R: 0.5, r: 0.25, k_s: 10.0, k_theta: 0.05}
disturbance: {type: sinusoid, bound: 0.5, frequencies_hz: [0.2, 0.5]}
