#include <gtest/gtest.h>

#include "helpers.h"
#include "output.h"
#include "pool.h"

#include <algorithm>
#include <cstring>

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

// The arrangement's points are doubles (Epick): a crossing between grid
// points is snap-rounded before the sweep (the traits flag it, the sweep
// stops), so every vertex is a grid point and the arrangement is valid.
TEST(Load, CrossingsBetweenGridPointsAreSnapRounded) {
  Model m;
  Loader l(m);
  add_rect(l, 0, 0, 3, 0.007);
  add_edge(l, {{0, 0}, {3, 0.007}});  // the diagonals cross at (1.5, 0.0035): half a grid unit off
  add_edge(l, {{0, 0.007}, {3, 0}});
  add_parcel(l, "far", 100, 100);
  l.build();
  EXPECT_TRUE(m.arr.is_valid());
  EXPECT_EQ(stat(m, "crossings_snap_rounded"), 1);
  EXPECT_EQ(stat(m, "crossings_noded"), 1);
  EXPECT_EQ(m.faces.size(), 4u);
  for (auto v = m.arr.vertices_begin(); v != m.arr.vertices_end(); ++v) {
    EXPECT_EQ(v->point().x(), std::floor(v->point().x()));
    EXPECT_EQ(v->point().y(), std::floor(v->point().y()));
  }
  // the crossing went to the centre of its pixel (1500, 3) or (1500, 4) mm
  size_t at_crossing = 0;
  for (auto v = m.arr.vertices_begin(); v != m.arr.vertices_end(); ++v) {
    const XY g = m.to_global(v->point());
    if (std::abs(g.x - 1.5) < 1e-9 && std::abs(g.y - 0.0035) <= 0.0005 + 1e-12) ++at_crossing;
  }
  EXPECT_EQ(at_crossing, 1u);
}

// Crossings with the extent: the extent does not move. An edge crossing it
// bends at a double point exactly on it, so the faces inside cover the
// extent exactly (a slanted extent side, crossings off the grid).
TEST(Load, TheExtentStaysExactWhereEdgesCrossIt) {
  Model m;
  Loader l(m);
  add_rect(l, -5, -5, 25, 25);
  for (double y : {3.0001, 7.0003, 11.0007}) add_edge(l, {{-5, y}, {25, y + 0.0011}});
  add_edge(l, {{4.0003, -5}, {4.0017, 25}});
  // a triangle with a slanted side
  auto clip = WkbWriter(28992).polygon({{{0, 0}, {20, 0}, {0, 13}, {0, 0}}, {}});
  l.add_extent(clip.data(), clip.size(), "clip");
  add_parcel(l, "p", 1, 1, {"1111AA"});
  l.build();
  EXPECT_TRUE(m.arr.is_valid());
  EXPECT_GE(stat(m, "crossings_on_the_extent"), 6);
  const Point a(0 - double(m.ox), 0 - double(m.oy)), b(20000 - double(m.ox), 0 - double(m.oy)),
      c(0 - double(m.ox), 13000 - double(m.oy));
  double area = 0;
  size_t on_slant = 0;
  for (auto e = m.arr.halfedges_begin(); e != m.arr.halfedges_end(); ++e) {
    if (!e->data().extent) continue;
    const Point &p = e->source()->point(), &q = e->target()->point();
    // every extent edge lies exactly on a side of the triangle
    const bool ok = (CGAL::collinear(a, b, p) && CGAL::collinear(a, b, q)) ||
                    (CGAL::collinear(b, c, p) && CGAL::collinear(b, c, q)) ||
                    (CGAL::collinear(c, a, p) && CGAL::collinear(c, a, q));
    EXPECT_TRUE(ok) << p << " " << q;
    if (CGAL::collinear(b, c, p) && p != b && p != c) ++on_slant;
  }
  EXPECT_GE(on_slant, 3u);  // the three lines meet the slanted side between grid points
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f)
    if (!f->is_unbounded() && f->data().info >= 0) {
      auto h = f->outer_ccb(), e = h;
      double s = 0;
      do s += h->source()->point().x() * h->target()->point().y() - h->target()->point().x() * h->source()->point().y();
      while (++h != e);
      area += s / 2;
    }
  EXPECT_NEAR(area, 20000.0 * 13000.0 / 2, 1e-3);  // grid units squared
}

// A dangling segment that crosses a slanted edge between grid points makes
// snap rounding bend that edge; removing it rounds the rest again, as if it
// had never been there: the faces are byte for byte those without it.
TEST(Load, ADanglingSegmentsSnapRoundingLeavesNoTrace) {
  auto run = [](bool dirty) {
    Model m;
    Loader l(m);
    add_rect(l, 0, 0, 10, 10);
    add_edge(l, {{0, 3}, {10, 3.007}});
    add_edge(l, {{0, 7.001}, {10, 7.004}});  // crosses the one below at (5, 7.0025): between grid points
    add_edge(l, {{0, 7.004}, {10, 7.001}});
    if (dirty) add_edge(l, {{5.001, 2}, {5.004, 3.5}});  // crosses y = 3 + 0.0007 x between grid points
    add_parcel(l, "s", 1, 1, {"1111AA"});
    add_parcel(l, "n", 5, 5, {"1111AB"});
    l.build();
    EXPECT_TRUE(m.arr.is_valid());
    assign_face_ids(m);
    std::vector<std::vector<uint8_t>> out;
    for (auto& r : face_rows(m)) out.push_back(r.wkb.bytes());
    return std::make_tuple(out, stat(m, "dangling_edges_removed"), stat(m, "crossings_snap_rounded"));
  };
  const auto clean = run(false), dirty = run(true);
  EXPECT_EQ(std::get<1>(clean), 0);
  EXPECT_EQ(std::get<1>(dirty), 2);  // (edges: its two pieces)
  EXPECT_EQ(std::get<2>(clean), 1);  // the pair at y = 7
  EXPECT_EQ(std::get<2>(dirty), 2);
  EXPECT_EQ(std::get<0>(dirty), std::get<0>(clean));
}

// The DCEL's record pool (pool.h): records of one size come from its
// blocks, freed ones are reused last in first out, sizes do not mix, and
// an allocator carries its pool. (Under ASan the arrangement does not use
// it; this tests it directly.)
TEST(Pool, RecordsAreCarvedReusedAndKeptApartBySize) {
  RecordPool pool;
  std::vector<void*> a;
  for (int i = 0; i < 10000; ++i) a.push_back(pool.allocate(48));
  std::vector<void*> sorted(a);
  std::sort(sorted.begin(), sorted.end());
  EXPECT_TRUE(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end());
  EXPECT_EQ(pool.blocks(), 1u);  // 480,000 bytes in one 1 MiB block
  for (void* p : a) std::memset(p, 0xab, 48);
  pool.deallocate(a[5], 48);
  pool.deallocate(a[7], 48);
  void* other = pool.allocate(80);  // another size: not a freed 48-byte record
  EXPECT_NE(other, a[5]);
  EXPECT_NE(other, a[7]);
  EXPECT_EQ(pool.allocate(48), a[7]);
  EXPECT_EQ(pool.allocate(48), a[5]);
  for (int i = 0; i < 30000; ++i) (void)pool.allocate(96);
  EXPECT_GE(pool.blocks(), 3u);
  PoolScope scope(&pool);
  PoolAllocator<double[8]> alloc;  // 64 bytes
  PoolScopeEnd end(scope);
  EXPECT_EQ(alloc.pool(), &pool);
  EXPECT_EQ(RecordPool::current(), nullptr);
  PoolAllocator<double[8]> plain;
  EXPECT_EQ(plain.pool(), nullptr);
  EXPECT_FALSE(alloc == plain);
  auto* p = alloc.allocate(1);
  auto* q = plain.allocate(1);
  (*p)[7] = 1, (*q)[7] = 2;
  alloc.deallocate(p, 1);
  plain.deallocate(q, 1);
}

TEST(Load, ASliverFarFromTheOriginKeepsItsPolygon) {
  // a triangle with 0.4 mm legs at RD-like coordinates: in global
  // coordinates the shoelace products are ~1e11 and their rounding is
  // larger than its area (8e-8 m²); its ring must still be a shell
  Model m;
  m.snap = 1e-5;
  Loader l(m);
  // (at these coordinates the global shoelace sum comes out negative)
  add_edge(l, {{187654.32, 456789.12}, {187654.3204, 456789.12}, {187654.32, 456789.1204}, {187654.32, 456789.12}});
  add_parcel(l, "sliver", 187654.3201, 456789.1201, {"1000AA"});
  l.build();
  size_t faces = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if (f->is_unbounded()) continue;
    ++faces;
    MultiPolygon mp = m.face_polygons(f);
    ASSERT_EQ(mp.size(), 1u);
    EXPECT_EQ(mp[0].shell.size(), 4u);
    EXPECT_TRUE(mp[0].holes.empty());
    EXPECT_NEAR(m.face_area(f), 8e-8, 1e-12);
  }
  EXPECT_EQ(faces, 1u);
}
