#pragma once
/// One off-screen frame of a simulation's current state (Python's rt.render_frame): the same
/// look as `regiontrack run --frames` (camera fitted to the whole run, robots coloured by
/// state, heads-up line), without trails.
#include <cstdint>

#include "app/sim/simulation.h"
#include "render/image.h"

namespace rt {

/// Throws std::invalid_argument unless each side is in [kMinFrameSide, kMaxFrameSide] pixels
/// (the command line's --size bound, app/common/option_bounds.h).
void CheckFrameSize(int64_t width, int64_t height);

/// Renders x(time()) and the region at time(). Throws std::runtime_error (no OSMesa) or
/// std::invalid_argument (a size CheckFrameSize refuses, before anything is allocated).
Image RenderSnapshot(const Simulation& sim, int width, int height);

}  // namespace rt
