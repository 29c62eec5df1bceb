base: gate3d.yaml
runs: 3
controllers: [proposed]
set: {duration: 0.5}
parameters:
  obstacles.0.motion.origin.0: {choice: [-0.8, -0.4, 0.0, 0.4]}
sweep:
  obstacles.0.file: [meshes/rock.obj, ../scenes/meshes/rock.obj]
  controller.k_g: [2.0, 4.0, 8.0]
