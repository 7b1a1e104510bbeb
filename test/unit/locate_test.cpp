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
