// M4 (merge and Q, paper section 2.4) on small hand-made towns.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "assign.h"
#include "merge.h"
#include "skeletonize.h"
#include "towns.h"

using namespace ppc;
using namespace ppc::test;

TEST(Merge, DisjointPartsAreCountedAndHolesKept) {
  // A ring of 1000AA around 2000AA, and a separate 1000AA square.
  Model m;
  Loader l(m);
  add_rect(l, 0, 0, 30, 30);
  add_rect(l, 10, 10, 20, 20);
  add_rect(l, 40, 0, 50, 10);
  add_edge(l, {{0, 15}, {10, 15}});  // ring in two faces
  add_edge(l, {{20, 15}, {30, 15}});
  add_parcel(l, "ring1", 5, 5, {"1000AA"});
  add_parcel(l, "ring2", 5, 25, {"1000AA"});
  add_parcel(l, "core", 15, 15, {"2000AA"});
  add_parcel(l, "far", 45, 5, {"1000AA"});
  l.build();
  assign(m);
  MergeResult mr = merge(m);
  ASSERT_EQ(mr.regions.size(), 2u);
  EXPECT_EQ(mr.regions[0].parts, 2);
  EXPECT_EQ(mr.regions[0].faces, 3);
  EXPECT_NEAR(mr.regions[0].area, 900 - 100 + 100, 1e-9);
  size_t holes = 0;
  for (const Polygon& p : mr.regions[0].geom) holes += p.holes.size();
  EXPECT_EQ(holes, 1u);
}
