// The simulator's LH link (DESIGN §1, docs/architecture.md steps 2-3): the coordinator, the lossy
// channel between it and the robots, and the protocol's messages over it. Robots report arrival,
// deadlocks and their state; the coordinator answers with task assignments, which reach the
// robots when the channel delivers them. Scripted robots with a later start join the coordinator
// at their start time.
#pragma once

#include <memory>
#include <variant>
#include <vector>

#include "mrnav/comm/messages.hpp"
#include "mrnav/lh/coordinator.hpp"
#include "mrnav/map/static_map.hpp"
#include "mrnav/robot/tick.hpp"
#include "mrnav/sim/channel.hpp"
#include "mrnav/sim/recorder.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/summary.hpp"

namespace mrnav::sim {

using LhMessage = std::variant<comm::TaskAssignment, comm::TaskDone, comm::DeadlockReport, comm::StateReport>;

class LhLink {
 public:
  /// The channel draws from `channel_rng`; M records go to `recorder` (which must outlive this
  /// object) when the scenario records messages.
  LhLink(const ScenarioParams& sc, const Rng& channel_rng, Recorder& recorder);

  /// The coordinator on LH's prior map, drawing goals free in `goals_in` (both must outlive this
  /// object). The robots without a later scripted start join it now, at their starts, in robot
  /// order: their first assignments are sent.
  void start(const map::StaticMap& prior, const map::StaticMap& goals_in, const AlignedBox<double, 3>& workspace,
             const Rng& rng, lh::PlanObserver* observer, const std::vector<Eigen::Vector3d>& starts,
             const Eigen::Vector3d& robot_size);
  /// Scripted robots whose start time has come join the coordinator from `position(i)`.
  template <class Position>
  void start_waiting(TimeNs now, Position&& position);
  bool has_waiting() const { return !waiting_.empty(); }

  /// Robot `robot`'s reports of its tick, in the order they go out. A deadlock report also gets a
  /// P record.
  void send_reports(TimeNs now, int robot, const robot::TickOutput& out);
  /// The messages due by `now`: the coordinator handles those to it (its answers are sent), and
  /// each assignment to a robot is handed to `on_assignment(robot, assignment)`.
  template <class OnAssignment>
  void deliver(TimeNs now, OnAssignment&& on_assignment);

  /// lh and messages of `s`.
  void fill(RunSummary& s) const;

 private:
  void send(TimeNs now, int from, int to, LhMessage m);
  void send_assignments(TimeNs now);
  void add_robot(int i, const Eigen::Vector3d& at, TimeNs now);

  const ScenarioParams& sc_;
  Recorder& recorder_;
  Channel<LhMessage> channel_;
  std::unique_ptr<lh::Coordinator> coordinator_;
  int coordinator_id_;  ///< the coordinator's address on the channel
  map::Box3 robot_box_ = map::Box3::empty();
  std::vector<int> waiting_;  ///< robots whose script start_s has not come yet, by start time
  std::vector<comm::TaskAssignment> out_;  ///< the coordinator's answers to one event
  std::uint64_t deadlock_reports_ = 0;
};

template <class Position>
void LhLink::start_waiting(TimeNs now, Position&& position) {
  std::size_t started = 0;
  for (; started < waiting_.size(); ++started) {
    const int i = waiting_[started];
    if (seconds_to_ns(sc_.script[static_cast<std::size_t>(i)].start_s) > now) break;
    add_robot(i, position(i), now);
  }
  waiting_.erase(waiting_.begin(), waiting_.begin() + static_cast<std::ptrdiff_t>(started));
}

template <class OnAssignment>
void LhLink::deliver(TimeNs now, OnAssignment&& on_assignment) {
  while (auto e = channel_.pop_due(now)) {
    if (e->to == coordinator_id_) {
      out_.clear();
      std::visit(
          [&](const auto& m) {
            using M = std::decay_t<decltype(m)>;
            if constexpr (!std::is_same_v<M, comm::TaskAssignment>) coordinator_->handle(m, now, out_);
          },
          e->message);
      send_assignments(now);
    } else if (const auto* a = std::get_if<comm::TaskAssignment>(&e->message)) {
      on_assignment(e->to, *a);
    }
  }
}

}  // namespace mrnav::sim
