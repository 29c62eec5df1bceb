#include "app/common/progress_line.h"

#include <unistd.h>

namespace rt {

ProgressLine::ProgressLine(bool enabled, double min_interval_seconds, std::FILE* out,
                           bool assume_terminal)
    : enabled_(enabled && out && (assume_terminal || ::isatty(::fileno(out)))),
      min_interval_(min_interval_seconds),
      out_(out) {
  start_ = last_ = Clock::now();  // the first line after one interval
}

ProgressLine::~ProgressLine() { Clear(); }

bool ProgressLine::Due() const {
  return enabled_ && std::chrono::duration<double>(Clock::now() - last_).count() >= min_interval_;
}

void ProgressLine::Show(std::string_view text, bool force) {
  if (!enabled_ || (!force && !Due())) return;
  last_ = Clock::now();
  const std::string line = Redraw(text);
  std::fwrite(line.data(), 1, line.size(), out_);
  std::fflush(out_);
  shown_ = true;
}

void ProgressLine::Clear() {
  if (!shown_) return;
  std::fwrite(kErase.data(), 1, kErase.size(), out_);
  std::fflush(out_);
  shown_ = false;
}

double ProgressLine::elapsed_seconds() const {
  return std::chrono::duration<double>(Clock::now() - start_).count();
}

std::string ProgressLine::Redraw(std::string_view text) {
  std::string line(kErase);
  line += text;
  return line;
}

}  // namespace rt
