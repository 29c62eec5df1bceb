# A 3D scene with a mesh obstacle given as inline OBJ text: a tetrahedron, faces
# counter-clockwise seen from outside, that moves and turns.
name: mesh_inline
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
      f 1 3 2
      f 1 2 4
      f 1 4 3
      f 2 3 4
    motion: {origin: [{ramp: {initial: 0, rate: 0.5}}, 0, 0], rotation: 0.1, axis: [0, 0, 1]}
