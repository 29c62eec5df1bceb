#pragma once
/// The one progress line of regiontrack (a run's percent and ETA, a study's counts): one line
/// on a terminal redrawn in place, erased by Clear() before anything else is printed (the
/// verdict), silent when the stream is not a terminal.
#include <chrono>
#include <cstdio>
#include <string>
#include <string_view>

namespace rt {

class ProgressLine {
 public:
  /// Shows on `out` when `enabled` and `out` is a terminal (or `assume_terminal`: tests), at
  /// most once every `min_interval_seconds` (the first time one interval after construction)
  /// unless forced.
  explicit ProgressLine(bool enabled, double min_interval_seconds = 0.2, std::FILE* out = stderr,
                        bool assume_terminal = false);
  /// Clears the line.
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  bool enabled() const { return enabled_; }
  /// Whether a Show would draw now (enabled and the interval has passed): lets the caller
  /// skip formatting the text.
  bool Due() const;
  /// Redraws the line with `text` (one line, no newline) if Due() or `force`.
  void Show(std::string_view text, bool force = false);
  /// Erases the line if it is shown; the cursor is left at the start of the empty line.
  void Clear();
  /// Wall seconds since construction.
  double elapsed_seconds() const;

  /// What one redraw writes: return to the line's start, erase it, write `text`.
  static std::string Redraw(std::string_view text);
  /// What Clear() writes when the line is shown.
  static constexpr std::string_view kErase = "\r\033[K";

 private:
  using Clock = std::chrono::steady_clock;
  bool enabled_;
  double min_interval_;
  std::FILE* out_;
  bool shown_ = false;
  Clock::time_point start_, last_;
};

}  // namespace rt
