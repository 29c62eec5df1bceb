#pragma once
/// How core/ runs a loop over robots on several threads without creating any itself.
///
/// A ParallelFor runs body(begin, end) over contiguous chunks covering [0, n) and returns when
/// every chunk is done. core/ only uses it for loops whose iterations write disjoint per-robot
/// entries and read shared inputs, and it merges any reduction serially in index order, so the
/// results are bit-identical for every split and every thread count.
#include <functional>

namespace rt {

using ParallelFor = std::function<void(int n, const std::function<void(int begin, int end)>& body)>;

/// Runs the whole range on the calling thread.
inline void SerialFor(int n, const std::function<void(int, int)>& body) {
  if (n > 0) body(0, n);
}

}  // namespace rt
