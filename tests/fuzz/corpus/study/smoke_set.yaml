base: smoke.yaml
runs: 1000000000
set: {duration: 0.5, controller.R: 1.5}
parameters:
  robots.damping: {uniform: [0.5, 1.5]}
