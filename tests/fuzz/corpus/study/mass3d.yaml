# Monte-Carlo study on the paper's 3D scene: unknown masses far from the controller's initial
# estimate. Every run scales each robot's true mass by a truncated-normal factor (mean 1,
# std 0.3, within [0.4, 1.6]) and its damping by a uniform one, and jitters the start grid.
#   regiontrack batch scenes/studies/mass3d.yaml
name: mass3d
base: paper3d.yaml
runs: 100
seed: 3
controllers: [proposed, conventional]
parameters:
  robots.mass: {scale_truncated_normal: {mean: 1.0, std: 0.3, min: 0.4, max: 1.6}}
  robots.damping: {scale_uniform: [0.5, 1.5]}
  robots.layout.jitter: {uniform: [0.0, 0.15]}            # m, per coordinate
  disturbance.bound: {uniform: [0.25, 0.75]}              # N
