#pragma once
/// Bounds of the values a user gives both the command line and the Python module (README,
/// "Reliability"): each is checked before anything is allocated or started.
#include <algorithm>
#include <thread>

namespace rt {

/// Pixels per side of a frame (`run --frames/--video --size`, Python's render_frame).
inline constexpr int kMinFrameSide = 16, kMaxFrameSide = 8192;

/// Threads of one process (`batch --jobs`, Python's Simulation(threads=) and
/// run_study(jobs=)) at most this many times the cores.
inline constexpr int kThreadsPerCore = 4;

/// The cores of this machine (at least 1).
inline int Cores() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

/// The most threads one process may ask for: kThreadsPerCore x Cores().
inline int MaxThreads() { return kThreadsPerCore * Cores(); }

}  // namespace rt
