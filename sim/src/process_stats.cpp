// The process's CPU time and memory, from getrusage and /proc/self/status (see simulation.hpp).
#include <fstream>
#include <sstream>
#include <string>

#include <sys/resource.h>

#include "mrnav/sim/simulation.hpp"

namespace mrnav::sim {

double process_cpu_s() {
  struct rusage ru {};
  if (getrusage(RUSAGE_SELF, &ru) != 0) return 0.0;
  auto sec = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return sec(ru.ru_utime) + sec(ru.ru_stime);
}

namespace {

/// A "Key:   N kB" line of /proc/self/status in MB (0 if absent).
double proc_status_mb(const std::string& key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind(key, 0) == 0) {
      std::istringstream is(line.substr(key.size()));
      double kb = 0;
      is >> kb;
      return kb / 1024.0;
    }
  }
  return 0.0;
}

}  // namespace

double peak_rss_mb() { return proc_status_mb("VmHWM:"); }
double current_rss_mb() { return proc_status_mb("VmRSS:"); }

}  // namespace mrnav::sim
