// The Voronoi baseline's cells (voronoi_cells.h): pieces of cells without
// their site take the nearest site's postcodes; the anomalies are the
// address points'.
#include <gtest/gtest.h>

#include <CGAL/Arr_naive_point_location.h>

#include <algorithm>
#include <cmath>

#include "assign.h"
#include "helpers.h"
#include "merge.h"
#include "output.h"
#include "voronoi_cells.h"

using namespace ppc;
using namespace ppc::test;

namespace {

// The face of the arrangement a local point lies in (the unbounded face: null).
Arrangement::Face_const_handle face_at(const Model& m, const XY& q) {
  CGAL::Arr_naive_point_location<Arrangement> pl(m.arr);
  auto res = pl.locate(Point(q.x, q.y));
  const Arrangement::Face_const_handle* f = boost::get<Arrangement::Face_const_handle>(&res);
  return f ? *f : Arrangement::Face_const_handle();
}

// Two sites, A = (10, 10) and B = (35, 10): their cells part at x = 22.5.
// The clip is a C open to the left: A lies in its notch (outside), and A's
// cell meets the clip in two pieces, the top and the bottom band.
void build_c_shape(Model& m, Loader& l, bool twin_b, bool locate = true) {
  add_rect(l, -10, -10, 50, 30);
  add_edge(l, {{22.5, -10}, {22.5, 30}});
  auto clip = WkbWriter(28992).polygon(
      {{{0, 0}, {40, 0}, {40, 20}, {0, 20}, {0, 15}, {30, 15}, {30, 5}, {0, 5}, {0, 0}}, {}});
  l.add_extent(clip.data(), clip.size(), "clip");
  add_parcel(l, "a", 10, 10, {"1111AA"});
  add_parcel(l, "b", 35, 10, {"1111AB"});
  add_parcel(l, "n", 5, 18, {});  // no postcode, no site: A's top band still takes A
  if (twin_b) add_parcel(l, "b2", 35, 10, {"1111AC"});
  m.locate_parcels = locate;
  l.build();
}

}  // namespace

TEST(VoronoiCells, InteriorPointLiesInItsFace) {
  Model m;
  Loader l(m);
  // an L, a thin comb and a square with a hole
  add_edge(l, {{0, 0}, {10, 0}, {10, 2}, {2, 2}, {2, 10}, {0, 10}, {0, 0}});
  add_edge(l, {{20, 0}, {30, 0}, {30, 10}, {29, 10}, {29, 1}, {21, 1}, {21, 10}, {20, 10}, {20, 0}});
  add_rect(l, 40, 0, 50, 10);
  add_rect(l, 41, 1, 49, 9);
  add_parcel(l, "far", 100, 100, {"1111AA"});
  l.build();
  size_t checked = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if (f->is_unbounded()) continue;
    const XY q = face_interior_point(m, f);
    EXPECT_EQ(face_at(m, q), Arrangement::Face_const_handle(f)) << "point " << q.x << " " << q.y;
    ++checked;
  }
  EXPECT_EQ(checked, 4u);
}

TEST(VoronoiCells, PiecesWithoutTheirSiteTakeTheNearestSite) {
 for (bool locate : {true, false}) {
  Model m;
  Loader l(m);
  build_c_shape(m, l, false, locate);
  VoronoiCellsResult r = label_voronoi_cells(m);
  EXPECT_EQ(r.sites, 2u);
  EXPECT_EQ(r.labelled, locate ? 2u : 3u);  // A's two bands (and B's cell, without point location)
  EXPECT_EQ(r.sites_outside, 1u);
  EXPECT_EQ(r.sites_without_face, 0u);
  for (const FaceInfo& f : m.faces) {
    if (f.parcel < 0) continue;
    EXPECT_EQ(f.origin, FaceOrigin::Addressed);
    EXPECT_EQ(f.iteration, 0);
  }
  ASSERT_EQ(m.anomalies.size(), 1u);
  EXPECT_EQ(m.anomalies[0].kind, "parcel_outside_clip");
  EXPECT_EQ(m.anomalies[0].parcel_id, "a");
  AssignStats st = assign(m);
  EXPECT_EQ(st.assigned, 0u);
  assign_face_ids(m);
  MergeResult mr = merge(m);
  ASSERT_EQ(mr.regions.size(), 2u);
  EXPECT_EQ(m.codes[mr.regions[0].code], std::vector<std::string>{"1111AA"});
  EXPECT_NEAR(mr.regions[0].area, 2 * 22.5 * 5, 1e-6);
  EXPECT_EQ(mr.regions[0].parts, 2);
  EXPECT_NEAR(mr.regions[1].area, 40 * 20 - 30 * 10 - 2 * 22.5 * 5, 1e-6);
  EXPECT_DOUBLE_EQ(mr.map_q, 1.0);
 }
}

TEST(VoronoiCells, ParcelsOnOnePointAreOneSite) {
  Model m;
  Loader l(m);
  build_c_shape(m, l, true);
  VoronoiCellsResult r = label_voronoi_cells(m);
  EXPECT_EQ(r.sites, 2u);
  EXPECT_EQ(r.sharing, 2u);
  std::vector<std::string> shared;
  for (const Anomaly& a : m.anomalies)
    if (a.kind == "several_parcels_at_point") shared.push_back(a.parcel_id);
    else EXPECT_EQ(a.kind, "parcel_outside_clip");
  EXPECT_EQ(shared, (std::vector<std::string>{"b", "b2"}));
  assign(m);
  assign_face_ids(m);
  MergeResult mr = merge(m);
  ASSERT_EQ(mr.regions.size(), 2u);
  EXPECT_EQ(m.codes[mr.regions[1].code], (std::vector<std::string>{"1111AB", "1111AC"}));
}

// A site whose whole cell lies outside the clip has no face: it is listed
// as outside the clip (the parity of the clip's edges says so), and a site
// inside the clip without a face (its cell vanished on the grid) would be
// site_without_cell.
TEST(VoronoiCells, ASiteWhoseCellMissesTheClip) {
  Model m;
  Loader l(m);
  add_parcel(l, "c", 100, 10, {"1111AD"});
  build_c_shape(m, l, false, false);
  VoronoiCellsResult r = label_voronoi_cells(m);
  EXPECT_EQ(r.sites, 3u);
  EXPECT_EQ(r.sites_without_face, 1u);
  EXPECT_EQ(r.sites_outside, 2u);  // a (in the notch) and c
  std::vector<std::string> outside;
  for (const Anomaly& a : m.anomalies) {
    EXPECT_EQ(a.kind, "parcel_outside_clip");
    outside.push_back(a.parcel_id);
    if (a.parcel_id == "c") {
      EXPECT_EQ(a.face, -1);
    }
  }
  std::sort(outside.begin(), outside.end());
  EXPECT_EQ(outside, (std::vector<std::string>{"a", "c"}));
}

TEST(VoronoiCells, CancelStops) {
  Model m;
  Loader l(m);
  build_c_shape(m, l, false);
  m.interrupted = [] { return true; };
  EXPECT_THROW(label_voronoi_cells(m), Cancelled);
}
