// The batch region locator (locate.cpp) against a brute-force answer.
#include <gtest/gtest.h>

#include <algorithm>
#include <climits>
#include <random>

#include "../fuzz/fuzz_inputs.h"  // ppc_fuzz::brute_region
#include "locate.h"

using namespace ppc;

namespace {

Ring rect(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}, {x0, y0}}; }

}  // namespace

TEST(Locate, SquaresHolesAndBoundaries) {
  // region 1: [0,10]^2 with a hole [2,4]^2 that region 2 fills; region 3 next to 1
  std::vector<std::pair<int32_t, MultiPolygon>> regions = {
      {1, {Polygon{rect(0, 0, 10, 10), {rect(2, 2, 4, 4)}}}},
      {2, {Polygon{rect(2, 2, 4, 4), {}}}},
      {3, {Polygon{rect(10, 0, 20, 10), {}}, Polygon{rect(30, 0, 31, 1), {}}}},
  };
  RegionLocator loc;
  for (const auto& [id, mp] : regions) loc.add_region(id, mp);
  loc.build();
  EXPECT_EQ(loc.locate(1, 1), 1);
  EXPECT_EQ(loc.locate(3, 3), 2);
  EXPECT_EQ(loc.locate(15, 5), 3);
  EXPECT_EQ(loc.locate(30.5, 0.5), 3);  // second polygon of region 3
  EXPECT_EQ(loc.locate(25, 5), 0);      // between the polygons of 3
  EXPECT_EQ(loc.locate(-1, 5), 0);
  EXPECT_EQ(loc.locate(5, 11), 0);
  EXPECT_EQ(loc.locate(10, 5), 1);  // on the shared edge: the lowest id
  EXPECT_EQ(loc.locate(2, 3), 1);   // on the hole's edge
  EXPECT_EQ(loc.locate(10, 10), 1); // a shared corner
  EXPECT_EQ(loc.locate(20, 5), 3);  // on the outline
  EXPECT_EQ(loc.locate(std::nan(""), 1), 0);
}

TEST(Locate, AgreesWithBruteForceOnARandomPartition) {
  // a 12 x 9 grid of cells with jittered corners, grouped into regions by
  // a random label; each region is the multipolygon of its cells
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> jit(-0.3, 0.3);
  const int nx = 12, ny = 9;
  std::vector<std::vector<XY>> corner(nx + 1, std::vector<XY>(ny + 1));
  for (int i = 0; i <= nx; ++i)
    for (int j = 0; j <= ny; ++j)
      corner[i][j] = {i * 10.0 + (i > 0 && i < nx ? jit(rng) : 0), j * 10.0 + (j > 0 && j < ny ? jit(rng) : 0)};
  std::uniform_int_distribution<int> label(1, 7);
  std::vector<std::pair<int32_t, MultiPolygon>> regions;
  for (int32_t id = 1; id <= 7; ++id) regions.push_back({id, {}});
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      Ring r = {corner[i][j], corner[i + 1][j], corner[i + 1][j + 1], corner[i][j + 1], corner[i][j]};
      regions[label(rng) - 1].second.push_back(Polygon{r, {}});
    }
  RegionLocator loc;
  for (const auto& [id, mp] : regions) loc.add_region(id, mp);
  loc.build();
  std::uniform_real_distribution<double> ux(-5, 125), uy(-5, 95);
  size_t n = 0;
  for (int k = 0; k < 20000; ++k) {
    double x = ux(rng), y = uy(rng);
    ASSERT_EQ(loc.locate(x, y), ppc_fuzz::brute_region(regions, x, y)) << x << " " << y;
    ++n;
  }
  // every corner (boundary points) and every edge midpoint
  for (int i = 0; i <= nx; ++i)
    for (int j = 0; j <= ny; ++j) {
      const XY& c = corner[i][j];
      ASSERT_EQ(loc.locate(c.x, c.y), ppc_fuzz::brute_region(regions, c.x, c.y)) << i << " " << j;
      if (i < nx) {
        double mx = (c.x + corner[i + 1][j].x) / 2, my = (c.y + corner[i + 1][j].y) / 2;
        ASSERT_EQ(loc.locate(mx, my), ppc_fuzz::brute_region(regions, mx, my));
      }
      // points on the horizontal line through a corner (the half-open rule)
      ASSERT_EQ(loc.locate(c.x - 3.7, c.y), ppc_fuzz::brute_region(regions, c.x - 3.7, c.y));
      n += 3;
    }
  EXPECT_GT(n, 20000u);
  EXPECT_GT(loc.uniform_cells(), 0u);
}

TEST(Locate, EmptyAndMisuse) {
  RegionLocator empty;
  empty.build();
  EXPECT_EQ(empty.locate(0, 0), 0);
  RegionLocator loc;
  EXPECT_THROW(loc.add_region(0, {}), std::invalid_argument);
  EXPECT_THROW(loc.locate(0, 0), std::logic_error);
}

namespace {

using Regions = std::vector<std::pair<int32_t, MultiPolygon>>;

// The locator's answers equal the brute force's on the points given.
void expect_brute(const RegionLocator& loc, const Regions& regions, const std::vector<XY>& pts) {
  for (const XY& p : pts) ASSERT_EQ(loc.locate(p.x, p.y), ppc_fuzz::brute_region(regions, p.x, p.y)) << p.x << " " << p.y;
}

std::vector<XY> random_points(std::mt19937& rng, double x0, double y0, double x1, double y1, int n) {
  // (x1 - x0) may overflow: interpolate
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<XY> out;
  for (int k = 0; k < n; ++k) {
    const double s = u(rng), t = u(rng);
    out.push_back({x0 * (1 - s) + x1 * s, y0 * (1 - t) + y1 * t});
  }
  return out;
}

// issue 15, crash 2: 92,801 points zig-zagging between two opposite corners
// of the ring's bounding box; every edge's bounding box covers the grid.
Regions zigzag() {
  Ring r;
  for (int k = 0; k < 92801; ++k) r.push_back(k % 2 ? XY{1000 - k * 1e-4, 1000} : XY{k * 1e-4, 0});
  r.push_back(r.front());
  return {{1, {Polygon{r, {}}}}, {2, {Polygon{rect(-10, -10, 1010, 1010), {}}}}};
}

}  // namespace

TEST(Locate, ZigZagRingStaysWithinTheBudget) {
  const Regions regions = zigzag();
  std::mt19937 rng(7);
  std::vector<XY> pts = random_points(rng, -20, -20, 1020, 1020, 200);
  // near the diagonal, where the ring is
  for (XY p : random_points(rng, 0, 0, 1000, 1000, 100)) pts.push_back({p.x, p.x + (p.y - 500) * 0.02});
  for (int k = 0; k < 92801; k += 1999) pts.push_back(regions[0].second[0].shell[static_cast<size_t>(k)]);
  std::vector<int32_t> expected;
  for (const XY& p : pts) expected.push_back(ppc_fuzz::brute_region(regions, p.x, p.y));
  // the default budget, and one that forces a coarser grid
  for (uint64_t budget : {uint64_t(0), uint64_t(8) << 20}) {
    RegionLocator loc;
    for (const auto& [id, mp] : regions) loc.add_region(id, mp);
    loc.build({}, budget);
    EXPECT_LE(loc.memory_bytes() - loc.edges() * 40, budget ? budget : RegionLocator::kDefaultBudget);
    for (size_t k = 0; k < pts.size(); ++k) ASSERT_EQ(loc.locate(pts[k].x, pts[k].y), expected[k]) << pts[k].x << " " << pts[k].y;
  }
}

TEST(Locate, TinyBudgetMeansOneCell) {
  const Regions regions = {{3, {Polygon{rect(0, 0, 10, 10), {rect(2, 2, 4, 4)}}}},
                           {5, {Polygon{rect(2, 2, 4, 4), {}}, Polygon{rect(10, 0, 20, 10), {}}}}};
  std::mt19937 rng(3);
  std::vector<XY> pts = random_points(rng, -1, -1, 21, 11, 2000);
  for (double x = -1; x <= 21; x += 0.5)
    for (double y = -1; y <= 11; y += 0.5) pts.push_back({x, y});  // vertices, edges, the half-open rule
  // the least budget that builds at all holds one cell, and answers right
  uint64_t least = 0;
  for (uint64_t budget = 1; budget < 4096 && least == 0; ++budget) {
    RegionLocator loc;
    for (const auto& [id, mp] : regions) loc.add_region(id, mp);
    try {
      loc.build({}, budget);
    } catch (const MemoryLimit& e) {
      if (budget == 100) {
        EXPECT_NE(std::string(e.what()).find("16 edges"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("budget of 100 bytes"), std::string::npos) << e.what();
      }
      continue;
    }
    least = budget;
    EXPECT_EQ(loc.columns(), 1);
    EXPECT_EQ(loc.rows(), 1);
    expect_brute(loc, regions, pts);
  }
  EXPECT_GT(least, 100u);
  EXPECT_LT(least, 4096u);
}

TEST(Locate, HugeCoordinates) {
  for (double s : {1e300, 1.7e308}) {
    // a square of side 2s about the origin (extent 2s overflows at 1.7e308)
    // with a slanted hole, and a triangle at the far corner
    const Regions regions = {
        {1, {Polygon{rect(-s, -s, s, s), {{{-s / 2, -s / 2}, {s / 3, -s / 4}, {0, s / 2}, {-s / 2, -s / 2}}}}}},
        {2, {Polygon{{{s / 2, s / 2}, {s, s / 2}, {s, s}, {s / 2, s / 2}}, {}}}},
    };
    RegionLocator loc;
    for (const auto& [id, mp] : regions) loc.add_region(id, mp);
    loc.build();
    std::mt19937 rng(11);
    std::vector<XY> pts = random_points(rng, -s, -s, s, s, 2000);
    pts.push_back({0, 0});
    pts.push_back({s, s});
    pts.push_back({-s, 0});
    pts.push_back({s / 2, s / 2});
    pts.push_back({0.75 * s, 0.75 * s});
    expect_brute(loc, regions, pts);
    EXPECT_EQ(loc.locate(0.9 * s, 0.6 * s), 1);  // region 2 lies inside region 1
    EXPECT_EQ(loc.locate(0.1 * s, 0.1 * s), 0);  // in the hole
    EXPECT_EQ(loc.locate(-0.9 * s, 0.9 * s), 1);
  }
}

TEST(Locate, NonFiniteCoordinatesAreRefused) {
  RegionLocator loc;
  loc.add_region(1, {Polygon{rect(0, 0, 10, 10), {}}});
  for (double bad : {std::nan(""), HUGE_VAL, -HUGE_VAL}) {
    Ring r = rect(0, 0, 20, 20);
    r[2].y = bad;
    EXPECT_THROW(loc.add_region(2, {Polygon{rect(30, 30, 40, 40), {}}, Polygon{r, {}}}), InputError);
    r = rect(0, 0, 20, 20);
    EXPECT_THROW(loc.add_region(3, {Polygon{r, {{{1, 1}, {bad, 2}, {2, 1}, {1, 1}}}}}), InputError);
  }
  EXPECT_EQ(loc.edges(), 4u);  // nothing of a refused call is kept
  loc.build();
  EXPECT_EQ(loc.locate(5, 5), 1);
  EXPECT_EQ(loc.locate(35, 35), 0);
  EXPECT_EQ(loc.locate(15, 15), 0);
}

TEST(Locate, RegionIdIntMax) {
  const Regions regions = {{INT32_MAX, {Polygon{rect(0, 0, 10, 10), {}}}}, {7, {Polygon{rect(10, 0, 20, 10), {}}}}};
  RegionLocator loc;
  for (const auto& [id, mp] : regions) loc.add_region(id, mp);
  loc.build();
  EXPECT_EQ(loc.locate(5, 5), INT32_MAX);
  EXPECT_EQ(loc.locate(0, 5), INT32_MAX);   // on its ring
  EXPECT_EQ(loc.locate(10, 5), 7);          // shared: the lower id
  std::mt19937 rng(5);
  expect_brute(loc, regions, random_points(rng, -1, -1, 21, 11, 3000));
}

TEST(Locate, DuplicateIdsAreSeparateRows) {
  // Two calls with id 4 whose squares overlap: a point in both is in 4 (as
  // two rows with region_id 4), not outside (as even-odd over one
  // multipolygon would say). Within one call, rings count even-odd.
  const Regions regions = {{4, {Polygon{rect(0, 0, 10, 10), {}}}},
                           {4, {Polygon{rect(5, 5, 15, 15), {}}}},
                           {2, {Polygon{rect(12, 0, 20, 4), {}}, Polygon{rect(14, 1, 16, 3), {}}}}};
  RegionLocator loc;
  for (const auto& [id, mp] : regions) loc.add_region(id, mp);
  loc.build();
  EXPECT_EQ(loc.locate(7, 7), 4);
  EXPECT_EQ(loc.locate(2, 2), 4);
  EXPECT_EQ(loc.locate(13, 13), 4);
  EXPECT_EQ(loc.locate(15, 2), 0);  // the second ring of the call with id 2 is a hole
  EXPECT_EQ(loc.locate(13, 2), 2);
  std::mt19937 rng(9);
  expect_brute(loc, regions, random_points(rng, -1, -1, 21, 16, 5000));
}

TEST(Locate, OverlappingRegionsAgreeWithBruteForce) {
  // Hand-written rows may overlap: random rectangles and triangles, many
  // overlapping, some nested, some identical. The lowest id wins.
  std::mt19937 rng(13);
  for (int round = 0; round < 20; ++round) {
    std::uniform_real_distribution<double> u(0, 100);
    std::uniform_int_distribution<int> id(1, 12), n(1, 40);
    Regions regions;
    const int m = n(rng);
    for (int k = 0; k < m; ++k) {
      double a = u(rng), b = u(rng), c = u(rng), d = u(rng);
      if (k % 3 == 2)
        regions.push_back({id(rng), {Polygon{{{a, b}, {c, d}, {a, d}, {a, b}}, {}}}});
      else
        regions.push_back({id(rng), {Polygon{rect(std::min(a, c), std::min(b, d), std::max(a, c), std::max(b, d)), {}}}});
      if (k % 7 == 3) regions.push_back(regions.back());
    }
    RegionLocator loc;
    for (const auto& [rid, mp] : regions) loc.add_region(rid, mp);
    loc.build();
    std::vector<XY> pts = random_points(rng, -1, -1, 101, 101, 3000);
    for (const auto& [rid, mp] : regions)
      for (const XY& p : mp[0].shell) pts.push_back(p), pts.push_back({p.x - 1.5, p.y}), pts.push_back({p.x, p.y + 0.25});
    expect_brute(loc, regions, pts);
  }
}
