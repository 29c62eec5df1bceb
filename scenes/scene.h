#pragma once
/// A compiled scene: the immutable model of one simulation run (model versus data, as in
/// MuJoCo's mjModel). The loader (scene_loader.h) is the only code that knows YAML; everything
/// here is plain structs with SI units. Defaults live here, next to their field.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/controller.h"
#include "core/disturbance.h"
#include "core/types.h"

namespace rt {

/// One robot's true (unknown to the controller) physical parameters and initial state.
struct RobotSpec {
  Vec3 position = Vec3::Zero();  ///< initial position, m (z = 0 in 2D)
  Vec3 velocity = Vec3::Zero();  ///< initial velocity, m/s
  double radius = 0.1;           ///< sphere radius, m
  double mass = 1.0;             ///< true mass M_i, kg
  double damping = 1.0;          ///< true viscous damping eta_i, N s/m
};

struct PhysicsOptions {
  double gravity = 0.0;  ///< m/s^2 along -z, 3D only
  bool contacts = true;  ///< Bullet contact response between robots
};

struct MonitorOptions {
  int check_every = 1;    ///< FCL separation check every k steps
  double bounds = 1.0e3;  ///< a robot farther than this from the origin (m) diverged
};

/// How `regiontrack run --frames/--video` draws the run (the camera frames the whole run
/// automatically: robots' start and the region over time).
struct RenderOptions {
  std::string camera = "fixed";  ///< 3D: fixed | orbit (around the run) | follow (the region)
  double orbit_period = 30.0;    ///< s per revolution of the orbiting camera
  double trail_seconds = 3.0;    ///< s of fading trail behind each robot
};

struct OutputOptions {
  int record_every = 10;  ///< write timeseries/robots rows every k steps
};

struct Scene {
  std::string name = "scene";
  std::string source;              ///< file path (or "<string>") the scene came from
  int dim = 2;                     ///< 2 or 3
  double duration = 20.0;          ///< s
  double dt = 1.0e-3;              ///< s, control and physics step
  uint64_t seed = 1;               ///< drives every random draw of the scene
  double inside_tolerance = 0.05;  ///< m: "inside" means world distance to the region <= this

  std::vector<RobotSpec> robots;  ///< resolved: layout expanded, random parameters drawn
  ControllerModel
      controller;  ///< kind, region, motion, per-robot gains (gains.size() == robots.size())
  DisturbanceSpec disturbance;
  PhysicsOptions physics;
  MonitorOptions monitor;
  OutputOptions output;
  RenderOptions render;

  /// The scene as YAML with every default filled in and every random draw resolved (explicit
  /// robot list), so that loading it reproduces the run exactly.
  std::string resolved_yaml;

  int n_robots() const { return static_cast<int>(robots.size()); }
  long steps() const { return static_cast<long>(duration / dt + 0.5); }
};

}  // namespace rt
