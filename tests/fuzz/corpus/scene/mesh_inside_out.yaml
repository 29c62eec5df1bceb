# An inline mesh obstacle inside out (faces clockwise seen from outside): refused.
name: mesh_inside_out
dim: 3
duration: 0.01
robots:
  layout: {type: list, positions: [[0, 0, 0], [1, 0, 0]]}
region:
  rows: [{shape: ellipsoid, semi_axes: [2, 1, 1]}]
obstacles:
  - shape: mesh
    vertices: [[0, 3, 0], [1, 3, 0], [0, 4, 0], [0, 3, 1]]
    faces: [[1, 2, 3], [1, 4, 2], [1, 3, 4], [2, 4, 3]]
