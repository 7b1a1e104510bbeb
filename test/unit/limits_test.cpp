// Cancel and the memory ceiling: the sweeps poll while they create edges, a
// cancel stops them with Cancelled, the ceiling with MemoryLimit, and the
// half-built state is destroyed cleanly (LeakSanitizer checks that).
#include <gtest/gtest.h>

#include "helpers.h"

using namespace ppc;
using namespace ppc::test;

namespace {

// n horizontal and n vertical lines, none noded: the sweep creates about
// 2 n^2 edges at the crossings, with only a handful of explicit polls.
void grid(Loader& l, int n) {
  for (int i = 0; i <= n; ++i) {
    add_edge(l, {{0, 10.0 * i}, {10.0 * n, 10.0 * i}});
    add_edge(l, {{10.0 * i, 0}, {10.0 * i, 10.0 * n}});
  }
  add_parcel(l, "A", 5, 5, {"1234AB"});
}

}  // namespace

TEST(Limits, SweepPollsWhileCreatingEdges) {
  Model m;
  Loader l(m);
  grid(l, 60);
  int calls = 0;
  m.interrupted = [&] { return ++calls < 0; };
  l.build();
  EXPECT_EQ(m.faces.size(), 3600u);
  // 3,721 sweep events: the sweep alone polls 14 times
  EXPECT_GE(calls, 14);
}

TEST(Limits, CancelInsideTheSweepStopsIt) {
  Model m;
  Loader l(m);
  grid(l, 60);
  int calls = 0;
  int at = -1;
  m.interrupted = [&] {
    ++calls;
    // interrupt at the first poll that comes from inside the sweep: the
    // arrangement already has edges then
    if (at < 0 && m.arr.number_of_edges() > 0) at = calls;
    return at > 0;
  };
  EXPECT_THROW(l.build(), Cancelled);
  EXPECT_GT(at, 0);
  EXPECT_LT(m.arr.number_of_edges(), 7320u);  // stopped half-way
}

TEST(Limits, MemoryCeilingStopsTheBuild) {
  Model m;
  Loader l(m);
  grid(l, 150);
  m.set_memory_limit(64 * 1024);  // 64 kB: the 45,000-edge arrangement needs megabytes
  try {
    l.build();
    FAIL() << "expected MemoryLimit";
  } catch (const MemoryLimit& e) {
    EXPECT_GT(e.used(), e.limit());
    EXPECT_EQ(e.limit(), 64 * 1024);
    EXPECT_NE(std::string(e.what()).find("memory limit exceeded"), std::string::npos);
  }
}

TEST(Limits, NoLimitMeansNoCheck) {
  Model m;
  Loader l(m);
  grid(l, 20);
  m.set_memory_limit(0);
  EXPECT_EQ(m.memory_limit(), 0);
  l.build();
  EXPECT_EQ(m.faces.size(), 400u);
}
