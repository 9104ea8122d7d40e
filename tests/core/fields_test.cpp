// Tests of core/fields.hpp's add_fields: every field is added (a RunningMax field keeps the larger
// value), nested structs included. The loader, checker, writers and docs are tested in
// tests/sim/config_test.cpp.
#include "mrnav/core/fields.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

namespace mrnav {
namespace {

struct Inner {
  int hits = 0;
  double seconds = 0;

  template <class V>
  void visit_fields(V& v) {
    v.field("hits", hits, "hits");
    v.field("seconds", seconds, "seconds");
  }
};

struct Counters {
  std::uint64_t calls = 0;
  std::size_t misses = 0;
  double largest = 0;
  Inner inner;

  template <class V>
  void visit_fields(V& v) {
    v.field("calls", calls, "calls");
    v.field("misses", misses, "misses");
    v.field("largest", largest, "largest", RunningMax{});
    v.field("inner", inner, "inner");
  }
};

TEST(AddFields, AddsEveryFieldAndKeepsTheLargestOfARunningMax) {
  const Counters a{3, 5, 2.5, {7, 0.25}};
  const Counters b{10, 20, 1.0, {30, 4.0}};
  Counters sum;
  add_fields(sum, a);
  add_fields(sum, b);
  EXPECT_EQ(sum.calls, 13u);
  EXPECT_EQ(sum.misses, 25u);
  EXPECT_EQ(sum.largest, 2.5);
  EXPECT_EQ(sum.inner.hits, 37);
  EXPECT_EQ(sum.inner.seconds, 4.25);
}

TEST(AddFields, AddingAStructToItselfDoublesItsTotals) {
  Counters c{1, 2, 3.0, {4, 5.0}};
  add_fields(c, c);
  EXPECT_EQ(c.calls, 2u);
  EXPECT_EQ(c.misses, 4u);
  EXPECT_EQ(c.largest, 3.0);
  EXPECT_EQ(c.inner.hits, 8);
  EXPECT_EQ(c.inner.seconds, 10.0);
}

TEST(AddFields, ARunningMaxIsWrittenAndDocumentedLikeAnyNumber) {
  Counters c{1, 2, 3.5, {4, 5.0}};
  EXPECT_NE(to_json(c).find("\"largest\": 3.5"), std::string::npos);
  const auto rows = describe_fields(c);
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_EQ(rows[2].key, "largest");
  EXPECT_EQ(rows[2].range, "");
}

}  // namespace
}  // namespace mrnav
