// Cancel and the memory ceiling: the sweeps poll while they create edges, a
// cancel stops them with Cancelled, the ceiling with MemoryLimit, and the
// half-built state is destroyed cleanly (LeakSanitizer checks that).
#include <gtest/gtest.h>

#include "helpers.h"
#include "ppc_core.h"
#include "sweep.h"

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

TEST(Limits, CancelWhileTheSweepIsInitialisedLeavesNothing) {
  // 10,000 disjoint segments: the initialisation (an event per curve end)
  // polls at curves 0, 4096 and 8192; stop at the second of those polls
  Model m;
  std::vector<Segment> segs;
  for (int i = 0; i < 10000; ++i) segs.emplace_back(Point(2 * i, 0), Point(2 * i + 1, 1));
  int calls = 0;
  m.interrupted = [&] { return ++calls == 2; };
  Arrangement a;
  EXPECT_THROW(m.insert_polled(a, segs.begin(), segs.end()), Cancelled);
  EXPECT_EQ(calls, 2);
  EXPECT_TRUE(a.is_empty());
  // (LeakSanitizer: the subcurves made so far are freed) and a sweep afterwards works
  m.interrupted = nullptr;
  m.insert_polled(a, segs.begin(), segs.end());
  EXPECT_EQ(a.number_of_edges(), 10000u);
}

TEST(Limits, CancelInsideTheBatchedPointLocation) {
  // a 60 x 60 grid of faces and 20,000 query points: the location sweep
  // polls while it makes its events and while it sweeps
  Model m;
  std::vector<Segment> segs;
  for (int i = 0; i <= 60; ++i) {
    for (int k = 0; k < 60; ++k) {
      segs.emplace_back(Point(10 * k, 10 * i), Point(10 * (k + 1), 10 * i));
      segs.emplace_back(Point(10 * i, 10 * k), Point(10 * i, 10 * (k + 1)));
    }
  }
  Arrangement a;
  m.insert_polled(a, segs.begin(), segs.end());
  ASSERT_EQ(a.number_of_faces(), 3601u);
  std::vector<Point> pts;
  for (int i = 0; i < 20000; ++i) pts.emplace_back(0.5 + (i % 200) * 3, 0.5 + (i / 200) * 6);
  // polls: 2 while collecting the edges, 2 + 4 while making events, then every 256 events
  for (int stop_at : {3, 30}) {  // in the initialisation; in the sweep
    int calls = 0;
    m.interrupted = [&] { return ++calls == stop_at; };
    std::vector<std::pair<Point, CGAL::Arr_point_location_result<Arrangement>::Type>> found;
    EXPECT_THROW(m.locate_polled(a, pts.begin(), pts.end(), std::back_inserter(found)), Cancelled) << stop_at;
    EXPECT_LT(found.size(), pts.size());
  }
  m.interrupted = nullptr;
  std::vector<std::pair<Point, CGAL::Arr_point_location_result<Arrangement>::Type>> found;
  m.locate_polled(a, pts.begin(), pts.end(), std::back_inserter(found));
  EXPECT_EQ(found.size(), pts.size());
}

// The error path of the PostgreSQL layer frees a failed call's context in a
// thread (ppc_ctx_discard); ppc_ctx_reap and the next ppc_ctx_new wait for
// it. LeakSanitizer checks that both contexts are freed.
TEST(Limits, DiscardedContextsAreFreedByTheReaper) {
  for (int round = 0; round < 2; ++round) {
    ppc_ctx* ctx = ppc_ctx_new(0.001, 0);
    ASSERT_NE(ctx, nullptr);
    WkbWriter w(28992);
    for (int i = 0; i <= 20; ++i) {
      auto h = w.linestring({{0, 10.0 * i}, {200, 10.0 * i}});
      auto v = w.linestring({{10.0 * i, 0}, {10.0 * i, 200}});
      ASSERT_EQ(ppc_add_edge(ctx, h.data(), h.size(), "h"), PPC_OK);
      ASSERT_EQ(ppc_add_edge(ctx, v.data(), v.size(), "v"), PPC_OK);
    }
    auto p = w.point({5, 5});
    const char* pcs[] = {"1234AB"};
    ASSERT_EQ(ppc_add_parcel(ctx, "A", p.data(), p.size(), nullptr, 0, pcs, 1, "p"), PPC_OK);
    ASSERT_EQ(ppc_run_load(ctx), PPC_OK);
    ppc_ctx_discard(ctx);
    if (round == 0) ppc_ctx_reap();  // round 1: the next ppc_ctx_new reaps it
  }
  ppc_ctx* last = ppc_ctx_new(0.001, 0);
  ppc_ctx_free(last);
  ppc_ctx_reap();  // nothing left: a no-op
}
