// Child processes of the input fuzz test, each under a wall-time and a resident-memory bound:
// polled every few milliseconds (/proc/PID/statm) and killed past a bound, so that a hang or a
// blow-up fails its case instead of stalling the test or the machine.
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "input_fuzz.hpp"

namespace mrnav::fuzz {
namespace {

using Clock = std::chrono::steady_clock;

struct Running {
  std::size_t index = 0;
  pid_t pid = -1;
  Clock::time_point start;
  std::string stderr_path;
  Outcome outcome;
};

double resident_mb(pid_t pid) {
  std::ifstream statm("/proc/" + std::to_string(pid) + "/statm");
  long size = 0, resident = 0;
  if (!(statm >> size >> resident)) return 0.0;
  return static_cast<double>(resident) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

/// In the child: limits, no core files, stdin from /dev/null, stdout discarded, stderr to a file.
[[noreturn]] void exec_child(const Case& c, const Bounds& bounds, const std::string& stderr_path) {
  ::setpgid(0, 0);
  rlimit no_core{0, 0};
  ::setrlimit(RLIMIT_CORE, &no_core);
  if (bounds.address_space_mb > 0) {
    const auto bytes = static_cast<rlim_t>(bounds.address_space_mb * 1024.0 * 1024.0);
    rlimit as{bytes, bytes};
    ::setrlimit(RLIMIT_AS, &as);
  }
  const int null_fd = ::open("/dev/null", O_RDWR);
  const int err_fd = ::open(stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (null_fd < 0 || err_fd < 0) ::_exit(127);
  ::dup2(null_fd, 0);
  ::dup2(null_fd, 1);
  ::dup2(err_fd, 2);
  std::vector<char*> argv;
  for (const std::string& a : c.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  ::execv(argv[0], argv.data());
  ::_exit(127);
}

std::string read_head(const std::string& path, std::size_t limit) {
  std::ifstream f(path, std::ios::binary);
  std::string text(limit, '\0');
  f.read(text.data(), static_cast<std::streamsize>(limit));
  text.resize(static_cast<std::size_t>(f.gcount()));
  return text;
}

/// Polls one child: true when it has ended (its outcome filled in).
bool poll(Running& r, const Bounds& bounds) {
  int status = 0;
  rusage usage{};
  const pid_t got = ::wait4(r.pid, &status, WNOHANG, &usage);
  const double elapsed = std::chrono::duration<double>(Clock::now() - r.start).count();
  if (got == r.pid) {
    r.outcome.wall_s = elapsed;
    r.outcome.peak_rss_mb = std::max(r.outcome.peak_rss_mb, static_cast<double>(usage.ru_maxrss) / 1024.0);
    if (WIFEXITED(status)) r.outcome.exit_code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) r.outcome.signal = WTERMSIG(status);
    if (r.outcome.peak_rss_mb > bounds.memory_mb) r.outcome.over_memory = true;
    r.outcome.stderr_text = read_head(r.stderr_path, 64 * 1024);
    ::unlink(r.stderr_path.c_str());
    return true;
  }
  const double rss = resident_mb(r.pid);
  r.outcome.peak_rss_mb = std::max(r.outcome.peak_rss_mb, rss);
  const bool late = elapsed > bounds.time_s, big = rss > bounds.memory_mb;
  if (late || big) {
    r.outcome.timed_out = r.outcome.timed_out || late;
    r.outcome.over_memory = r.outcome.over_memory || big;
    ::kill(-r.pid, SIGKILL);  // its whole process group
  }
  return false;
}

}  // namespace

void run_cases(const std::vector<Case>& cases, int jobs, const Bounds& bounds, const std::string& scratch_dir,
               const std::function<void(std::size_t, const Outcome&)>& done) {
  std::vector<Running> running;
  std::size_t next = 0;
  while (next < cases.size() || !running.empty()) {
    while (next < cases.size() && static_cast<int>(running.size()) < std::max(1, jobs)) {
      Running r;
      r.index = next;
      r.stderr_path = scratch_dir + "/stderr." + std::to_string(next);
      r.start = Clock::now();
      r.pid = ::fork();
      if (r.pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
      if (r.pid == 0) exec_child(cases[next], bounds, r.stderr_path);
      running.push_back(r);
      ++next;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    for (std::size_t k = 0; k < running.size();) {
      if (poll(running[k], bounds)) {
        done(running[k].index, running[k].outcome);
        running.erase(running.begin() + static_cast<std::ptrdiff_t>(k));
      } else {
        ++k;
      }
    }
  }
}

}  // namespace mrnav::fuzz
