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

}  // namespace recount_detail

/// Recounts `path`. @throws std::runtime_error for a log it cannot read.
inline Recount recount_log(const std::string& path) {
  using namespace recount_detail;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  Recount r;
  double min_s = 60, factor = 3;
  std::vector<Robot> robots;
  std::set<Key> open;  // episodes in progress
  double last_t = 0;
  std::string line;
  auto end_task = [&](Robot& rb, double t, bool reached, bool abandoned) {
    if (rb.task.collided) ++r.collided;
    else if (reached) ++r.completed;
    else if (abandoned) ++r.abandoned;
    rb.has_task = false;
    rb.idle_since_s = t;
    ++rb.ended;
  };
  while (std::getline(in, line)) {
    std::istringstream w(line);
    std::string tag;
    w >> tag;
    if (tag == "#") {
      std::string key;
      w >> key;
      if (key == "robots") {
        w >> r.robots;
        robots.assign(static_cast<std::size_t>(r.robots), Robot{});
      } else if (key == "tasks") {
        double tol = 0;
        w >> tol >> min_s >> factor;
      } else if (key == "task_limits") {
        for (auto& rb : robots) w >> rb.limit;
      }
      continue;
    }
    long long t = 0;
    int robot = 0;
    if (tag == "T") {
      long long id = 0;
      std::string what;
      w >> t >> robot >> id >> what;
      Robot& rb = robots.at(static_cast<std::size_t>(robot));
      if (what == "assigned") {
        double gx, gy, gz;
        long long start = 0;
        Task task;
        w >> gx >> gy >> gz >> start >> task.desired_s;
        task.start_s = ns(start);
        if (rb.has_task) end_task(rb, ns(t), false, true);  // replaced before arrival
        // An episode already running counts for the new task.
        for (const Key& k : open) task.collided |= std::get<0>(k) == robot;
        rb.task = task;
        rb.has_task = true;
      } else if (what == "reached") {
        if (rb.has_task) end_task(rb, ns(t), true, false);
      } else if (what == "abandoned") {
        ++r.abandoned_lines;
      }
    } else if (tag == "C") {
      std::string kind;
      long long other = 0;
      w >> t >> robot >> kind >> other;
      Robot& rb = robots.at(static_cast<std::size_t>(robot));
      open.insert({robot, kind, other});
      if (rb.has_task) rb.task.collided = true;
      else ++r.outside_tasks;
      if (kind != "teammate" || robot < other) {
        ++r.episodes[kind];
        ++r.episodes_total;
      }
    } else if (tag == "X") {
      std::string kind;
      long long other = 0;
      w >> t >> robot >> kind >> other;
      open.erase({robot, kind, other});
    } else if (tag == "E") {
      w >> t;
      r.finished = true;
    } else {
      w >> t;
    }
    last_t = std::max(last_t, ns(t));
  }
  r.end_s = last_t;
  for (const Robot& rb : robots) {
    if (rb.has_task) {
      if (rb.task.collided) {
        ++r.collided;
        ++r.collided_unfinished;
      } else {
        ++r.unfinished;
      }
      if (r.end_s - rb.task.start_s > std::max(min_s, factor * rb.task.desired_s)) ++r.deadlocked;
    } else if (rb.limit < 0 || rb.ended < rb.limit) {
      if (r.end_s - rb.idle_since_s > min_s) {
        ++r.deadlocked;
        ++r.starved;
      }
    }
  }
  r.tasks = r.completed + r.collided + r.abandoned;
  return r;
}

}  // namespace mrnav::test
