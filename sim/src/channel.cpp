// Fates of messages on the simulated channel: per-link random streams, outage windows, delay
// distributions and the counters (design brief §5, "Communication").
#include "mrnav/sim/channel.hpp"

#include <cmath>
#include <limits>
#include <string>

namespace mrnav::sim {

namespace {

/// Seconds -> nanoseconds, saturating at the largest representable time (for end_s = .inf).
TimeNs to_ns_saturated(double s) {
  constexpr double kMaxS = 9.0e9;  // ~285 years, well inside int64 nanoseconds
  if (!(s < kMaxS)) return std::numeric_limits<TimeNs>::max();
  return seconds_to_ns(s);
}

std::string fmt(double x) { return fields::format_number(x); }

}  // namespace

const EnumNames<DelayDistribution>& delay_distribution_names() {
  static const EnumNames<DelayDistribution> names = enum_names<DelayDistribution>(
      {{DelayDistribution::Uniform, "uniform"}, {DelayDistribution::Exponential, "exponential"}});
  return names;
}

const char* to_string(SendFate fate) {
  switch (fate) {
    case SendFate::Queued: return "queued";
    case SendFate::Dropped: return "dropped";
    case SendFate::Outage: return "outage";
  }
  return "unknown";
}

void OutageWindow::validate() const {
  if (!(end_s >= start_s))
    throw std::invalid_argument("end_s (" + fmt(end_s) + ") must be >= start_s (" +
                                fmt(start_s) + ")");
}

void ChannelParams::validate() const {
  if (!(delay_max_s >= delay_min_s))
    throw std::invalid_argument("delay_max_s (" + fmt(delay_max_s) + ") must be >= delay_min_s (" +
                                fmt(delay_min_s) + ")");
  if (!(delay_min_s <= kMaxDelay_s) || !(delay_mean_s <= kMaxDelay_s))
    throw std::invalid_argument("delays must be at most " + fmt(kMaxDelay_s) + " s");
  const bool exponential = delay_distribution == DelayDistribution::Exponential;
  if (!(delay_max_s <= kMaxDelay_s) && !(exponential && std::isinf(delay_max_s)))
    throw std::invalid_argument("delay_max_s must be at most " + fmt(kMaxDelay_s) +
                                " s (or .inf with the exponential distribution)");
  for (const OutageWindow& w : outages) w.validate();
}

ChannelModel::ChannelModel(const ChannelParams& params, const Rng& rng)
    : params_(params), rng_(rng) {
  check_fields(params_);  // throws ConfigError for parameters built in code
  windows_.reserve(params_.outages.size());
  for (const OutageWindow& w : params_.outages)
    windows_.push_back(Window{to_ns_saturated(w.start_s), to_ns_saturated(w.end_s), w.from, w.to});
}

std::uint32_t ChannelModel::link_index(EndpointId from, EndpointId to) {
  const auto key = std::make_pair(from, to);
  const auto it = link_of_.find(key);
  if (it != link_of_.end()) return it->second;
  // The stream depends only on the channel's stream and the endpoint pair.
  const std::uint64_t id = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(from)) << 32) |
                           static_cast<std::uint32_t>(to);
  const auto index = static_cast<std::uint32_t>(links_.size());
  links_.push_back(Link{from, to, rng_.stream("link", id), 0, 0, ChannelStats{}});
  link_of_.emplace(key, index);
  return index;
}

bool ChannelModel::in_outage(TimeNs now, EndpointId from, EndpointId to) const {
  for (const Window& w : windows_) {
    if (now >= w.start_ns && now < w.end_ns && (w.from < 0 || w.from == from) &&
        (w.to < 0 || w.to == to))
      return true;
  }
  return false;
}

TimeNs ChannelModel::draw_delay_ns(double u) const {
  double delay_s;
  if (params_.delay_distribution == DelayDistribution::Uniform) {
    delay_s = params_.delay_min_s + (params_.delay_max_s - params_.delay_min_s) * u;
  } else {
    delay_s = params_.delay_min_s - params_.delay_mean_s * std::log1p(-u);
    if (delay_s > params_.delay_max_s) delay_s = params_.delay_max_s;
  }
  return seconds_to_ns(delay_s);
}

ChannelModel::Decision ChannelModel::decide(TimeNs now, EndpointId from, EndpointId to) {
  const std::uint32_t index = link_index(from, to);
  Link& link = links_[index];
  // Always two draws, whatever the fate (see the class comment).
  const double u_drop = link.rng.uniform01();
  const double u_delay = link.rng.uniform01();
  Decision d{SendFate::Queued, now, index, link.next_seq++};
  if (in_outage(now, from, to)) d.fate = SendFate::Outage;
  else if (u_drop < params_.drop_probability) d.fate = SendFate::Dropped;
  else d.deliver_ns = now + draw_delay_ns(u_delay);

  for (ChannelStats* s : {&stats_, &link.stats}) {
    ++s->sent;
    if (d.fate != SendFate::Queued) ++s->dropped;
    if (d.fate == SendFate::Outage) ++s->dropped_outage;
  }
  return d;
}

ChannelModel::Decision ChannelModel::scripted(TimeNs now, EndpointId from, EndpointId to,
                                              TimeNs delay_ns) {
  const std::uint32_t index = link_index(from, to);
  Link& link = links_[index];
  ++stats_.sent;
  ++link.stats.sent;
  return Decision{SendFate::Queued, now + (delay_ns > 0 ? delay_ns : 0), index, link.next_seq++};
}

void ChannelModel::delivered(std::uint32_t index, std::uint64_t link_seq) {
  Link& link = links_[index];
  const bool overtaken = link_seq + 1 < link.delivered_seq_end;
  if (!overtaken) link.delivered_seq_end = link_seq + 1;
  for (ChannelStats* s : {&stats_, &link.stats}) {
    ++s->delivered;
    if (overtaken) ++s->reordered;
  }
}

ChannelStats ChannelModel::link_stats(EndpointId from, EndpointId to) const {
  const auto it = link_of_.find(std::make_pair(from, to));
  return it == link_of_.end() ? ChannelStats{} : links_[it->second].stats;
}

}  // namespace mrnav::sim
