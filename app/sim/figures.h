#pragma once
/// Helpers that the closed loop (simulation.cpp) and its tally (run_tally.cpp) share; app/sim
/// only.
#include <string>

#include "scenes/scene.h"

namespace rt::sim_detail {

/// A figure in a stop reason or warning: 6 significant digits.
std::string FormatFigure(double value);
/// The smallest safe distance r over the robots, T units.
double MinSafeDistance(const Scene& scene);

}  // namespace rt::sim_detail
