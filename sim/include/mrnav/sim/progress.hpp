// Progress line with an ETA on stderr for long runs (wall clock is read here, outside the
// simulation loop, and never influences results).
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace mrnav::sim {

class ProgressReporter {
 public:
  /// `label` is printed before the figures; nothing is printed before `delay_s` wall seconds
  /// have passed (short runs stay quiet), then at most every `interval_s`.
  explicit ProgressReporter(std::string label, bool enabled = true, double delay_s = 2.0, double interval_s = 1.0);
  /// Reports `done` of `total` simulated seconds.
  void update(double done, double total);
  /// Ends the progress line (if one was printed).
  void finish();
  double elapsed_s() const;

 private:
  using Clock = std::chrono::steady_clock;
  std::string label_;
  bool enabled_;
  double delay_s_, interval_s_;
  Clock::time_point start_, last_;
  bool printed_ = false;
};

}  // namespace mrnav::sim
