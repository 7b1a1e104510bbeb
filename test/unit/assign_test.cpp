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

namespace {

// the postcode set of the face holding parcel `id`
std::vector<std::string> code_at(const Model& m, const std::string& id) {
  for (const FaceInfo& f : m.faces)
    if (f.parcel >= 0 && m.parcels[f.parcel].id == id) return f.code >= 0 ? m.codes[f.code] : std::vector<std::string>{};
  ADD_FAILURE() << "no face holds parcel " << id;
  return {};
}

// Two rows of cells 10 m wide: the top row's parcels with the given codes
// ("" none), the bottom row without address (u1, u2, ...); cells are
// added left to right, or right to left.
void two_rows(Loader& l, const std::vector<std::string>& top, bool reversed) {
  const int k = static_cast<int>(top.size());
  for (int j = 0; j < k; ++j) {
    const int i = reversed ? k - 1 - j : j;
    add_rect(l, 10 * i, 10, 10 * i + 10, 20);
    add_rect(l, 10 * i, 0, 10 * i + 10, 10);
    if (top[i].empty())
      add_parcel(l, "t" + std::to_string(i + 1), 10 * i + 5, 15);
    else
      add_parcel(l, "t" + std::to_string(i + 1), 10 * i + 5, 15, {top[i]});
    add_parcel(l, "u" + std::to_string(i + 1), 10 * i + 5, 5);
  }
}

size_t regions_parts(Model& m) {
  assign_face_ids(m);
  MergeResult mr = merge(m);
  size_t parts = 0;
  for (const auto& r : mr.regions) parts += static_cast<size_t>(r.parts);
  return parts;
}

}  // namespace

TEST(ConnectParts, AFaceBetweenTwoPartsJoinsThem) {
  // P Q P over three faces without address: u2 takes Q in M3 (from the Q
  // above it) and cuts P in two; connect_parts gives it P (rule 2)
  Model m;
  Loader l(m);
  two_rows(l, {"1000AA", "1000BB", "1000AA"}, false);
  l.build();
  assign(m);
  EXPECT_EQ(code_at(m, "u2"), std::vector<std::string>{"1000BB"});
  ConnectStats st = connect_parts(m);
  EXPECT_EQ(st.parts_before, 3u);
  EXPECT_EQ(st.parts_after, 2u);
  EXPECT_EQ(st.faces_moved, 1u);
  EXPECT_EQ(code_at(m, "u2"), std::vector<std::string>{"1000AA"});
  EXPECT_EQ(code_at(m, "t2"), std::vector<std::string>{"1000BB"});  // addressed: never moves
  EXPECT_EQ(regions_parts(m), 2u);
}

TEST(ConnectParts, ACorridorOfSeveralFaces) {
  // P Q Q P: u2 and u3 take Q; no single face joins P's parts, the corridor
  // u2-u3 does (rule 3), and Q stays whole through t2-t3
  for (bool reversed : {false, true}) {
    Model m;
    Loader l(m);
    two_rows(l, {"1000AA", "1000BB", "1000BB", "1000AA"}, reversed);
    l.build();
    assign(m);
    ConnectStats st = connect_parts(m);
    EXPECT_EQ(st.corridors, 1u) << reversed;
    EXPECT_EQ(st.parts_after, 2u) << reversed;
    for (const char* u : {"u1", "u2", "u3", "u4"}) EXPECT_EQ(code_at(m, u), std::vector<std::string>{"1000AA"}) << u;
    for (const char* t : {"t2", "t3"}) EXPECT_EQ(code_at(m, t), std::vector<std::string>{"1000BB"}) << t;
  }
}

TEST(ConnectParts, APartWithoutAddressGoesWhole) {
  // u2 is given R by hand (as an unreachable group seeded far away could
  // be): a part without address of a set that has another part; it goes
  // to P, which it joins (rule 1)
  Model m;
  Loader l(m);
  two_rows(l, {"1000AA", "", "1000AA"}, false);
  add_rect(l, 100, 0, 110, 10);
  add_parcel(l, "r", 105, 5, {"1000RR"});
  l.build();
  assign(m);
  int32_t r_code = -1;
  for (const FaceInfo& f : m.faces)
    if (f.parcel >= 0 && m.parcels[f.parcel].id == "r") r_code = f.code;
  ASSERT_GE(r_code, 0);
  for (FaceInfo& f : m.faces)
    if (f.parcel >= 0 && (m.parcels[f.parcel].id == "u2" || m.parcels[f.parcel].id == "t2")) f.code = r_code;
  ConnectStats st = connect_parts(m);
  EXPECT_EQ(st.parts_moved, 1u);
  EXPECT_EQ(code_at(m, "u2"), std::vector<std::string>{"1000AA"});
  EXPECT_EQ(code_at(m, "t2"), std::vector<std::string>{"1000AA"});
  EXPECT_EQ(code_at(m, "r"), std::vector<std::string>{"1000RR"});
  EXPECT_EQ(regions_parts(m), 2u);
}

TEST(ConnectParts, NothingToJoinChangesNothing) {
  Model m;
  Loader l(m);
  two_rows(l, {"1000AA", "1000BB", "1000CC"}, false);
  l.build();
  assign(m);
  std::vector<int32_t> before;
  for (const FaceInfo& f : m.faces) before.push_back(f.code);
  ConnectStats st = connect_parts(m);
  EXPECT_EQ(st.parts_before, st.parts_after);
  EXPECT_EQ(st.parts_moved + st.faces_moved + st.corridors, 0u);
  for (size_t i = 0; i < m.faces.size(); ++i) EXPECT_EQ(m.faces[i].code, before[i]);
}
