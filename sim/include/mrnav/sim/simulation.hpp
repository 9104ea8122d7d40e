// The simulator's loop (DESIGN §5): one process, one loop, fixed steps. Physics (ODE) every step,
// controller + SH every control period, LH on events over the lossy channel, dynamic obstacles
// stepped kinematically, ground-truth collisions with FCL, task bookkeeping, the event log.
// Deterministic: the same scenario and seed give a bit-identical event log (log_hash); the wall
// clock is read only to time the modules, never to decide anything.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mrnav/model/vehicle.hpp"
#include "mrnav/sim/metrics.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/summary.hpp"
#include "mrnav/sim/world.hpp"

namespace mrnav::sim {

/// Where a run writes its files.
struct RunOptions {
  std::string out_dir;   ///< directory for events.log (created if missing); empty: no files
  bool write_log = true; ///< write events.log into out_dir (the hash is computed either way)
  std::string mh_record_path;  ///< when set (and MH is on): write MH plan inputs to this file (mh/recording.hpp)
  int mh_record_every = 10;    ///< record every n-th plan of each robot, >= 1 ...
  int mh_record_first = 0;     ///< ... from its plan number mh_record_first on (0: its first plan), >= 0
  /// Threads for the robots' work in each control tick (sensing, MH, SH, control), >= 1. Any
  /// value gives the same event log; more than the robots are not used. Recording MH inputs uses 1.
  int threads = 1;
};

class Simulation {
 public:
  /// Builds the world, the robots and the coordinator. @throws mrnav::ConfigError or
  /// std::invalid_argument for a scenario that cannot be run, mrnav::ModuleUnavailable (an
  /// std::invalid_argument) for a module not in this build.
  explicit Simulation(const ScenarioParams& scenario, const RunOptions& options = {});
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// Steps until simulated time reaches min(t, end_time()). Reaching end_time() ends the run:
  /// the event log gets its closing records (finished() is then true).
  void run_until(TimeNs t);
  /// Steps to the end of the scenario. `on_progress(done_s, total_s)` is called about every
  /// simulated second (may be empty).
  template <class F>
  void run(F&& on_progress) {
    const TimeNs second = kNsPerSecond;
    while (now() < end_time()) {
      run_until(now() + second);
      on_progress(ns_to_seconds(now()), ns_to_seconds(end_time()));
    }
  }
  void run() {
    run([](double, double) {});
  }

  TimeNs now() const;
  /// The scenario's duration, or the instant every robot was at its goal once
  /// benchmark.stop_when_arrived has ended the run there.
  TimeNs end_time() const;
  /// The run reached end_time().
  bool finished() const;
  /// The metrics so far (wall time: time spent inside run_until).
  RunSummary summary() const;

  // ---- inspection (tests, examples) ----
  const ScenarioParams& scenario() const;
  const World& world() const;
  int num_robots() const;
  model::QuadState robot_state(int i) const;
  const TaskBook& task_book() const;
  /// Smallest clearance seen so far [m] (clipped at timing.clearance_cutoff_m).
  double min_clearance_m() const;
  std::string log_hash() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Peak resident set size of this process [MB] (from /proc/self/status; 0 if unknown).
double peak_rss_mb();
/// Current resident set size of this process [MB] (0 if unknown).
double current_rss_mb();
/// CPU time this process has used so far, all threads, user + system [s] (0 if unknown).
double process_cpu_s();

}  // namespace mrnav::sim
