# A 3D scene with an inline mesh obstacle: a tetrahedron, faces counter-clockwise seen from
# outside, that moves and turns.
name: mesh_inline
dim: 3
duration: 0.01
robots:
  layout: {type: list, positions: [[0, 0, 0], [1, 0, 0]]}
region:
  rows: [{shape: ellipsoid, semi_axes: [2, 1, 1]}]
obstacles:
  - shape: mesh
    vertices: [[3, 0, 0], [4, 0, 0], [3, 1, 0], [3, 0, 1]]
    faces: [[1, 3, 2], [1, 2, 4], [1, 4, 3], [2, 3, 4]]
    motion: {origin: [{ramp: {initial: 0, rate: 0.5}}, 0, 0], rotation: 0.1, axis: [0, 0, 1]}
