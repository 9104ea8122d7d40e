// Tests of the simulated communication channel: statistics match the parameters, outages,
// delivery order and re-ordering, determinism per seed and per link.
#include "mrnav/sim/channel.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "mrnav/core/error.hpp"
#include "mrnav/core/rng.hpp"
#include "mrnav/sim/config.hpp"
#include "support/units.hpp"

namespace {

using mrnav::Rng;
using mrnav::TimeNs;
using mrnav::sim::Channel;
using mrnav::sim::ChannelParams;
using mrnav::sim::DelayDistribution;
using mrnav::sim::SendFate;

using mrnav::test::kMs;

struct Msg {
  int id = -1;
};
using TestChannel = Channel<Msg>;

ChannelParams params(double drop, double dmin, double dmax) {
  ChannelParams p;
  p.drop_probability = drop;
  p.delay_min_s = dmin;
  p.delay_max_s = dmax;
  return p;
}

/// Sends n messages round-robin on `links` directed links, one every `step` ns.
std::vector<SendFate> send_many(TestChannel& ch, int n, int links = 4, TimeNs step = kMs) {
  std::vector<SendFate> fates;
  for (int i = 0; i < n; ++i)
    fates.push_back(ch.send(i * step, i % links, (i + 1) % links, Msg{i}));
  return fates;
}

std::vector<TestChannel::Envelope> drain(TestChannel& ch, TimeNs until = INT64_MAX) {
  std::vector<TestChannel::Envelope> out;
  ch.deliver_until(until, [&](TestChannel::Envelope&& e) { out.push_back(std::move(e)); });
  return out;
}

// ---- parameters ----------------------------------------------------------------------------

TEST(ChannelParams, LoadFromYamlAndCheck) {
  const ChannelParams p = mrnav::sim::load_yaml_string<ChannelParams>(
      "drop_probability: 0.5\ndelay_distribution: exponential\ndelay_min_s: 0.01\n"
      "delay_max_s: .inf\ndelay_mean_s: 0.2\n"
      "outages:\n  - {start_s: 10, end_s: 20}\n  - {start_s: 30, end_s: 31, from: 2, to: 0}\n");
  EXPECT_EQ(p.drop_probability, 0.5);
  EXPECT_EQ(p.delay_distribution, DelayDistribution::Exponential);
  EXPECT_TRUE(std::isinf(p.delay_max_s));
  ASSERT_EQ(p.outages.size(), 2u);
  EXPECT_EQ(p.outages[1].from, 2);
  EXPECT_EQ(p.outages[1].to, 0);
  EXPECT_EQ(mrnav::sim::load_yaml_string<ChannelParams>(mrnav::sim::to_yaml(p)).outages[1].end_s,
            31.0);
  EXPECT_NO_THROW(mrnav::check_fields(ChannelParams{}));

  auto error = [](const std::string& text) {
    try {
      mrnav::sim::load_yaml_string<ChannelParams>(text, "c.yaml");
    } catch (const mrnav::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("drop_probability: 1.5\n"),
            "c.yaml:1:19: key 'drop_probability': expected a number in [0, 1], got '1.5'");
  EXPECT_EQ(error("delay_min_s: 0.5\ndelay_max_s: 0.1\n"),
            "c.yaml:1:1: invalid parameters: delay_max_s (0.1) must be >= delay_min_s (0.5)");
  EXPECT_EQ(error("delay_max_s: .inf\n"),
            "c.yaml:1:1: invalid parameters: delay_max_s must be at most 1000000 s (or .inf with "
            "the exponential distribution)");
  EXPECT_EQ(error("outages:\n  - {start_s: 3, end_s: 2}\n"),
            "c.yaml:2:5: key 'outages[0]': invalid parameters: end_s (2) must be >= start_s (3)");
  EXPECT_EQ(error("delay_distribution: gaussian\n"),
            "c.yaml:1:21: key 'delay_distribution': expected one of: uniform, exponential, got "
            "'gaussian'");
  // Parameters built in code are checked by the constructor.
  EXPECT_THROW(TestChannel(params(2.0, 0, 0), Rng(1)), mrnav::ConfigError);
}

// ---- statistics ----------------------------------------------------------------------------

TEST(Channel, DropFractionWithinBinomialTolerance) {
  for (const double p : {0.05, 0.3, 0.5, 0.9}) {
    TestChannel ch(params(p, 0.0, 0.0), Rng(7).stream("channel"));
    const int n = 20000;
    send_many(ch, n);
    const double sigma = std::sqrt(n * p * (1 - p));
    EXPECT_NEAR(static_cast<double>(ch.stats().dropped), n * p, 5 * sigma) << "p = " << p;
    EXPECT_EQ(ch.stats().sent, static_cast<std::uint64_t>(n));
    EXPECT_EQ(ch.stats().dropped_outage, 0u);
    // And on each link separately.
    const mrnav::sim::ChannelStats link = ch.link_stats(1, 2);
    const double nl = static_cast<double>(link.sent);
    EXPECT_NEAR(static_cast<double>(link.dropped), nl * p, 5 * std::sqrt(nl * p * (1 - p)));
  }
  TestChannel none(params(0.0, 0, 0), Rng(1));
  send_many(none, 1000);
  EXPECT_EQ(none.stats().dropped, 0u);
  EXPECT_EQ(drain(none).size(), 1000u);
  TestChannel all(params(1.0, 0, 0), Rng(1));
  for (SendFate f : send_many(all, 1000)) EXPECT_EQ(f, SendFate::Dropped);
  EXPECT_EQ(all.in_flight(), 0u);
  EXPECT_TRUE(drain(all).empty());
}

TEST(Channel, UniformDelaysInRangeWithTheRightMean) {
  const double lo = 0.1, hi = 0.5;
  TestChannel ch(params(0.0, lo, hi), Rng(11));
  const int n = 20000;
  send_many(ch, n);
  const auto got = drain(ch);
  ASSERT_EQ(got.size(), static_cast<std::size_t>(n));
  double sum = 0.0, sum2 = 0.0;
  for (const auto& e : got) {
    const TimeNs d = e.deliver_ns - e.sent_ns;
    ASSERT_GE(d, mrnav::seconds_to_ns(lo));
    ASSERT_LE(d, mrnav::seconds_to_ns(hi));
    const double ds = mrnav::ns_to_seconds(d);
    sum += ds;
    sum2 += ds * ds;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  const double sd = (hi - lo) / std::sqrt(12.0);
  EXPECT_NEAR(mean, 0.5 * (lo + hi), 5 * sd / std::sqrt(n));
  EXPECT_NEAR(var, sd * sd, 0.05 * sd * sd);
}

TEST(Channel, ExponentialDelaysShiftedAndCapped) {
  ChannelParams p = params(0.0, 0.05, std::numeric_limits<double>::infinity());
  p.delay_distribution = DelayDistribution::Exponential;
  p.delay_mean_s = 0.2;
  TestChannel ch(p, Rng(5));
  const int n = 20000;
  send_many(ch, n);
  double sum = 0.0;
  for (const auto& e : drain(ch)) {
    const double d = mrnav::ns_to_seconds(e.deliver_ns - e.sent_ns);
    ASSERT_GE(d, 0.05 - 1e-9);
    sum += d;
  }
  EXPECT_NEAR(sum / n, 0.05 + 0.2, 5 * 0.2 / std::sqrt(n));

  p.delay_max_s = 0.3;
  TestChannel capped(p, Rng(5));
  send_many(capped, n);
  int at_cap = 0;
  for (const auto& e : drain(capped)) {
    const TimeNs d = e.deliver_ns - e.sent_ns;
    ASSERT_LE(d, mrnav::seconds_to_ns(0.3));
    at_cap += d == mrnav::seconds_to_ns(0.3);
  }
  // P(delay >= cap) = exp(-(0.3 - 0.05) / 0.2).
  const double q = std::exp(-0.25 / 0.2);
  EXPECT_NEAR(at_cap, n * q, 5 * std::sqrt(n * q * (1 - q)));
}

TEST(Channel, OutagesDropEverythingSentInsideAndNothingOutside) {
  ChannelParams p = params(0.0, 0.0, 0.2);
  p.outages = {{1.0, 2.0, -1, -1}, {3.0, 4.0, 0, 1}, {4.5, 4.5, -1, -1}};
  TestChannel ch(p, Rng(3));
  std::uint64_t expected_lost = 0;
  for (TimeNs t = 0; t <= 5 * mrnav::kNsPerSecond; t += kMs) {
    for (const auto& [from, to] : {std::pair{0, 1}, std::pair{1, 0}, std::pair{2, 1}}) {
      const SendFate f = ch.send(t, from, to, Msg{});
      const bool all_links = t >= mrnav::kNsPerSecond && t < 2 * mrnav::kNsPerSecond;
      const bool link01 = from == 0 && to == 1 && t >= 3 * mrnav::kNsPerSecond &&
                          t < 4 * mrnav::kNsPerSecond;
      const bool lost = all_links || link01;
      ASSERT_EQ(f, lost ? SendFate::Outage : SendFate::Queued) << t << " " << from << "->" << to;
      expected_lost += lost;
    }
  }
  EXPECT_EQ(ch.stats().dropped, expected_lost);
  EXPECT_EQ(ch.stats().dropped_outage, expected_lost);
  EXPECT_EQ(ch.link_stats(1, 0).dropped_outage, 1000u);  // [1 s, 2 s) at 1 ms steps
  EXPECT_EQ(ch.link_stats(0, 1).dropped_outage, 2000u);
  // Messages in flight when an outage starts are still delivered.
  EXPECT_EQ(drain(ch).size(), ch.stats().sent - expected_lost);
  EXPECT_EQ(ch.stats().in_flight(), 0u);
}

TEST(Channel, OutageWithRandomDropsCountsBoth) {
  ChannelParams p = params(0.5, 0.0, 0.0);
  p.outages = {{0.0, 1.0, -1, -1}};
  TestChannel ch(p, Rng(9));
  const int n = 4000;
  send_many(ch, n, 4, mrnav::kNsPerSecond / 2000);  // half inside [0, 1 s), half after
  EXPECT_EQ(ch.stats().dropped_outage, static_cast<std::uint64_t>(n / 2));
  const double random = static_cast<double>(ch.stats().dropped - ch.stats().dropped_outage);
  EXPECT_NEAR(random, n / 2 * 0.5, 5 * std::sqrt(n / 2 * 0.25));
}

// ---- delivery order and re-ordering --------------------------------------------------------

TEST(Channel, HandMadeReordering) {
  TestChannel ch(params(0.0, 0.0, 0.0), Rng(1));
  // Link 0 -> 1: A (500 ms), B (100 ms), C (300 ms), sent 1 ms apart; D on 2 -> 1 at 50 ms.
  ch.send_with_delay(0 * kMs, 0, 1, 500 * kMs, Msg{0});
  ch.send_with_delay(1 * kMs, 0, 1, 100 * kMs, Msg{1});
  ch.send_with_delay(2 * kMs, 0, 1, 300 * kMs, Msg{2});
  ch.send_with_delay(3 * kMs, 2, 1, 47 * kMs, Msg{3});
  // Same delivery time on one link: send order, no re-ordering.
  ch.send_with_delay(600 * kMs, 0, 1, 10 * kMs, Msg{4});
  ch.send_with_delay(605 * kMs, 0, 1, 5 * kMs, Msg{5});
  EXPECT_EQ(ch.next_delivery_ns(), std::optional<TimeNs>(50 * kMs));

  EXPECT_FALSE(ch.pop_due(49 * kMs).has_value());
  std::vector<int> order;
  auto record = [&](TestChannel::Envelope&& e) { order.push_back(e.message.id); };
  EXPECT_EQ(ch.deliver_until(101 * kMs, record), 2u);
  EXPECT_EQ(order, (std::vector<int>{3, 1}));
  EXPECT_EQ(ch.stats().reordered, 0u);
  ch.deliver_until(302 * kMs, record);
  EXPECT_EQ(ch.stats().reordered, 0u);  // C is after B: in order
  ch.deliver_until(502 * kMs, record);
  EXPECT_EQ(ch.stats().reordered, 1u);  // A overtaken by B and C: counted once
  ch.deliver_until(1000 * kMs, record);
  EXPECT_EQ(order, (std::vector<int>{3, 1, 2, 0, 4, 5}));
  EXPECT_EQ(ch.stats().reordered, 1u);
  EXPECT_EQ(ch.stats().delivered, 6u);
  EXPECT_EQ(ch.link_stats(0, 1).reordered, 1u);
  EXPECT_EQ(ch.link_stats(2, 1).reordered, 0u);
  EXPECT_FALSE(ch.next_delivery_ns().has_value());
}

TEST(Channel, ReorderCountMatchesOracleAndOrderIsByDeliveryThenSend) {
  TestChannel ch(params(0.2, 0.0, 0.05), Rng(123));
  const int n = 5000;
  send_many(ch, n, 3, kMs);
  std::vector<TestChannel::Envelope> got;
  // Deliver in small time steps, as the simulator loop does.
  for (TimeNs t = 0; t <= (n + 100) * kMs; t += 5 * kMs)
    ch.deliver_until(t, [&](TestChannel::Envelope&& e) {
      EXPECT_LE(e.deliver_ns, t);
      got.push_back(std::move(e));
    });
  ASSERT_EQ(got.size(), ch.stats().delivered);
  ASSERT_EQ(ch.stats().in_flight(), 0u);
  // Oracle: a message is re-ordered if a later send on its link was delivered before it.
  std::uint64_t reordered = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    bool overtaken = false;
    for (std::size_t j = 0; j < i && !overtaken; ++j)
      overtaken = got[j].from == got[i].from && got[j].to == got[i].to && got[j].seq > got[i].seq;
    reordered += overtaken;
  }
  EXPECT_GT(reordered, 100u);
  EXPECT_EQ(ch.stats().reordered, reordered);
  // Within one delivery call the order is (deliver time, send seq); across calls it is too here.
  for (std::size_t i = 1; i < got.size(); ++i) {
    const bool ordered = got[i - 1].deliver_ns < got[i].deliver_ns ||
                         (got[i - 1].deliver_ns == got[i].deliver_ns && got[i - 1].seq < got[i].seq);
    ASSERT_TRUE(ordered) << i;
  }
}

TEST(Channel, ZeroDelayAndSendingFromTheCallback) {
  TestChannel ch(params(0.0, 0.0, 0.0), Rng(2));
  ch.send(10 * kMs, 0, 1, Msg{1});
  std::vector<int> seen;
  const std::size_t n = ch.deliver_until(10 * kMs, [&](TestChannel::Envelope&& e) {
    seen.push_back(e.message.id);
    if (e.message.id < 3) ch.send(10 * kMs, e.to, e.from, Msg{e.message.id + 1});  // reply
  });
  EXPECT_EQ(n, 3u);
  EXPECT_EQ(seen, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(ch.stats().sent, 3u);
}

// ---- determinism ---------------------------------------------------------------------------

struct Trace {
  std::vector<SendFate> fates;
  std::vector<TimeNs> deliveries;
  bool operator==(const Trace& o) const { return fates == o.fates && deliveries == o.deliveries; }
};

Trace run(std::uint64_t seed, const ChannelParams& p, bool extra_link_traffic = false) {
  TestChannel ch(p, Rng(seed).stream("channel"));
  Trace t;
  for (int i = 0; i < 2000; ++i) {
    t.fates.push_back(ch.send(i * kMs, 0, 1, Msg{i}));
    if (extra_link_traffic) ch.send(i * kMs, 2, 1, Msg{-1});
  }
  for (const auto& e : drain(ch))
    if (e.from == 0) t.deliveries.push_back(e.deliver_ns);
  return t;
}

TEST(Channel, SameSeedSameFatesDifferentSeedDifferent) {
  const ChannelParams p = params(0.3, 0.0, 0.5);
  const Trace a = run(42, p);
  EXPECT_EQ(run(42, p), a);
  EXPECT_FALSE(run(43, p) == a);
  EXPECT_NE(run(43, p).fates, a.fates);
  // Traffic on another link does not change this link's fates.
  EXPECT_EQ(run(42, p, true), a);
}

TEST(Channel, HigherDropProbabilityLosesASuperset) {
  const Trace lo = run(8, params(0.2, 0.0, 0.5));
  const Trace hi = run(8, params(0.6, 0.0, 0.5));
  for (std::size_t i = 0; i < lo.fates.size(); ++i)
    if (lo.fates[i] == SendFate::Dropped) {
      EXPECT_EQ(hi.fates[i], SendFate::Dropped) << i;
    }
}

TEST(Channel, StatsInvariant) {
  TestChannel ch(params(0.4, 0.0, 1.0), Rng(77));
  send_many(ch, 3000);
  drain(ch, 1500 * kMs);
  const auto& s = ch.stats();
  EXPECT_GT(s.in_flight(), 0u);
  EXPECT_EQ(s.sent, s.dropped + s.delivered + s.in_flight());
  EXPECT_EQ(s.in_flight(), ch.in_flight());
  EXPECT_STREQ(mrnav::sim::to_string(SendFate::Outage), "outage");
}

}  // namespace
