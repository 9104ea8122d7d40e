// Simulated lossy communication channel (design brief §5, "Communication"): per-message drop
// probability, random delay (hence re-ordering) and total outage windows, all seeded per link.
#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "mrnav/core/fields.hpp"
#include "mrnav/core/rng.hpp"
#include "mrnav/core/time.hpp"

namespace mrnav::sim {

/// Identifies a sender or receiver (robots, the coordinator); chosen by the simulator, >= 0.
using EndpointId = int;

enum class DelayDistribution {
  Uniform,      ///< delay uniform in [delay_min_s, delay_max_s]
  Exponential,  ///< delay_min_s + Exp(mean delay_mean_s), capped at delay_max_s
};
const EnumNames<DelayDistribution>& delay_distribution_names();

/// A window of simulated time in which every message sent (on the matching links) is lost.
struct OutageWindow {
  double start_s = 0.0;  ///< window start [s], >= 0
  double end_s = 0.0;    ///< window end [s], >= start_s; messages sent in [start_s, end_s) are lost
  int from = -1;         ///< sender it applies to, -1 = every sender
  int to = -1;           ///< receiver it applies to, -1 = every receiver

  template <class V>
  void visit_fields(V& v) {
    v.field("start_s", start_s, "outage start [s]", range::non_negative());
    v.field("end_s", end_s, "outage end [s]; messages sent in [start_s, end_s) are lost",
            range::non_negative().or_infinite());
    v.field("from", from, "sender endpoint it applies to, -1 = every sender", range::at_least(-1));
    v.field("to", to, "receiver endpoint it applies to, -1 = every receiver", range::at_least(-1));
  }
  void validate() const;
};

/// Parameters of a simulated channel (the same for every link).
struct ChannelParams {
  static constexpr double kMaxDelay_s = 1e6;

  double drop_probability = 0.0;  ///< probability that a message is lost, in [0, 1]
  DelayDistribution delay_distribution = DelayDistribution::Uniform;  ///< uniform | exponential
  double delay_min_s = 0.0;   ///< smallest delay [s], >= 0
  double delay_max_s = 0.0;   ///< largest delay [s], >= delay_min_s (exponential: cap, may be .inf)
  double delay_mean_s = 0.1;  ///< exponential: mean delay above delay_min_s [s], > 0
  // Every delay parameter is at most kMaxDelay_s (delay_max_s may be .inf for exponential).
  std::vector<OutageWindow> outages;  ///< total outage windows

  template <class V>
  void visit_fields(V& v) {
    v.field("drop_probability", drop_probability, "probability that a message is lost",
            range::probability());
    v.field("delay_distribution", delay_distribution, "distribution of the delivery delay",
            delay_distribution_names());
    v.field("delay_min_s", delay_min_s, "smallest delivery delay [s]", range::non_negative());
    v.field("delay_max_s", delay_max_s,
            "largest delivery delay [s] (uniform: upper bound; exponential: cap, may be .inf)",
            range::non_negative().or_infinite());
    v.field("delay_mean_s", delay_mean_s,
            "exponential only: mean of the delay above delay_min_s, before the cap [s]",
            range::positive());
    v.field("outages", outages, "windows in which every message sent is lost");
  }
  void validate() const;
};

/// What happened to a message at sending.
enum class SendFate {
  Queued,   ///< in flight, will be delivered
  Dropped,  ///< lost at random (drop_probability)
  Outage,   ///< lost because it was sent during an outage window
};
const char* to_string(SendFate fate);

/// Counters of a channel (or of one link). Invariant: sent = dropped + delivered + in_flight().
struct ChannelStats {
  std::uint64_t sent = 0;
  std::uint64_t dropped = 0;         ///< lost, at random or in an outage
  std::uint64_t dropped_outage = 0;  ///< the part of `dropped` lost in outage windows
  std::uint64_t delivered = 0;
  std::uint64_t reordered = 0;  ///< delivered after a message sent later on the same link
  std::uint64_t in_flight() const { return sent - dropped - delivered; }
};

/// The message-independent part of a channel: fates drawn from one random stream per directed
/// link (derived from the channel's stream by the endpoint pair), so a message's fate depends
/// only on the seed, the parameters and the order of sends on its own link. Every send draws
/// exactly two numbers from its link's stream, whatever its fate, so raising the drop
/// probability loses a superset of the messages and leaves the others' delays unchanged.
class ChannelModel {
 public:
  ChannelModel(const ChannelParams& params, const Rng& rng);

  struct Decision {
    SendFate fate;
    TimeNs deliver_ns;       ///< meaningful when queued
    std::uint32_t link;      ///< index of the link (creation order)
    std::uint64_t link_seq;  ///< 0, 1, 2, ... per link, in send order
  };
  /// Draws the fate of a message sent at `now` from `from` to `to`.
  Decision decide(TimeNs now, EndpointId from, EndpointId to);
  /// A scripted fate: delivered after exactly `delay_ns`, no drop, no outage, no random draw.
  Decision scripted(TimeNs now, EndpointId from, EndpointId to, TimeNs delay_ns);
  /// Records the delivery of a queued message (counts re-ordering).
  void delivered(std::uint32_t link, std::uint64_t link_seq);

  const ChannelParams& params() const { return params_; }
  const ChannelStats& stats() const { return stats_; }
  /// Counters of the directed link from -> to (zeros if it never carried a message).
  ChannelStats link_stats(EndpointId from, EndpointId to) const;

 private:
  struct Window {
    TimeNs start_ns, end_ns;
    EndpointId from, to;
  };
  struct Link {
    EndpointId from, to;
    Rng rng;
    std::uint64_t next_seq = 0;
    std::uint64_t delivered_seq_end = 0;  ///< 1 + the largest link_seq delivered so far
    ChannelStats stats;
  };
  std::uint32_t link_index(EndpointId from, EndpointId to);
  bool in_outage(TimeNs now, EndpointId from, EndpointId to) const;
  TimeNs draw_delay_ns(double u) const;

  ChannelParams params_;
  Rng rng_;
  std::vector<Window> windows_;
  std::vector<Link> links_;                                   // creation order
  std::map<std::pair<EndpointId, EndpointId>, std::uint32_t> link_of_;  // endpoints -> index
  ChannelStats stats_;
};

/// A simulated channel carrying messages of type Message. Messages due by a time are handed out
/// in (delivery time, send order) order, so re-ordering happens when delays differ.
/// Nothing allocates per message except the queue's amortised growth (and Message itself).
template <class Message>
class Channel {
 public:
  struct Envelope {
    TimeNs sent_ns;
    TimeNs deliver_ns;
    EndpointId from;
    EndpointId to;
    std::uint64_t seq;  ///< send order over the whole channel
    Message message;
  };

  Channel(const ChannelParams& params, const Rng& rng) : model_(params, rng) {}

  /// Sends `message` at `now`; returns its fate (a lost message is discarded).
  SendFate send(TimeNs now, EndpointId from, EndpointId to, Message message) {
    return enqueue(model_.decide(now, from, to), now, from, to, std::move(message));
  }
  /// Sends with a scripted delay instead of a random fate (tests, scripted scenarios).
  SendFate send_with_delay(TimeNs now, EndpointId from, EndpointId to, TimeNs delay_ns,
                           Message message) {
    return enqueue(model_.scripted(now, from, to, delay_ns), now, from, to, std::move(message));
  }

  /// Hands every message due by `now` to `on_delivery(Envelope&&)`, in order; returns how many.
  /// The callback may send (a message due by `now` is then delivered in the same call).
  template <class F>
  std::size_t deliver_until(TimeNs now, F&& on_delivery) {
    std::size_t n = 0;
    while (std::optional<Envelope> e = pop_due(now)) {
      on_delivery(std::move(*e));
      ++n;
    }
    return n;
  }

  /// The next message due by `now` (removed from the channel), or nothing when none is due.
  std::optional<Envelope> pop_due(TimeNs now) {
    if (queue_.empty() || queue_.front().envelope.deliver_ns > now) return std::nullopt;
    std::pop_heap(queue_.begin(), queue_.end(), Later{});
    Item& item = queue_.back();
    model_.delivered(item.link, item.link_seq);
    std::optional<Envelope> out(std::move(item.envelope));
    queue_.pop_back();
    return out;
  }

  /// Delivery time of the next message in flight, if any.
  std::optional<TimeNs> next_delivery_ns() const {
    if (queue_.empty()) return std::nullopt;
    return queue_.front().envelope.deliver_ns;
  }
  std::size_t in_flight() const { return queue_.size(); }
  /// Pre-sizes the queue so that up to `n` messages in flight allocate nothing.
  void reserve(std::size_t n) { queue_.reserve(n); }

  const ChannelStats& stats() const { return model_.stats(); }
  ChannelStats link_stats(EndpointId from, EndpointId to) const {
    return model_.link_stats(from, to);
  }
  const ChannelParams& params() const { return model_.params(); }

 private:
  struct Item {
    Envelope envelope;
    std::uint32_t link;
    std::uint64_t link_seq;
  };
  /// Heap order: the front is the earliest (delivery time, send sequence).
  struct Later {
    bool operator()(const Item& a, const Item& b) const {
      if (a.envelope.deliver_ns != b.envelope.deliver_ns)
        return a.envelope.deliver_ns > b.envelope.deliver_ns;
      return a.envelope.seq > b.envelope.seq;
    }
  };

  SendFate enqueue(const ChannelModel::Decision& d, TimeNs now, EndpointId from, EndpointId to,
                   Message&& message) {
    const std::uint64_t seq = next_seq_++;
    if (d.fate != SendFate::Queued) return d.fate;
    queue_.push_back(Item{Envelope{now, d.deliver_ns, from, to, seq, std::move(message)}, d.link,
                          d.link_seq});
    std::push_heap(queue_.begin(), queue_.end(), Later{});
    return d.fate;
  }

  ChannelModel model_;
  std::vector<Item> queue_;  // binary heap ordered by Later
  std::uint64_t next_seq_ = 0;
};

}  // namespace mrnav::sim
