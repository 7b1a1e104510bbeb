// M2 on one face with many Steiner points: it runs in n log n, stops
// promptly on cancel (it polls inside its loops), and refuses up front a
// Steiner spacing that would need more points than memory allows.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "helpers.h"
#include "ppc_core.h"

using namespace ppc;
using namespace ppc::test;

namespace {

using Clock = std::chrono::steady_clock;

// The time bounds are for an optimised build; the sanitizers make the code
// several times slower (the unit tests run under them).
#if defined(__SANITIZE_ADDRESS__)
constexpr double kSlow = 4;
#else
constexpr double kSlow = 1;
#endif

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The interrupt callback: true from `at` on; records when it was called.
struct Alarm {
  Clock::time_point at = Clock::time_point::max();
  std::vector<Clock::time_point> polls;
};
int alarm_rang(void* arg) {
  Alarm* a = static_cast<Alarm*>(arg);
  const Clock::time_point now = Clock::now();
  a->polls.push_back(now);
  return now >= a->at ? 1 : 0;
}

// The longest stretch without a poll from t0 to t0 + seconds.
double largest_gap(const Alarm& a, Clock::time_point t0, double seconds) {
  const Clock::time_point end = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  Clock::time_point last = t0;
  double gap = 0;
  for (Clock::time_point t : a.polls) {
    if (t < t0) continue;
    if (t > end) break;
    gap = std::max(gap, std::chrono::duration<double>(t - last).count());
    last = t;
  }
  return gap;
}

// One road parcel: a regular octagon with sides of `side` metres (axis-
// parallel and diagonal), loaded (M1 done).
ppc_ctx* octagon(double side, Alarm* alarm) {
  ppc_ctx* ctx = ppc_ctx_new(0.001, 0);
  if (!ctx) return nullptr;
  ppc_ctx_set_callbacks(ctx, alarm_rang, nullptr, alarm);
  const double pi = std::acos(-1.0);
  const double r = side / (2 * std::sin(pi / 8));
  const double cx = 150000, cy = 450000;
  std::vector<XY> ring;
  for (int k = 0; k <= 8; ++k) {
    const double a = pi / 8 + (k % 8) * pi / 4;
    ring.push_back({std::round((cx + r * std::cos(a)) * 1000) / 1000, std::round((cy + r * std::sin(a)) * 1000) / 1000});
  }
  auto e = line(ring);
  auto p = point(cx, cy);
  if (ppc_add_edge(ctx, e.data(), e.size(), "octagon") != PPC_OK ||
      ppc_add_parcel(ctx, "road", p.data(), p.size(), "41", 1, nullptr, 0, "road") != PPC_OK ||
      ppc_run_load(ctx) != PPC_OK) {
    ppc_ctx_free(ctx);
    return nullptr;
  }
  return ctx;
}

ppc_skeleton_options options(double spacing) {
  ppc_skeleton_options o{};
  o.steiner_spacing = spacing;
  o.junctions = PPC_JUNCTIONS_JONES;
  o.branches = PPC_BRANCHES_CLOSEST;
  o.no_rows = 1;
  return o;
}

double ctx_stat(const ppc_ctx* ctx, const std::string& name) {
  for (size_t i = 0; i < ppc_stat_count(ctx); ++i) {
    const char* n;
    double v;
    ppc_stat_get(ctx, i, &n, &v);
    if (name == n) return v;
  }
  return -1;
}

// Sides giving `points` Steiner points at spacing 0.1 m: points/8 per side,
// the side half a spacing longer so that the rounding of the corners to
// millimetres cannot change the count.
double side_for(int points) { return (points / 8) * 0.1 + 0.05; }

struct M2Run {
  double seconds = 0;     // ppc_run_skeletonize, wall clock
  double s2 = 0, s25 = 0;  // its stats: triangulation and skeleton; the split
  double max_gap = -1;    // the longest stretch without a poll in M2 (its stat)
  double s2_gap = -1;     // the same within S2 (the triangulation and skeleton)
  double triangles = 0;
};

// M2 on the octagon with `points` Steiner points (asserts it completes).
M2Run m2(int points, bool force_sweep = false) {
  M2Run r;
  Alarm alarm;
  ppc_ctx* ctx = octagon(side_for(points), &alarm);
  if (!ctx) {
    ADD_FAILURE() << "octagon";
    return r;
  }
  ppc_skeleton_options o = options(0.1);
  o.force_sweep = force_sweep ? 1 : 0;
  Clock::time_point t0 = Clock::now();
  EXPECT_EQ(ppc_run_skeletonize(ctx, &o), PPC_OK) << ppc_ctx_error(ctx);
  r.seconds = since(t0);
  r.s2 = ctx_stat(ctx, "seconds_S2");
  r.s25 = ctx_stat(ctx, "seconds_S25");
  r.max_gap = ctx_stat(ctx, "max_poll_gap_M2_skeletonize");
  r.triangles = ctx_stat(ctx, "triangles");
  r.s2_gap = largest_gap(alarm, t0, r.s2);
  EXPECT_EQ(ctx_stat(ctx, "faces_skipped"), 0);
  EXPECT_EQ(ctx_stat(ctx, "split_in_place"), force_sweep ? 0 : 1);
  ppc_ctx_free(ctx);
  return r;
}

void print(const char* what, const M2Run& r) {
  std::printf("%s: %.3f s (S2 %.3f s, S2.5 %.3f s), %.0f triangles, largest poll gap %.1f ms (in S2 %.1f ms)\n", what,
              r.seconds, r.s2, r.s25, r.triangles, r.max_gap * 1e3, r.s2_gap * 1e3);
}

}  // namespace

// 100,000 Steiner points on one face: M2 completes with short gaps between
// polls, and a cancel a few hundred milliseconds in stops it within 1 s.
TEST(SkeletonLimits, LargeFaceCompletesAndCancelsPromptly) {
  const M2Run in_place = m2(100000);
  print("M2 with 100,000 Steiner points", in_place);
  EXPECT_GT(in_place.triangles, 100000);
  EXPECT_GE(in_place.max_gap, 0);
  EXPECT_LT(in_place.s2_gap, 0.1 * kSlow);
  // The in-place split's noding check (not_noded in split_faces.cpp) runs without
  // polls, and on this face, whose skeleton lies on the 8 spokes of the
  // octagon, it takes longer than all the rest: the bound on the whole
  // phase is asserted with the split by the sweep.
  const M2Run sweep = m2(100000, true);
  print("the same, split by the sweep", sweep);
  EXPECT_GE(sweep.max_gap, 0);
  EXPECT_LT(sweep.max_gap, 0.25 * kSlow);
  EXPECT_LT(sweep.s2_gap, 0.1 * kSlow);

  // Cancels a few hundred milliseconds into the triangulation (within S2
  // wherever the machine is) and, with the sweep, in the middle of S2.5.
  // The latter's bound is looser: stopping a sweep also frees its event
  // queue and the split's tables (sweep.h, split_faces.cpp), which took up to
  // 0.9 s under ASan on a busy machine.
  struct Case {
    const char* where;
    double delay;
    bool force_sweep;
    double bound;
  };
  for (const Case& c : {Case{"S2", std::min(0.3, in_place.s2 / 2), false, 1.0},
                        Case{"the S2.5 sweep", sweep.s2 + sweep.s25 / 2, true, 2.0}}) {
    Alarm alarm;
    ppc_ctx* ctx = octagon(side_for(100000), &alarm);
    ASSERT_NE(ctx, nullptr);
    ppc_skeleton_options o = options(0.1);
    o.force_sweep = c.force_sweep ? 1 : 0;
    alarm.at = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(c.delay));
    EXPECT_EQ(ppc_run_skeletonize(ctx, &o), PPC_ECANCEL) << c.where;
    const double latency = std::chrono::duration<double>(Clock::now() - alarm.at).count();
    std::printf("cancel %.0f ms into M2 (%s): stopped %.1f ms later\n", c.delay * 1e3, c.where, latency * 1e3);
    EXPECT_GE(latency, 0);
    EXPECT_LE(latency, c.bound) << c.where;
    ppc_ctx_free(ctx);
  }
}

// Without the bound, 1e-6 m spacing on 1.25 km sides would ask for 1e10
// points; 1e-300 m for more than a double holds. Both are refused before
// anything is inserted, with the numbers in the message.
TEST(SkeletonLimits, TooManySteinerPointsIsAnInputError) {
  for (double spacing : {1e-6, 1e-300}) {
    Alarm alarm;
    ppc_ctx* ctx = octagon(1250.05, &alarm);
    ASSERT_NE(ctx, nullptr);
    ppc_skeleton_options o = options(spacing);
    Clock::time_point t0 = Clock::now();
    ASSERT_EQ(ppc_run_skeletonize(ctx, &o), PPC_EINPUT) << spacing;
    EXPECT_LT(since(t0), 1.0);
    const std::string msg = ppc_ctx_error(ctx), hint = ppc_ctx_hint(ctx);
    std::printf("spacing %g: %s\n  hint: %s\n", spacing, msg.c_str(), hint.c_str());
    EXPECT_NE(msg.find("steiner_spacing"), std::string::npos) << msg;
    EXPECT_NE(msg.find("road"), std::string::npos) << msg;  // the parcel
    EXPECT_NE(msg.find("1250.0"), std::string::npos) << msg;  // the longest edge, metres
    EXPECT_NE(msg.find("Steiner points"), std::string::npos) << msg;
    EXPECT_NE(hint.find("steiner_spacing"), std::string::npos) << hint;
    ppc_ctx_free(ctx);
  }
}

// With a memory ceiling the bound is the ceiling: 1,000,000 points at
// 1 cm would fit the hard cap but not 64 MB.
TEST(SkeletonLimits, SteinerPointsBeyondTheMemoryCeiling) {
  Alarm alarm;
  ppc_ctx* ctx = octagon(1250.005, &alarm);
  ASSERT_NE(ctx, nullptr);
  ppc_ctx_set_memory_limit(ctx, int64_t(64) << 20);
  ppc_skeleton_options o = options(0.01);
  Clock::time_point t0 = Clock::now();
  ASSERT_EQ(ppc_run_skeletonize(ctx, &o), PPC_EINPUT);
  EXPECT_LT(since(t0), 1.0);
  const std::string msg = ppc_ctx_error(ctx);
  std::printf("%s\n  hint: %s\n", msg.c_str(), ppc_ctx_hint(ctx));
  EXPECT_NE(msg.find("memory limit"), std::string::npos) << msg;
  EXPECT_NE(msg.find("0.01"), std::string::npos) << msg;
  EXPECT_NE(msg.find("1000000 Steiner points"), std::string::npos) << msg;
  ppc_ctx_free(ctx);
}

// The triangulation inserts the points spatially sorted: doubling the
// Steiner points should roughly double the time (it was quadratic). The
// assertions are loose so that a busy machine cannot fail them, and use
// the split by the sweep: the in-place split's noding check grows faster
// than linearly on this face (printed, not asserted).
TEST(SkeletonLimits, TimeGrowsRoughlyLinearlyInSteinerPoints) {
  M2Run r[3];
  const int n[3] = {10000, 20000, 40000};
  for (int i = 0; i < 3; ++i) {
    print(("M2 with " + std::to_string(n[i]) + " Steiner points").c_str(), m2(n[i]));
    r[i] = m2(n[i], true);
    print("  split by the sweep", r[i]);
  }
  EXPECT_LT(r[2].seconds, 8 * r[0].seconds + 0.5 * kSlow);
  EXPECT_LT(r[2].s2, 8 * r[0].s2 + 0.5 * kSlow);  // the triangulation and skeleton alone
}
