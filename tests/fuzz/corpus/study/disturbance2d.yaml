# Monte-Carlo robustness study on the paper's 2D scene: both controllers on the same draws.
# Every run draws a disturbance bound and two disturbance frequencies, and scales every robot's
# (already random) true mass and damping by its own factor in [0.5, 1.5] ("±50%"): the
# controller knows none of them. The runs last 60 s rather than the scene's 40 s: with larger
# masses and disturbances the last robot takes longer to settle, and the success rate should
# measure whether the swarm ends inside, not how fast it gets there (that is time_all_inside).
# 400 simulations of ~2.4 s each: about 16 min on one core, 8 min on two.
#   regiontrack batch scenes/studies/disturbance2d.yaml
name: disturbance2d
base: paper2d.yaml
runs: 200
seed: 2023
controllers: [proposed, conventional]
set:
  duration: 60.0                                          # s (paper2d: 40)
parameters:
  disturbance.bound: {uniform: [0.0, 1.0]}                 # N (paper2d: 0.5)
  disturbance.frequencies_hz: {uniform: [0.05, 1.0]}      # Hz, each of the two frequencies
  robots.mass: {scale_uniform: [0.5, 1.5]}                # x the base draw, per robot
  robots.damping: {scale_uniform: [0.5, 1.5]}             # x the base draw, per robot
