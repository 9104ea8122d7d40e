// Tests of core/status.hpp (status names, the Result type) and core/time.hpp (ns conversions).
#include <gtest/gtest.h>

#include <iterator>
#include <set>
#include <string>

#include "mrnav/core/status.hpp"
#include "mrnav/core/time.hpp"

namespace mrnav {
namespace {

TEST(Status, NamesAreDistinct) {
  const Status all[] = {Status::Ok,        Status::Infeasible,   Status::NoPath, Status::IterationLimit,
                        Status::Numerical, Status::InvalidInput, Status::Skipped};
  std::set<std::string> names;
  for (Status s : all) {
    const std::string name = to_string(s);
    EXPECT_NE(name, "unknown");
    names.insert(name);
  }
  EXPECT_EQ(names.size(), std::size(all));
  EXPECT_STREQ(to_string(Status::Ok), "ok");
  static_assert(to_string(Status::NoPath)[0] == 'n', "to_string is constexpr");
}

TEST(Status, ResultHoldsValueOrFailure) {
  Result<int> ok(7);
  EXPECT_TRUE(ok.ok());
  EXPECT_TRUE(static_cast<bool>(ok));
  EXPECT_EQ(ok.status(), Status::Ok);
  EXPECT_EQ(ok.value(), 7);
  EXPECT_EQ(*ok, 7);
  ok.value() = 8;
  EXPECT_EQ(*ok, 8);
  const Result<std::string> s(std::string("abc"));
  EXPECT_EQ(s->size(), 3u);
  const Result<int> bad(Status::Infeasible);
  EXPECT_FALSE(bad.ok());
  EXPECT_FALSE(static_cast<bool>(bad));
  EXPECT_EQ(bad.status(), Status::Infeasible);
}

TEST(Time, Conversions) {
  EXPECT_EQ(seconds_to_ns(1.0), kNsPerSecond);
  EXPECT_EQ(seconds_to_ns(0.005), 5'000'000);
  EXPECT_EQ(seconds_to_ns(-0.2), -200'000'000);
  EXPECT_EQ(seconds_to_ns(1e-9 * 0.4), 0);
  EXPECT_EQ(seconds_to_ns(1e-9 * 0.6), 1);
  EXPECT_DOUBLE_EQ(ns_to_seconds(1'500'000'000), 1.5);
  // 6 h of 1 ms steps add up exactly.
  TimeNs t = 0;
  const TimeNs step = seconds_to_ns(0.001);
  for (int i = 0; i < 6 * 3600 * 1000; i += 1000) t += 1000 * step;
  EXPECT_EQ(t, 6LL * 3600 * kNsPerSecond);
  for (int ms = 0; ms < 100000; ms += 7) EXPECT_EQ(seconds_to_ns(ns_to_seconds(ms * 1'000'000LL)), ms * 1'000'000LL);
}

}  // namespace
}  // namespace mrnav
