// Building footprints hold faces together (buildings.h; the paper's
// section 5.2, recommendation 5).
#include <gtest/gtest.h>

#include "assign.h"
#include "buildings.h"
#include "merge.h"
#include "output.h"
#include "towns.h"

using namespace ppc;
using namespace ppc::test;

namespace {

std::vector<std::vector<Point>> square(double x0, double y0, double x1, double y1) {
  return {{Point(x0, y0), Point(x1, y0), Point(x1, y1), Point(x0, y1), Point(x0, y0)}};
}

void add_building(Model& m, const std::string& id, std::vector<XY> shell) {
  Polygon p;
  p.shell = std::move(shell);
  p.shell.push_back(p.shell.front());
  const std::vector<uint8_t> wkb = WkbWriter(28992).polygon(p);
  add_footprint(m, id, wkb.data(), wkb.size(), "row " + id);
}

// the postcode set of the face with the parcel
std::string code_of(const Model& m, const std::string& parcel) {
  for (const FaceInfo& f : m.faces)
    if (f.parcel >= 0 && m.parcels[f.parcel].id == parcel)
      return f.code < 0 ? std::string("-") : m.codes[f.code].front();
  return "?";
}

// A (1000AA) shares 10 m with B (no address), C (1000BB) 20 m: M3 gives
// B 1000BB. G (no address) sits above A.
void row(Loader& l) {
  add_edge(l, {{0, 20}, {60, 20}, {60, 40}, {0, 40}, {0, 20}});
  add_edge(l, {{0, 30}, {20, 30}});
  add_edge(l, {{20, 20}, {20, 40}});
  add_edge(l, {{40, 20}, {40, 40}});
  add_parcel(l, "A", 10, 25, {"1000AA"});
  add_parcel(l, "G", 10, 35);
  add_parcel(l, "B", 30, 30);
  add_parcel(l, "C", 50, 30, {"1000BB"});
}

}  // namespace

TEST(Buildings, OverlapsIsAboutInteriors) {
  const auto a = square(0, 0, 2, 2);
  EXPECT_TRUE(overlaps(a, square(1, 1, 3, 3)));        // boundaries cross
  EXPECT_TRUE(overlaps(a, square(0.5, 0.5, 1, 1)));    // inside
  EXPECT_TRUE(overlaps(square(0.5, 0.5, 1, 1), a));    // around
  EXPECT_TRUE(overlaps(a, square(1, 0, 3, 2)));        // edges overlap, and a vertical edge inside
  EXPECT_FALSE(overlaps(a, square(2, 0, 4, 2)));       // a common edge only
  EXPECT_FALSE(overlaps(a, square(2, 2, 4, 4)));       // a common corner only
  EXPECT_FALSE(overlaps(a, square(3, 3, 4, 4)));       // apart
  EXPECT_FALSE(overlaps(a, square(2, 0.5, 3, 1.5)));   // touching along part of an edge
  // a hole: a square in the hole does not meet the ring around it
  auto ring = square(0, 0, 10, 10);
  ring.push_back({Point(3, 3), Point(3, 7), Point(7, 7), Point(7, 3), Point(3, 3)});
  EXPECT_FALSE(overlaps(ring, square(4, 4, 6, 6)));
  EXPECT_TRUE(overlaps(ring, square(2, 4, 4, 6)));
}

TEST(Buildings, AFootprintOverTwoParcelsGivesTheUnaddressedOneTheAddress) {
  for (bool with : {false, true}) {
    Model m;
    Loader l(m);
    row(l);
    if (with) add_building(m, "ab", {{15, 22}, {25, 22}, {25, 28}, {15, 28}});  // over A and B
    l.build();
    BuildingStats bs = glue_buildings(m);
    AssignStats st = assign(m);
    EXPECT_EQ(st.unassigned, 0u);
    EXPECT_EQ(code_of(m, "B"), with ? "1000AA" : "1000BB");
    EXPECT_EQ(code_of(m, "G"), "1000AA");
    EXPECT_EQ(bs.groups, with ? 1u : 0u);
    EXPECT_EQ(bs.fixed, with ? 1u : 0u);
    if (with) {
      // in the first round, as a neighbour would have been
      for (const FaceInfo& f : m.faces)
        if (f.parcel >= 0 && m.parcels[f.parcel].id == "B") {
          EXPECT_EQ(f.iteration, 1);
        }
    }
  }
}

TEST(Buildings, AGroupWithoutAddressGrowsAsOne) {
  // X and Y (no address) in the middle column: alone, X takes 1000BB (Q
  // and S, 10 m each, against P's 10 m) and Y 1000AA (P, 20 m). A
  // footprint over both holds them together: P's 30 m beat 1000BB's 20 m.
  for (bool with : {false, true}) {
    Model m;
    Loader l(m);
    add_edge(l, {{0, 0}, {10, 0}, {10, -10}, {20, -10}, {20, 0}, {30, 0}, {30, 30}, {0, 30}, {0, 0}});
    add_edge(l, {{10, 0}, {10, 30}});
    add_edge(l, {{20, 0}, {20, 30}});
    add_edge(l, {{10, 0}, {20, 0}});
    add_edge(l, {{10, 10}, {30, 10}});
    add_parcel(l, "P", 5, 15, {"1000AA"});
    add_parcel(l, "X", 15, 5);
    add_parcel(l, "Y", 15, 20);
    add_parcel(l, "Q", 25, 5, {"1000BB"});
    add_parcel(l, "R", 25, 20);
    add_parcel(l, "S", 15, -5, {"1000BB"});
    if (with) add_building(m, "xy", {{12, 6}, {18, 6}, {18, 14}, {12, 14}});
    l.build();
    BuildingStats bs = glue_buildings(m);
    EXPECT_EQ(bs.grown, with ? 1u : 0u);
    assign(m);
    EXPECT_EQ(code_of(m, "X"), with ? "1000AA" : "1000BB");
    EXPECT_EQ(code_of(m, "Y"), "1000AA");
  }
}

TEST(Buildings, AFootprintOverTwoAddressesIsReported) {
  Model m;
  Loader l(m);
  row(l);
  add_building(m, "ac", {{15, 22}, {45, 22}, {45, 28}, {15, 28}});  // over A, B and C
  l.build();
  BuildingStats bs = glue_buildings(m);
  EXPECT_EQ(bs.conflicts, 1u);
  ASSERT_EQ(m.anomalies.size(), 1u);
  EXPECT_EQ(m.anomalies[0].kind, "building_cut_unavoidable");
  EXPECT_NE(m.anomalies[0].detail.find("building ac reaches"), std::string::npos);
  assign(m);
  EXPECT_EQ(code_of(m, "B"), "1000BB");  // on its own, as without the footprint
}

TEST(Buildings, TheSameGroupsInAnyFootprintOrder) {
  std::vector<std::string> first;
  for (bool reversed : {false, true}) {
    Model m;
    Loader l(m);
    row(l);
    std::vector<std::pair<std::string, std::vector<XY>>> fps = {
        {"ab", {{15, 22}, {25, 22}, {25, 28}, {15, 28}}}, {"bc", {{35, 32}, {45, 32}, {45, 38}, {35, 38}}},
        {"g", {{2, 32}, {8, 32}, {8, 38}, {2, 38}}}};
    if (reversed) std::reverse(fps.begin(), fps.end());
    for (auto& [id, s] : fps) add_building(m, id, s);
    l.build();
    glue_buildings(m);
    assign(m);
    std::vector<std::string> codes;
    for (const char* p : {"A", "G", "B", "C"}) codes.push_back(code_of(m, p));
    if (!reversed)
      first = codes;
    else
      EXPECT_EQ(codes, first);
    ASSERT_EQ(m.anomalies.size(), 1u);  // ab and bc share B: A and C differ
  }
}

TEST(Buildings, BadFootprintsAreInputErrors) {
  Model m;
  Loader l(m);
  row(l);
  const std::vector<uint8_t> pt = point(1, 1);
  EXPECT_THROW(add_footprint(m, "p", pt.data(), pt.size(), "row 1"), InputError);
  Polygon p;
  p.shell = {{0, 0}, {1, 0}, {1, 1}, {0, 0}};
  const std::vector<uint8_t> other = WkbWriter(4326).polygon(p);
  EXPECT_THROW(add_footprint(m, "s", other.data(), other.size(), "row 2"), InputError);
  const std::vector<uint8_t> junk = {1, 2, 3};
  EXPECT_THROW(add_footprint(m, "j", junk.data(), junk.size(), "row 3"), InputError);
  // collapsed on the grid: ignored
  p.shell = {{0, 0}, {0.0001, 0}, {0.0001, 0.0001}, {0, 0}};
  const std::vector<uint8_t> tiny = WkbWriter(28992).polygon(p);
  add_footprint(m, "t", tiny.data(), tiny.size(), "row 4");
  EXPECT_TRUE(m.footprints.empty());
}

TEST(Buildings, AnUnreachableGroupIsSeededWhole) {
  // A (1000AA) alone; an island X | Y apart from it (the outside between):
  // the face of the island nearest to A is seeded with 1000AA; a footprint
  // over X and Y gives Y the postcode in the same round, not the next one
  for (bool with : {false, true}) {
    Model m;
    Loader l(m);
    add_rect(l, 0, 0, 10, 10);
    add_edge(l, {{20, 0}, {40, 0}, {40, 10}, {20, 10}, {20, 0}});
    add_edge(l, {{30, 0}, {30, 10}});
    add_parcel(l, "A", 5, 5, {"1000AA"});
    add_parcel(l, "X", 25, 5);
    add_parcel(l, "Y", 35, 5);
    if (with) add_building(m, "xy", {{27, 2}, {33, 2}, {33, 8}, {27, 8}});
    l.build();
    glue_buildings(m);
    AssignStats st = assign(m);
    EXPECT_EQ(st.unassigned, 0u);
    EXPECT_EQ(st.nearest, 1u);
    int32_t ix = -1, iy = -1;
    for (const FaceInfo& f : m.faces) {
      if (f.parcel < 0) continue;
      if (m.parcels[f.parcel].id == "X") ix = f.iteration;
      if (m.parcels[f.parcel].id == "Y") iy = f.iteration;
    }
    EXPECT_EQ(code_of(m, "Y"), "1000AA");
    EXPECT_EQ(iy, with ? ix : ix + 1);
  }
}
