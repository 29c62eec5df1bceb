#set controller.R=2
#set region.rows.0.center=[0, 1.0e300]
name: fuzz
dim: 2
duration: 0.01
robots:
  layout: {type: random, count: 5, box_min: [-2, -2], box_max: [2, 2]}
  mass: {uniform: [1, 2]}
  damping: [0.5, 0.6, 0.7, 0.8, 0.9]
region:
  rows:
    - {shape: superellipse, semi_axes: [2, 1], exponent: 4, center: [0, 0], outside: false}
    - {shape: halfspace, normal: [1, 1], offset: 0.5}
  motion:
    origin: [{ramp: {initial: 0, rate: 0.1}}, {sinusoid: {amplitude: 1, frequency_hz: 0.1}}]
    rotation: {smooth_step: {from: 0, to: 1, t0: 0, t1: 1}}
    scale: {spline: {times: [0, 1, 2], values: [1, 1.5, 1]}}
    shear: [0.1]
disturbance: {type: random, bound: 0.5, components: 3}
