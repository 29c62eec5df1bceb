name: gate3d-sweep
base: gate3d.yaml
runs: 2
seed: 5
controllers: [proposed, {name: conventional-clip, controller: conventional, set: {robots.max_force: 20.0}}]
set: {duration: 1.0}
parameters:
  disturbance.bound: {uniform: [0.0, 0.5]}
sweep:
  controller.obstacle.k: [0.25, 0.5, 1.0]
  controller.saturation: [none, freeze_adaptation]
