// An independent recount of a run's task, collision and deadlock metrics from its events.log
// alone (the definitions of DESIGN §5), written apart from the simulator's own bookkeeping so that
// the tests can hold summary.json against it. It reads the header lines "# robots", "# tasks"
// and "# task_limits" and the T, C, X and E records; everything else is skipped.
#pragma once

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

namespace mrnav::test {

struct Recount {
  int robots = 0;
  int tasks = 0, completed = 0, collided = 0, abandoned = 0, unfinished = 0, collided_unfinished = 0;
  std::map<std::string, int> episodes;  ///< by kind; a teammate contact once per pair
  int episodes_total = 0;
  int outside_tasks = 0;
  int deadlocked = 0, starved = 0;
  int abandoned_lines = 0;  ///< "T ... abandoned" records (one per abandoned task, collided or not)
  bool finished = false;    ///< the log ends with an E record
  double end_s = 0;
};

namespace recount_detail {

struct Task {
  double start_s = 0, desired_s = 0;
  bool collided = false;
};

struct Robot {
  bool has_task = false;
  Task task;
  double idle_since_s = 0;
  int ended = 0;
  int limit = -1;
};

using Key = std::tuple<int, std::string, long long>;  // robot, kind, other

inline double ns(long long t) { return static_cast<double>(t) * 1e-9; }

/// The fields of a C or X record that the recount reads: t robot kind other.
struct EpisodeRecord {
  long long t = 0, other = 0;
  int robot = 0;
  std::string kind;
};

inline EpisodeRecord read_episode(std::istringstream& w) {
  EpisodeRecord e;
  w >> e.t >> e.robot >> e.kind >> e.other;
  return e;
}

/// The recount while the log is read: one step per record kind, then the robots at the end.
class Recounter {
 public:
  void read_line(const std::string& line) {
    std::istringstream w(line);
    std::string tag;
    w >> tag;
    if (tag == "#") {
      header(w);
      return;
    }
    long long t = 0;
    if (tag == "T") {
      t = task(w);
    } else if (tag == "C") {
      t = episode_begins(w);
    } else if (tag == "X") {
      t = episode_ends(w);
    } else {
      w >> t;
      if (tag == "E") r_.finished = true;
    }
    last_t_ = std::max(last_t_, ns(t));
  }

  Recount finish() {
    r_.end_s = last_t_;
    for (const Robot& rb : robots_) count_at_end(rb);
    r_.tasks = r_.completed + r_.collided + r_.abandoned;
    return r_;
  }

 private:
  void header(std::istringstream& w) {
    std::string key;
    w >> key;
    if (key == "robots") {
      w >> r_.robots;
      robots_.assign(static_cast<std::size_t>(r_.robots), Robot{});
    } else if (key == "tasks") {
      double tol = 0;
      w >> tol >> min_s_ >> factor_;
    } else if (key == "task_limits") {
      for (auto& rb : robots_) w >> rb.limit;
    }
  }

  long long task(std::istringstream& w) {
    long long t = 0, id = 0;
    int robot = 0;
    std::string what;
    w >> t >> robot >> id >> what;
    Robot& rb = robots_.at(static_cast<std::size_t>(robot));
    if (what == "assigned") {
      assign(w, rb, robot, ns(t));
    } else if (what == "reached") {
      if (rb.has_task) end_task(rb, ns(t), true, false);
    } else if (what == "abandoned") {
      ++r_.abandoned_lines;
    }
    return t;
  }

  void assign(std::istringstream& w, Robot& rb, int robot, double t_s) {
    double gx, gy, gz;
    long long start = 0;
    Task task;
    w >> gx >> gy >> gz >> start >> task.desired_s;
    task.start_s = ns(start);
    if (rb.has_task) end_task(rb, t_s, false, true);  // replaced before arrival
    // An episode already running counts for the new task.
    for (const Key& k : open_) task.collided |= std::get<0>(k) == robot;
    rb.task = task;
    rb.has_task = true;
  }

  void end_task(Robot& rb, double t_s, bool reached, bool abandoned) {
    if (rb.task.collided) ++r_.collided;
    else if (reached) ++r_.completed;
    else if (abandoned) ++r_.abandoned;
    rb.has_task = false;
    rb.idle_since_s = t_s;
    ++rb.ended;
  }

  long long episode_begins(std::istringstream& w) {
    const EpisodeRecord e = read_episode(w);
    Robot& rb = robots_.at(static_cast<std::size_t>(e.robot));
    open_.insert({e.robot, e.kind, e.other});
    if (rb.has_task) rb.task.collided = true;
    else ++r_.outside_tasks;
    if (e.kind != "teammate" || e.robot < e.other) {
      ++r_.episodes[e.kind];
      ++r_.episodes_total;
    }
    return e.t;
  }

  long long episode_ends(std::istringstream& w) {
    const EpisodeRecord e = read_episode(w);
    open_.erase({e.robot, e.kind, e.other});
    return e.t;
  }

  /// A robot's task still running at the end, and whether it is deadlocked or starved.
  void count_at_end(const Robot& rb) {
    if (rb.has_task) {
      if (rb.task.collided) {
        ++r_.collided;
        ++r_.collided_unfinished;
      } else {
        ++r_.unfinished;
      }
      if (r_.end_s - rb.task.start_s > std::max(min_s_, factor_ * rb.task.desired_s)) ++r_.deadlocked;
    } else if (rb.limit < 0 || rb.ended < rb.limit) {
      if (r_.end_s - rb.idle_since_s > min_s_) {
        ++r_.deadlocked;
        ++r_.starved;
      }
    }
  }

  Recount r_;
  double min_s_ = 60, factor_ = 3;  // the deadlock thresholds of the "# tasks" line
  std::vector<Robot> robots_;
  std::set<Key> open_;  // episodes in progress
  double last_t_ = 0;
};

}  // namespace recount_detail

/// Recounts `path`. @throws std::runtime_error for a log it cannot read.
inline Recount recount_log(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  recount_detail::Recounter recounter;
  std::string line;
  while (std::getline(in, line)) recounter.read_line(line);
  return recounter.finish();
}

}  // namespace mrnav::test
