#pragma once
/// One off-screen frame of a simulation's current state (Python's rt.render_frame): the same
/// look as `regiontrack run --frames` (camera fitted to the whole run, robots coloured by
/// state, heads-up line), without trails.
#include "app/sim/simulation.h"
#include "render/image.h"

namespace rt {

/// Renders x(time()) and the region at time(). Throws std::runtime_error (no OSMesa) or
/// std::invalid_argument (size below 16x16).
Image RenderSnapshot(const Simulation& sim, int width, int height);

}  // namespace rt
