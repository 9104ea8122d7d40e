// Progress line with ETA (see progress.hpp).
#include "mrnav/sim/progress.hpp"

#include <unistd.h>

namespace mrnav::sim {

ProgressReporter::ProgressReporter(std::string label, bool enabled, double delay_s, double interval_s)
    : label_(std::move(label)), enabled_(enabled), delay_s_(delay_s), interval_s_(interval_s),
      start_(Clock::now()), last_(start_) {}

double ProgressReporter::elapsed_s() const {
  return std::chrono::duration<double>(Clock::now() - start_).count();
}

void ProgressReporter::update(double done, double total) {
  if (!enabled_) return;
  const auto now = Clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  if (elapsed < delay_s_ || std::chrono::duration<double>(now - last_).count() < interval_s_) return;
  last_ = now;
  const double frac = total > 0 ? done / total : 1.0;
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  const double eta = rate > 0 ? (total - done) / rate : 0.0;
  const bool tty = isatty(fileno(stderr));
  std::fprintf(stderr, "%s%s %5.1f%%  sim %.0f/%.0f s  %.1fx real time  elapsed %.0f s  ETA %.0f s%s",
               tty ? "\r" : "", label_.c_str(), 100.0 * frac, done, total, rate, elapsed, eta,
               tty ? "\033[K" : "\n");
  std::fflush(stderr);
  printed_ = true;
}

void ProgressReporter::finish() {
  if (printed_ && isatty(fileno(stderr))) std::fprintf(stderr, "\n");
  printed_ = false;
}

}  // namespace mrnav::sim
