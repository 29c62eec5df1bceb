# A mesh file that is a device, and one that does not exist: refused without reading.
name: mesh_device
dim: 3
duration: 0.01
robots:
  layout: {type: list, positions: [[0, 0, 0], [1, 0, 0]]}
region:
  rows: [{shape: ellipsoid, semi_axes: [2, 1, 1]}]
obstacles:
  - {shape: mesh, file: /dev/zero}
  - {shape: mesh, file: "no/such/\x01mesh.obj"}
