// A small process pool for the experiment commands: fork/exec at most N children at once, reap them
// in completion order, forward SIGINT/SIGTERM/SIGHUP to the children (PR_SET_PDEATHSIG as a backstop),
// so an interrupted study leaves no orphan writing into its run directories.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <climits>
#include <cstring>
#include <map>
#include <stdexcept>

#include "ablation_common.hpp"

namespace mrnav::cli::ablation {

namespace {

constexpr int kMaxChildren = 1024;
// Read by the signal handler: the running children (0 = free slot) and the signal received.
volatile pid_t g_children[kMaxChildren];
volatile sig_atomic_t g_signal = 0;

extern "C" void forward_signal(int sig) {
  g_signal = sig;
  for (int i = 0; i < kMaxChildren; ++i) {
    const pid_t p = g_children[i];
    if (p > 0) kill(p, SIGTERM);
  }
}

struct SignalGuard {
  static constexpr int kSignals[3] = {SIGINT, SIGTERM, SIGHUP};
  struct sigaction old[3];
  SignalGuard() {
    g_signal = 0;
    for (int i = 0; i < kMaxChildren; ++i) g_children[i] = 0;
    struct sigaction sa;
    std::memset(&sa, 0, sizeof sa);
    sa.sa_handler = forward_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;  // no SA_RESTART: waitpid returns EINTR
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &sa, &old[i]);
  }
  ~SignalGuard() {
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &old[i], nullptr);
  }
};

sigset_t blocked_set() {
  sigset_t s;
  sigemptyset(&s);
  sigaddset(&s, SIGINT);
  sigaddset(&s, SIGTERM);
  sigaddset(&s, SIGHUP);
  return s;
}

}  // namespace

std::string self_exe() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw std::runtime_error("cannot resolve /proc/self/exe");
  buf[n] = '\0';
  return buf;
}

int run_pool(const std::vector<Job>& jobs, int max_parallel,
             const std::function<void(std::size_t, const JobResult&)>& on_done) {
  using Clock = std::chrono::steady_clock;
  if (max_parallel < 1) max_parallel = 1;
  if (max_parallel > kMaxChildren) max_parallel = kMaxChildren;
  SignalGuard guard;
  const sigset_t block = blocked_set();
  const pid_t parent = getpid();

  struct Running {
    std::size_t index;
    int slot;
    Clock::time_point start;
  };
  std::map<pid_t, Running> running;
  std::size_t next = 0;

  while (true) {
    while (g_signal == 0 && static_cast<int>(running.size()) < max_parallel && next < jobs.size()) {
      const std::size_t index = next++;
      const Job& job = jobs[index];
      std::vector<char*> argv;
      for (const auto& a : job.argv) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      int slot = 0;
      while (g_children[slot] != 0) ++slot;

      sigset_t old;
      sigprocmask(SIG_BLOCK, &block, &old);  // the handler sees every child we start
      const pid_t pid = fork();
      if (pid == 0) {
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent) _exit(127);
        struct sigaction dfl;
        std::memset(&dfl, 0, sizeof dfl);
        dfl.sa_handler = SIG_DFL;
        sigaction(SIGINT, &dfl, nullptr);
        sigaction(SIGTERM, &dfl, nullptr);
        sigaction(SIGHUP, &dfl, nullptr);
        sigprocmask(SIG_SETMASK, &old, nullptr);
        const int null_fd = open("/dev/null", O_RDWR);
        const int err_fd = open(job.stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (null_fd >= 0) {
          dup2(null_fd, 0);
          dup2(null_fd, 1);
        }
        if (err_fd >= 0) dup2(err_fd, 2);
        execv(job.path.empty() ? argv[0] : job.path.c_str(), argv.data());
        const char* msg = "mrnav: cannot execute the run: ";
        (void)!write(2, msg, std::strlen(msg));
        (void)!write(2, std::strerror(errno), std::strlen(std::strerror(errno)));
        (void)!write(2, "\n", 1);
        _exit(127);
      }
      if (pid > 0) {
        g_children[slot] = pid;
        running[pid] = {index, slot, Clock::now()};
      }
      sigprocmask(SIG_SETMASK, &old, nullptr);
      if (pid < 0) {
        JobResult r;
        r.spawn_failed = true;
        on_done(index, r);
      }
    }
    if (running.empty()) break;

    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;  // ECHILD: nothing left (should not happen with a non-empty `running`)
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    JobResult r;
    r.wall_s = std::chrono::duration<double>(Clock::now() - it->second.start).count();
    if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
    else if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
    r.interrupted = g_signal != 0;
    const std::size_t index = it->second.index;
    sigset_t old;
    sigprocmask(SIG_BLOCK, &block, &old);
    g_children[it->second.slot] = 0;
    running.erase(it);
    sigprocmask(SIG_SETMASK, &old, nullptr);
    on_done(index, r);
  }
  return g_signal;
}

}  // namespace mrnav::cli::ablation
