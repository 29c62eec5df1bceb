# A mesh obstacle given as inline OBJ text, inside out (faces clockwise seen from outside):
# refused.
name: mesh_inside_out
dim: 3
duration: 0.01
robots:
  layout: {type: list, positions: [[0, 0, 0], [1, 0, 0]]}
region:
  rows: [{shape: ellipsoid, semi_axes: [2, 1, 1]}]
obstacles:
  - shape: mesh
    obj: |
      v 3 0 0
      v 4 0 0
      v 3 1 0
      v 3 0 1
      f 1 2 3
      f 1 4 2
      f 1 3 4
      f 2 4 3
