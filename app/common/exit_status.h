#pragma once
/// The one table of exit statuses of every `regiontrack` command (docs/reference/cli.md).
namespace rt {

inline constexpr int kExitOk = 0;     ///< done (a run's verdict, success or not, is in its summary)
inline constexpr int kExitError = 1;  ///< an I/O or internal error
inline constexpr int kExitBadInput = 2;  ///< bad scene, study or command line; nothing written
inline constexpr int kExitStopped = 3;   ///< the run stopped early (divergence, NaN, safety stop)

}  // namespace rt
