#include <gtest/gtest.h>

#include "helpers.h"
#include "output.h"

using namespace ppc;
using namespace ppc::test;

namespace {

// Two squares side by side sharing one edge, given once; a third parcel row
// that lies outside.
void two_squares(Loader& l) {
  add_edge(l, {{0, 0}, {10, 0}, {20, 0}, {20, 10}, {10, 10}, {0, 10}, {0, 0}});
  add_edge(l, {{10, 0}, {10, 10}});
}

}  // namespace

TEST(Load, TwoSquaresTwoFaces) {
  Model m;
  Loader l(m);
  two_squares(l);
  add_parcel(l, "B", 15, 5, {"1234AB"});
  add_parcel(l, "A", 5, 5, {});
  l.build();
  EXPECT_EQ(m.faces.size(), 2u);
  EXPECT_EQ(stat(m, "parcels_located"), 2);
  assign_face_ids(m);
  auto rows = face_rows(m);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].parcel_id, "A");  // ids follow parcel ids
  EXPECT_EQ(rows[0].origin, FaceOrigin::Unaddressed);
  EXPECT_EQ(rows[1].parcel_id, "B");
  EXPECT_EQ(m.codes[rows[1].code], std::vector<std::string>{"1234AB"});
  EXPECT_NEAR(rows[0].area, 100.0, 1e-9);
}

TEST(Load, DuplicateAndOverlappingEdgesAreMerged) {
  Model m;
  Loader l(m);
  two_squares(l);
  add_edge(l, {{10, 10}, {10, 0}});  // the shared edge again, reversed
  add_edge(l, {{10, 2}, {10, 8}});   // overlapping part of it
  add_parcel(l, "A", 5, 5);
  add_parcel(l, "B", 15, 5);
  l.build();
  EXPECT_EQ(m.faces.size(), 2u);
  EXPECT_EQ(stat(m, "duplicate_segments"), 1);
}

TEST(Load, CrossingsAreNodedAndDanglingEdgesRemoved) {
  Model m;
  Loader l(m);
  add_rect(l, 0, 0, 10, 10);
  add_edge(l, {{0, 0}, {10, 10}});   // diagonal
  add_edge(l, {{0, 10}, {10, 0}});   // crossing it, no shared vertex
  add_edge(l, {{10, 5}, {15, 5}});   // dangling outside
  add_edge(l, {{2, 1}, {3, 1}});     // dangling inside a face
  add_parcel(l, "S", 5, 1);
  add_parcel(l, "N", 5, 9);
  add_parcel(l, "W", 1, 5);
  add_parcel(l, "E", 9, 5);
  l.build();
  EXPECT_EQ(m.faces.size(), 4u);
  EXPECT_EQ(stat(m, "crossings_noded"), 1);
  EXPECT_EQ(stat(m, "dangling_edges_removed"), 2);
  EXPECT_EQ(stat(m, "parcels_located"), 4);
}

TEST(Load, ReportsOutsideOnBoundarySharedAndEmptyFaces) {
  Model m;
  Loader l(m);
  two_squares(l);
  add_rect(l, 30, 0, 40, 10);
  add_parcel(l, "A", 5, 5, {"1111AA"});
  add_parcel(l, "A2", 6, 6, {"2222BB"});  // same face as A
  add_parcel(l, "B", 10, 5);              // on the shared edge
  add_parcel(l, "C", 100, 100);           // outside
  l.build();
  EXPECT_EQ(stat(m, "parcels_located"), 1);
  EXPECT_EQ(stat(m, "parcels_sharing_a_face"), 1);
  EXPECT_EQ(stat(m, "parcels_on_boundary"), 1);
  EXPECT_EQ(stat(m, "parcels_outside"), 1);
  EXPECT_EQ(stat(m, "faces_without_parcel"), 2);
  assign_face_ids(m);
  auto rows = face_rows(m);
  // A's face carries the postcodes of both parcels in it
  EXPECT_EQ(rows[0].parcel_id, "A");
  EXPECT_EQ(m.codes[rows[0].code], (std::vector<std::string>{"1111AA", "2222BB"}));
}

// Parcel points on an edge, an input vertex, a constructed crossing, an edge
// that L1 removes, twice the same point, outside: each is counted where it
// lies on the final arrangement, and the points leave no trace in it.
TEST(Load, ParcelPointsOnEdgesVerticesCrossingsAndRemovedEdges) {
  auto edges = [](Loader& l) {
    add_rect(l, 0, 0, 10, 10);
    add_edge(l, {{0, 0}, {10, 10}});  // diagonal
    add_edge(l, {{0, 10}, {10, 0}});  // crossing it at (5, 5), no shared vertex
    add_edge(l, {{2, 1}, {4, 1}});    // dangling inside the south face
  };
  Model bare;
  {
    Loader l(bare);
    edges(l);
    add_parcel(l, "far", 100, 100);
    l.build();
  }
  Model m;
  Loader l(m);
  edges(l);
  add_parcel(l, "S", 5, 0.5, {"1111AA"});
  add_parcel(l, "on_edge", 7, 0);         // inside the bottom edge
  add_parcel(l, "on_vertex", 10, 0);      // an input end point
  add_parcel(l, "on_crossing", 5, 5);     // the constructed crossing
  add_parcel(l, "on_dangling", 3, 1);     // on an edge that L1 removes: then inside the south face
  add_parcel(l, "N", 5, 9.5);
  add_parcel(l, "N2", 5, 9.5);            // the same point as N
  add_parcel(l, "outside", -1, 5);
  l.build();
  EXPECT_EQ(m.arr.number_of_vertices(), bare.arr.number_of_vertices());
  EXPECT_EQ(m.arr.number_of_edges(), bare.arr.number_of_edges());
  EXPECT_EQ(m.arr.number_of_faces(), bare.arr.number_of_faces());
  for (auto v = m.arr.vertices_begin(); v != m.arr.vertices_end(); ++v) EXPECT_FALSE(v->is_isolated());
  EXPECT_EQ(stat(m, "crossings_noded"), 1);  // the points made none
  EXPECT_EQ(stat(m, "dangling_edges_removed"), 1);
  EXPECT_EQ(stat(m, "parcels_on_boundary"), 3);
  EXPECT_EQ(stat(m, "parcels_outside"), 1);
  EXPECT_EQ(stat(m, "parcels_located"), 2);         // S, N
  EXPECT_EQ(stat(m, "parcels_sharing_a_face"), 2);  // N2 with N, on_dangling with S
  assign_face_ids(m);
  auto rows = face_rows(m);
  ASSERT_EQ(rows.size(), 4u);
  size_t with_s = 0;
  for (const auto& r : rows) {
    if (r.parcel_id != "S") continue;
    ++with_s;
    EXPECT_EQ(m.codes[r.code], std::vector<std::string>{"1111AA"});
  }
  EXPECT_EQ(with_s, 1u);
}

TEST(Load, HolesAreInnerRings) {
  Model m;
  Loader l(m);
  add_rect(l, 0, 0, 100, 100);
  add_rect(l, 40, 40, 60, 60);
  add_parcel(l, "outer", 10, 10, {}, true, "41");
  add_parcel(l, "inner", 50, 50, {"1234AB"});
  l.build();
  assign_face_ids(m);
  auto rows = face_rows(m);
  ASSERT_EQ(rows.size(), 2u);
  const FaceRow& outer = rows[1].parcel_id == "outer" ? rows[1] : rows[0];
  EXPECT_NEAR(outer.area, 10000 - 400, 1e-6);
  EXPECT_TRUE(outer.infrastructure);
  WkbGeometry g = read_wkb(outer.wkb.data(), outer.wkb.size());
  EXPECT_EQ(g.type, 3u);
}

TEST(Load, SelfTouchingRingBecomesValidPolygon) {
  // An outer face whose boundary touches itself: a square with a notch
  // triangle hole that touches the boundary at one vertex.
  Model m;
  Loader l(m);
  add_rect(l, 0, 0, 10, 10);
  add_edge(l, {{0, 5}, {4, 4}, {4, 6}, {0, 5}});
  add_parcel(l, "big", 8, 5);
  add_parcel(l, "notch", 3, 5);
  l.build();
  assign_face_ids(m);
  auto rows = face_rows(m);
  ASSERT_EQ(rows.size(), 2u);
  const FaceRow& big = rows[0];
  EXPECT_EQ(big.parcel_id, "big");
  EXPECT_NEAR(big.area, 100 - 4, 1e-9);
}

TEST(Load, SameInputAnyOrderSameFaces) {
  auto build = [](bool reversed) {
    Model m;
    Loader l(m);
    std::vector<std::vector<XY>> edges = {{{0, 0}, {10, 0}}, {{10, 0}, {10, 10}}, {{10, 10}, {0, 10}},
                                          {{0, 10}, {0, 0}}, {{5, 0}, {5, 10}},   {{0, 5}, {10, 5}}};
    if (reversed) std::reverse(edges.begin(), edges.end());
    for (auto& e : edges) add_edge(l, e);
    std::vector<std::pair<std::string, XY>> ps = {{"a", {2, 2}}, {"b", {7, 2}}, {"c", {2, 7}}, {"d", {7, 7}}};
    if (reversed) std::reverse(ps.begin(), ps.end());
    for (auto& p : ps) add_parcel(l, p.first, p.second.x, p.second.y, {"9999ZZ"});
    l.build();
    assign_face_ids(m);
    return face_rows(m);
  };
  auto a = build(false), b = build(true);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].parcel_id, b[i].parcel_id);
    EXPECT_EQ(a[i].wkb, b[i].wkb);
  }
}

TEST(Load, InputErrors) {
  {
    Model m;
    Loader l(m);
    auto w = WkbWriter(0).linestring({{0, 0}, {1, 1}});
    EXPECT_THROW(l.add_edge(w.data(), w.size(), "r"), InputError);  // no SRID
  }
  {
    Model m;
    Loader l(m);
    add_edge(l, {{0, 0}, {1, 1}});
    auto w = WkbWriter(4326).linestring({{0, 0}, {1, 2}});
    EXPECT_THROW(l.add_edge(w.data(), w.size(), "r"), InputError);  // mixed SRID
    auto pt = WkbWriter(28992).point({1, 1});
    EXPECT_THROW(l.add_edge(pt.data(), pt.size(), "r"), InputError);  // wrong type
    auto huge = WkbWriter(28992).linestring({{0, 0}, {1e300, 1}});
    EXPECT_THROW(l.add_edge(huge.data(), huge.size(), "r"), InputError);
  }
  {
    Model m;
    Loader l(m);
    add_rect(l, 0, 0, 1, 1);
    add_parcel(l, "x", 0.5, 0.5);
    add_parcel(l, "x", 0.6, 0.5);
    EXPECT_THROW(l.build(), InputError);  // duplicate id
  }
  {
    Model m;
    Loader l(m);
    add_parcel(l, "x", 0.5, 0.5);
    EXPECT_THROW(l.build(), InputError);  // no edges
  }
}

TEST(Load, CancelIsHonoured) {
  Model m;
  m.interrupted = [] { return true; };
  Loader l(m);
  add_rect(l, 0, 0, 1, 1);
  add_parcel(l, "x", 0.5, 0.5);
  EXPECT_THROW(l.build(), Cancelled);
}
