#pragma once
/// Sample frames shared by the render tests and the render benchmark: 49 robots tracking a
/// moving, rotating, breathing region, with trails and the region's centre path, in 2D and 3D.
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "core/region.h"
#include "core/region_motion.h"
#include "render/frame.h"

namespace rt::sample {

/// The region's motion: drifting right along a gentle wave, turning, breathing.
inline RegionMotion Motion(int dim) {
  RegionMotion motion;
  motion.dim = dim;
  motion.origin[0] = TimeFunction::Ramp(-3.0, 0.6);
  motion.origin[1] = TimeFunction::Sinusoid(0.0, 1.2, 0.05, 0.0);
  motion.origin[2] = TimeFunction::Constant(dim == 3 ? 2.0 : 0.0);
  motion.rotation_angle = TimeFunction::Ramp(0.0, 0.06);
  motion.scale[0] = TimeFunction::Sinusoid(1.0, 0.1, 0.1, 0.0);
  motion.scale[1] = TimeFunction::Constant(1.0);
  motion.scale[2] = TimeFunction::Constant(1.0);
  motion.shear[0] = TimeFunction::Constant(0.15);
  return motion;
}

/// 2D: a rounded rectangle (superellipse, p = 4); 3D: an ellipsoid cut flat on top.
inline Region SampleRegion(int dim) {
  Region region;
  region.dim = dim;
  if (dim == 2) {
    region.rows.push_back(MakeSuperellipsoid(Vec3::Zero(), Vec3(3.0, 2.0, 1.0), 4.0));
  } else {
    region.rows.push_back(MakeEllipsoid(Vec3::Zero(), Vec3(3.0, 2.0, 1.5)));
    region.rows.push_back(MakeHalfSpace(Vec3::Zero(), Vec3::UnitZ(), 0.9));
  }
  return region;
}

/// 49 robots at t = `time`: each started on a ring around the start of the run and has
/// converged onto a 7 x 7 (x 1) lattice inside the region; a few are late or too close.
inline FrameDescription SampleFrame(int dim, int width, int height, double time = 12.0,
                                    int trail_points = 240) {
  const RegionMotion motion = Motion(dim);
  FrameDescription frame;
  frame.dim = dim;
  frame.width = width;
  frame.height = height;
  frame.time = time;
  frame.region = SampleRegion(dim);
  frame.region_frame = EvaluateMotion(motion, time);

  const int n = 49;
  auto lattice = [&](int i) {
    const int row = i / 7, col = i % 7;
    const double u = -1.0 + col / 3.0, v = -1.0 + row / 3.0;
    return Vec3(2.0 * u, 1.3 * v, dim == 3 ? 0.35 * std::sin(1.7 * i) : 0.0);
  };
  auto start = [&](int i) {
    const double a = 2.0 * std::numbers::pi * i / n;
    return Vec3(-3.0 + 6.5 * std::cos(a), 4.5 * std::sin(a), dim == 3 ? 0.3 + 0.1 * (i % 5) : 0.0);
  };
  // the robot's path: from its start towards its lattice point in the moving region, with a
  // lag that shrinks over time (so early trail points swing wide)
  auto position = [&](int i, double t) {
    const RegionFrame f = EvaluateMotion(motion, t);
    const Vec3 goal = f.A_bar * lattice(i) + f.origin;
    const double lag = std::exp(-t / (2.0 + 0.05 * i));
    const Vec3 swirl(std::sin(0.9 * t + i), std::cos(0.7 * t + 2 * i), 0.0);
    Vec3 p = lag * start(i) + (1.0 - lag) * goal + 0.8 * lag * (1.0 - lag) * swirl;
    ProjectToDim(dim, p);
    return p;
  };
  WorldBox box;
  for (int i = 0; i < n; ++i) {
    FrameRobot robot;
    robot.radius = 0.15;
    std::vector<Vec3> trail;
    for (int k = 0; k < trail_points; ++k) {
      const double t = time * k / (trail_points - 1);
      trail.push_back(position(i, t));
    }
    // a few robots are still on their way, two are too close to a neighbour
    if (i == 6 || i == 42 || i == 48) {
      robot.position = position(i, 0.55 * time);
      trail.resize(static_cast<size_t>(0.55 * trail_points));
    } else {
      robot.position = trail.back();
    }
    robot.state = MaxRowValue(frame.region, frame.region_frame.A *
                                                (robot.position - frame.region_frame.origin)) <= 0.0
                      ? FrameRobot::State::kInside
                      : FrameRobot::State::kOutside;
    if (i == 24 || i == 25) robot.state = FrameRobot::State::kTooClose;
    frame.robots.push_back(robot);
    frame.trails.push_back(trail);
  }
  for (int k = 0; k < trail_points; ++k) {
    const double t = time * k / (trail_points - 1);
    frame.centre_path.push_back(EvaluateMotion(motion, t).origin);
  }
  // frame the whole run: every trail, the region at its start and at the end
  for (const auto& trail : frame.trails)
    for (const Vec3& p : trail) box.Extend(p);
  for (double t : {0.0, 0.5 * time, time})
    box.Extend(RegionWorldBox(frame.region, EvaluateMotion(motion, t)));
  frame.camera = FitCamera(dim, box, width, height);
  int inside = 0;
  for (const FrameRobot& r : frame.robots) inside += r.state == FrameRobot::State::kInside;
  char hud[160];
  std::snprintf(hud, sizeof hud,
                "t = %.2f s   controller: proposed   max |tau| = %.2f N   inside %d/%d   "
                "min sep %.3f m",
                time, 3.87, inside, n, 0.212);
  frame.hud = hud;
  return frame;
}

}  // namespace rt::sample
