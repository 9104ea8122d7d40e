// The simulator's LH link (see lh_link.hpp).
#include "lh_link.hpp"

#include <algorithm>

#include "run_summary.hpp"

namespace mrnav::sim {
namespace {

const char* message_kind(const LhMessage& m) {
  switch (m.index()) {
    case 0: return "assignment";
    case 1: return "task_done";
    case 2: return "deadlock";
    case 3: return "state";
  }
  return "?";
}

}  // namespace

LhLink::LhLink(const ScenarioParams& sc, const Rng& channel_rng, Recorder& recorder)
    : sc_(sc), recorder_(recorder), channel_(sc.channel, channel_rng), coordinator_id_(sc.robots) {
  channel_.reserve(static_cast<std::size_t>(4 * sc.robots + 16));
}

void LhLink::start(const map::StaticMap& prior, const map::StaticMap& goals_in, const AlignedBox<double, 3>& workspace,
                   const Rng& rng, lh::PlanObserver* observer, const std::vector<Eigen::Vector3d>& starts,
                   const Eigen::Vector3d& robot_size) {
  coordinator_ = std::make_unique<lh::Coordinator>(prior, goals_in, workspace, sc_.lh, rng);
  coordinator_->set_plan_observer(observer);
  robot_box_ = map::Box3::from_center_size(Eigen::Vector3d::Zero(), robot_size);
  for (int i = 0; i < sc_.robots; ++i) {
    if (!sc_.script.empty() && sc_.script[static_cast<std::size_t>(i)].start_s > 0) {
      waiting_.push_back(i);
      continue;
    }
    add_robot(i, starts[static_cast<std::size_t>(i)], 0);
  }
  std::stable_sort(waiting_.begin(), waiting_.end(), [&](int a, int b) {
    return sc_.script[static_cast<std::size_t>(a)].start_s < sc_.script[static_cast<std::size_t>(b)].start_s;
  });
}

void LhLink::add_robot(int i, const Eigen::Vector3d& at, TimeNs now) {
  out_.clear();
  coordinator_->add_robot(i, robot_box_, at, now, out_,
                          sc_.script.empty() ? nullptr : &sc_.script[static_cast<std::size_t>(i)].goals);
  send_assignments(now);
}

void LhLink::send(TimeNs now, int from, int to, LhMessage m) {
  const char* kind = message_kind(m);
  const SendFate fate = channel_.send(now, from, to, std::move(m));
  if (sc_.recorder.messages) recorder_.begin('M').add(now).add(kind).add(from).add(to).add(to_string(fate)).end();
}

void LhLink::send_assignments(TimeNs now) {
  for (auto& a : out_) send(now, coordinator_id_, a.robot, a);
  out_.clear();
}

void LhLink::send_reports(TimeNs now, int robot, const robot::TickOutput& out) {
  if (out.task_done) send(now, robot, coordinator_id_, *out.task_done);
  if (out.deadlock) {
    ++deadlock_reports_;
    recorder_.begin('P').add(now).add(robot).add("robot").add("deadlock_report")
        .add(static_cast<std::int64_t>(out.deadlock->task_id)).add(static_cast<std::int64_t>(out.deadlock->plan_id)).end();
    send(now, robot, coordinator_id_, *out.deadlock);
  }
  if (out.state_report) send(now, robot, coordinator_id_, *out.state_report);
}

void LhLink::fill(RunSummary& s) const {
  s.messages = message_counts(channel_.stats());
  s.lh.coordinator = coordinator_->stats();
  s.lh.deadlock_reports = deadlock_reports_;
}

}  // namespace mrnav::sim
