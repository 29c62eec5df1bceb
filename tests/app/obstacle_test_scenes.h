#pragma once
/// Obstacle scenes shared by the allocation and determinism tests: robots within the barrier's
/// reach from the first step, so that the controller's obstacle terms and the FCL obstacle
/// monitor measure pairs at every step.
#include <string>

namespace rt::test {

/// A small barrier gain: the robots start within its reach and stay nearly still (with k = 0.5
/// a robot starting 0.5 m from an obstacle is pushed at ~60 N), so a step is measured with the
/// same candidate pairs throughout and no robot pair appears (whose first appearance would
/// grow core's neighbour lists once).
inline constexpr const char* kObstacleGains =
    "controller: {k_g: 8.0, alpha: 2.0, k_p: 0.5, R: 0.5, r: 0.25, k_s: 10.0, k_theta: 0.05,\n"
    "             obstacle: {k: 0.001, R: 0.6, r: 0.25}}\n";

/// 3 x 3 x 3 robots at spacing 1.2, each obstacle about 0.5 m from the nearest robot: the rock
/// of gate3d (meshes/rock.obj) on either side, one static, one drifting and tumbling about x,
/// and a sphere, a box and a capsule. Load it with a source name in scenes/ (the mesh path is
/// relative to it).
inline std::string Obstacles3dScene(const std::string& name, double duration) {
  return "name: " + name + "\ndim: 3\nduration: " + std::to_string(duration) +
         "\ndt: 0.001\nrobots:\n"
         "  layout: {type: grid, counts: [3, 3, 3], spacing: 1.2, center: [0.0, 0.0, 0.0]}\n"
         "  radius: 0.1\n  mass: 1.5\n  damping: 1.0\n"
         "region:\n  rows: [{shape: ellipsoid, semi_axes: [4.0, 4.0, 4.0]}]\n"
         "obstacles:\n"
         "  - shape: mesh\n    file: meshes/rock.obj\n"
         "    motion: {origin: [2.4, {ramp: {initial: 0.0, rate: 0.05}}, 0.0],\n"
         "             rotation: {ramp: {initial: 0.0, rate: 0.1}}, axis: [1.0, 0.0, 0.0]}\n"
         "  - shape: mesh\n    file: meshes/rock.obj\n"
         "    motion: {origin: [-2.4, 0.0, 0.0]}\n"
         "  - {shape: sphere, center: [0.0, 2.4, 0.0], radius: 0.6}\n"
         "  - {shape: box, center: [0.0, -2.3, 0.0], half_extents: [0.5, 0.5, 0.5]}\n"
         "  - {shape: capsule, from: [-0.5, 0.0, 2.1], to: [0.5, 0.0, 2.1], radius: 0.3}\n" +
         std::string(kObstacleGains);
}

}  // namespace rt::test
