#pragma once
/// Static checks and a description of a scene, for `regiontrack validate` and before a run.
#include <string>
#include <vector>

#include "scenes/scene.h"

namespace rt {

/// Warnings about numerical soundness at t = 0: the largest reference speed in T space times
/// dt against the barrier band R - r (a robot that moves a sizeable fraction of it in one step
/// can jump the collision potential), the adaptation step ratio k_theta |Y|^2 dt^2 / M, and
/// with obstacles the barrier's stiffness M_hat |eig(Abar^T J Abar)| dt / M at the robots' start
/// clearances in the region's frame at t = 0 and bounded over the run (RegionBarrierStiffnessRatio,
/// core/obstacle_field.h); a moving obstacle that travels farther in one step than its own
/// smallest size or the robots' radius (it can tunnel through robots); and saturation:
/// freeze_adaptation without any robots.max_force (it never acts).
std::vector<std::string> SceneWarnings(const Scene& scene);

/// A human description of what the scene simulates.
std::string DescribeScene(const Scene& scene);

}  // namespace rt
