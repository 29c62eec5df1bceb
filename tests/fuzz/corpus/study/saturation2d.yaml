# What the bounded input buys a robot with a real actuator: the paper's 2D scene with every
# robot's force limited to robots.max_force (the plant receives tau min(1, max_force / |tau|)),
# swept from clearly too weak (0.5 N: the same as the disturbance bound, nothing is left to
# move the robot) to unlimited (null: the key absent). Three controllers on the same draws:
# the paper's law, the same law with its adaptation frozen while the actuator saturates
# (controller.saturation: freeze_adaptation), and the conventional quadratic-potential law.
# Each draw scales every robot's (already random) mass and damping by its own factor in
# [0.5, 1.5]; draw k sees the same robots, disturbance phases and starts in every cell.
# The runs last 60 s, as in disturbance2d, so that success measures tracking, not speed.
# 8 cells x 50 draws x 3 controllers = 1200 simulations of 60 s (49 robots).
#   regiontrack batch scenes/studies/saturation2d.yaml --dry-run   # the cells, nothing run
#   regiontrack batch scenes/studies/saturation2d.yaml
#   tools/plot_study.py runs/study-saturation2d                    # success rate vs max_force
name: saturation2d
base: paper2d.yaml
runs: 50
seed: 2026
controllers:
  - proposed
  - {name: proposed-freeze, controller: proposed, set: {controller.saturation: freeze_adaptation}}
  - conventional
set:
  duration: 60.0                                        # s (paper2d: 40)
parameters:
  robots.mass: {scale_uniform: [0.5, 1.5]}              # x the base draw, per robot
  robots.damping: {scale_uniform: [0.5, 1.5]}           # x the base draw, per robot
sweep:
  robots.max_force: [0.5, 2.0, 5.0, 10.0, 20.0, 40.0, 80.0, null]   # N per robot; null: unlimited
