// M3 (assign, paper section 2.3) on small hand-made towns.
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

TEST(Assign, GrowsInRoundsAndRecordsIterations) {
  // A | B | C in a row: A addressed, B and C not.
  Model m;
  Loader l(m);
  add_edge(l, {{0, 0}, {30, 0}, {30, 10}, {0, 10}, {0, 0}});
  add_edge(l, {{10, 0}, {10, 10}});
  add_edge(l, {{20, 0}, {20, 10}});
  add_parcel(l, "A", 5, 5, {"1000AA"});
  add_parcel(l, "B", 15, 5);
  add_parcel(l, "C", 25, 5);
  l.build();
  AssignStats st = assign(m);
  EXPECT_EQ(st.rounds, 2);
  EXPECT_EQ(st.assigned, 2u);
  assign_face_ids(m);
  auto rows = face_rows(m);
  EXPECT_EQ(rows[1].iteration, 1);
  EXPECT_EQ(rows[2].iteration, 2);
  EXPECT_NEAR(rows[2].q, 1 / std::sqrt(3.0), 1e-12);
  MergeResult mr = merge(m);
  ASSERT_EQ(mr.regions.size(), 1u);
  EXPECT_NEAR(mr.regions[0].area, 300, 1e-9);
  EXPECT_NEAR(mr.map_q, (1 + 1 / std::sqrt(2.0) + 1 / std::sqrt(3.0)) / 3, 1e-12);
}

TEST(Assign, LongestSharedBoundaryWinsAndTiesAreDeterministic) {
  // X (unaddressed) between P (shares 10 m) and Q (shares 20 m): Q wins.
  {
    Model m;
    Loader l(m);
    add_rect(l, 0, 0, 10, 10);    // X
    add_edge(l, {{0, 10}, {0, 20}, {10, 20}, {10, 10}});  // P above (shares 10)
    add_edge(l, {{10, 0}, {30, 0}, {30, 10}, {10, 10}});  // Q right (shares 10)...
    add_parcel(l, "X", 5, 5);
    add_parcel(l, "P", 5, 15, {"1000BB"});
    add_parcel(l, "Q", 20, 5, {"1000AA"});
    l.build();
    AssignStats st = assign(m);
    EXPECT_EQ(st.ties, 1u);  // 10 m each: the tie goes to 1000AA
    assign_face_ids(m);
    auto rows = face_rows(m);
    EXPECT_EQ(rows[2].parcel_id, "X");
    EXPECT_EQ(m.codes[rows[2].code], std::vector<std::string>{"1000AA"});
  }
  {
    Model m;
    Loader l(m);
    add_rect(l, 0, 0, 10, 10);
    add_edge(l, {{0, 10}, {0, 20}, {20, 20}, {20, 10}, {10, 10}});  // P shares 10
    add_edge(l, {{10, 0}, {20, 0}, {20, 10}});                      // Q shares 10 too, plus P|Q
    add_edge(l, {{0, 0}, {0, -10}, {10, -10}, {10, 0}});            // R below shares 10
    add_edge(l, {{10, -10}, {20, -10}, {20, 0}});                   // S below Q
    add_parcel(l, "X", 5, 5);
    add_parcel(l, "P", 5, 15, {"1000BB"});
    add_parcel(l, "Q", 15, 5, {"1000CC"});
    add_parcel(l, "R", 5, -5, {"1000BB"});
    add_parcel(l, "S", 15, -5, {"1000CC"});
    l.build();
    assign(m);
    assign_face_ids(m);
    auto rows = face_rows(m);
    EXPECT_EQ(rows[4].parcel_id, "X");
    EXPECT_EQ(m.codes[rows[4].code], std::vector<std::string>{"1000BB"});  // 20 m against 10 m
  }
}

TEST(Assign, IslandsStayWithoutPostcode) {
  Model m;
  Loader l(m);
  add_rect(l, 0, 0, 10, 10);
  add_rect(l, 20, 0, 30, 10);
  add_parcel(l, "A", 5, 5, {"1000AA"});
  add_parcel(l, "island", 25, 5);
  l.build();
  AssignStats st = assign(m, false, /*nearest=*/false);
  EXPECT_EQ(st.unassigned, 1u);
  MergeResult mr = merge(m);
  ASSERT_EQ(mr.regions.size(), 2u);
  EXPECT_EQ(mr.regions[1].code, -1);  // the unassigned region comes last
}

// Issue 16, item 3: by default an island region growing cannot reach takes
// the postcode of the nearest face with one, at its face nearest to it, in
// a round after all others; the rest of the island grows from there.
TEST(Assign, UnreachableIslandsTakeTheNearestPostcode) {
  Model m;
  Loader l(m);
  add_rect(l, 0, 0, 10, 10);      // A
  add_rect(l, 10, 0, 20, 10);     // B, next to it
  add_rect(l, 100, 0, 110, 10);   // far away
  add_rect(l, 23, 0, 33, 10);     // the island, 3 m from B
  add_rect(l, 33, 0, 43, 10);     // and its second parcel
  add_parcel(l, "A", 5, 5, {"1000AA"});
  add_parcel(l, "B", 15, 5, {"1000AB"});
  add_parcel(l, "F", 105, 5, {"1000FF"});
  add_parcel(l, "i1", 28, 5);
  add_parcel(l, "i2", 38, 5);
  l.build();
  assign_face_ids(m);
  AssignStats st = assign(m);
  EXPECT_EQ(st.unassigned, 0u);
  EXPECT_EQ(st.nearest, 1u);
  int seeded = 0;
  for (const FaceInfo& f : m.faces) {
    ASSERT_GE(f.code, 0);
    if (f.parcel >= 0 && m.parcels[f.parcel].id[0] == 'i') {
      EXPECT_EQ(m.codes[f.code], std::vector<std::string>{"1000AB"});
      if (m.parcels[f.parcel].id == "i1") {
        EXPECT_TRUE(f.nearest);
        EXPECT_EQ(f.iteration, 1);
        ++seeded;
      } else {
        EXPECT_FALSE(f.nearest);
        EXPECT_EQ(f.iteration, 2);  // grown from i1
      }
    }
  }
  EXPECT_EQ(seeded, 1);
  size_t reported = 0;
  for (const Anomaly& a : m.anomalies) reported += a.kind == "face_unreachable";
  EXPECT_EQ(reported, 1u);
}
