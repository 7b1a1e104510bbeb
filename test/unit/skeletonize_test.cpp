// M2 (skeletonize, paper section 2.2) and S2.5 (split_faces.cpp) on small hand-made towns.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>
#include <tuple>

#include "assign.h"
#include "merge.h"
#include "skeletonize.h"
#include "towns.h"

using namespace ppc;
using namespace ppc::test;

TEST(Skeletonize, StraightStreetSplitsAtItsCentreline) {
  Model m;
  Loader l(m);
  street(l);
  l.build();
  assign_face_ids(m);
  freeze_source_ids(m);
  SkeletonOptions opt;
  opt.steiner_spacing = 5;
  SkeletonResult r = skeletonize(m, opt);
  EXPECT_NEAR(infra_area(m), 1000, 1e-6);
  // centreline halves, the branch at the node (50,10), and at each road end
  // a branch from the corner the skeleton does not reach: 5 parts
  EXPECT_EQ(infra_parts(m), 5u);
  EXPECT_EQ(stat(m, "boundary_edges_split"), 0);
  // every skeleton segment (not branch) runs at y = 5 (the centreline) away from the ends
  for (const SkeletonSegment& s : r.segments) {
    if (s.kind != 1 || s.triangle_type != 1) continue;
    XY a = m.to_global(s.x0, s.y0), b = m.to_global(s.x1, s.y1);
    if (std::min(a.x, b.x) < 10 || std::max(a.x, b.x) > 90) continue;
    EXPECT_NEAR(a.y, 5, 1e-9);
    EXPECT_NEAR(b.y, 5, 1e-9);
  }
}

TEST(Skeletonize, GridWithHolesAllOptions) {
  for (Junctions j : {Junctions::Jones, Junctions::DeLuciaBlack})
    for (Branches b : {Branches::ClosestPoint, Branches::ShortestEdge, Branches::None})
      for (double spacing : {0.0, 15.0}) {
        Model m;
        load_town(m, grid);
        SkeletonOptions opt;
        opt.junctions = j;
        opt.branches = b;
        opt.steiner_spacing = spacing;
        opt.false2_max_area = 1;
        skeletonize(m, opt);
        EXPECT_NEAR(infra_area(m), 3600, 1e-6);
        EXPECT_EQ(infra_parts(m), b == Branches::None ? 5u : 6u);
        EXPECT_EQ(stat(m, "boundary_edges_split"), 0);
        // no part of another face was touched
        EXPECT_EQ(m.faces.size(), 6u + (b == Branches::None ? 4u : 5u));
      }
}

TEST(Skeletonize, BranchesOnlyAtPostcodeBoundaries) {
  Model m;
  Loader l(m);
  grid(l);
  l.build();
  assign_face_ids(m);
  freeze_source_ids(m);
  SkeletonOptions opt;
  opt.branches_at_postcode_boundaries_only = true;
  skeletonize(m, opt);
  EXPECT_EQ(stat(m, "branches"), 2);  // the two ends of the a1|a2 boundary
}

TEST(Skeletonize, FaceOfOneTriangleIsKept) {
  Model m;
  Loader l(m);
  add_edge(l, {{0, 0}, {10, 0}, {5, 8}, {0, 0}});
  add_edge(l, {{10, 0}, {20, 0}, {15, 8}, {5, 8}});
  add_parcel(l, "t", 5, 3, {}, true, "41");
  add_parcel(l, "u", 12, 4, {"1000AA"});
  l.build();
  assign_face_ids(m);
  freeze_source_ids(m);
  skeletonize(m, SkeletonOptions{});
  EXPECT_EQ(infra_parts(m), 1u);
  EXPECT_NEAR(infra_area(m), 40, 1e-9);
}

TEST(Skeletonize, DegenerateFacesAreSplitOrKeptNeverLost) {
  // A road face with: a hole touching its outer ring at a vertex, a sliver
  // bulge 1 mm deep, collinear runs and repeated points; and a 5 cm wide
  // sliver road between two parcels.
  Model m;
  Loader l(m);
  add_edge(l, {{0, 0}, {10, 0}, {10, 0}, {20, 0}, {30, 0}, {30, 0.001}, {30.5, 0}, {60, 0}, {60, 20}, {0, 20}, {0, 0}});
  add_edge(l, {{20, 0}, {25, 5}, {15, 5}, {20, 0}});        // hole touching the outer ring at (20,0)
  add_edge(l, {{0, 20}, {0, 20.05}, {60, 20.05}, {60, 20}});  // 5 cm sliver road above
  add_edge(l, {{0, 20.05}, {0, 40}, {60, 40}, {60, 20.05}});
  add_parcel(l, "road", 40, 10, {}, true, "41");
  add_parcel(l, "block", 20, 3, {"1000AA"});
  add_parcel(l, "sliver", 30, 20.025, {}, true, "41");
  add_parcel(l, "north", 30, 30, {"1000AB"});
  l.build();
  ASSERT_EQ(m.faces.size(), 4u);
  assign_face_ids(m);
  freeze_source_ids(m);
  double before = infra_area(m);
  double all_faces = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f)
    if (f->data().info >= 0) all_faces += m.face_area(f);
  SkeletonOptions opt;
  opt.steiner_spacing = 5;
  opt.false2_max_area = 0.5;
  skeletonize(m, opt);
  EXPECT_NEAR(infra_area(m), before, 1e-9 * before);
  EXPECT_EQ(stat(m, "faces_skipped"), 0);
  EXPECT_EQ(stat(m, "boundary_edges_split"), 0);
  // every infrastructure face still has at least one part, every part has area
  std::set<int32_t> sources;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if (f->data().info < 0 || !m.faces[f->data().info].infrastructure) continue;
    EXPECT_GT(m.face_area(f), 0);
    sources.insert(m.faces[f->data().info].source_id);
  }
  EXPECT_EQ(sources.size(), 2u);
  assign(m);
  MergeResult mr = merge(m);
  double total = 0;
  for (const Region& r : mr.regions) total += r.area;
  EXPECT_NEAR(total, all_faces, 1e-9 * all_faces);  // 2400 m2 less the 1 mm notch
}

TEST(Skeletonize, InPlaceSplitEqualsTheSweep) {
  for (int town = 0; town < 2; ++town)
    for (Branches b : {Branches::ClosestPoint, Branches::ShortestEdge, Branches::None})
      for (double spacing : {0.0, 5.0}) {
        std::vector<std::pair<int32_t, double>> parts[2];
        size_t edges[2], faces[2];
        for (int in_place = 0; in_place < 2; ++in_place) {
          Model m;
          load_town(m, town == 0 ? grid : street);
          SkeletonOptions opt;
          opt.branches = b;
          opt.steiner_spacing = spacing;
          opt.split_in_place = in_place == 1;
          skeletonize(m, opt);
          EXPECT_EQ(stat(m, "split_in_place"), in_place);
          EXPECT_TRUE(m.arr.is_valid());
          parts[in_place] = parts_of(m);
          edges[in_place] = m.arr.number_of_edges();
          faces[in_place] = m.faces.size();
        }
        EXPECT_EQ(parts[1], parts[0]) << "town " << town << " spacing " << spacing;
        EXPECT_EQ(edges[1], edges[0]);
        EXPECT_EQ(faces[1], faces[0]);
      }
}

TEST(Skeletonize, InPlaceRefusesSegmentsThatAreNotNoded) {
  auto square = [](Model& m) {
    Loader l(m);
    add_rect(l, 0, 0, 10, 10);
    add_parcel(l, "road", 5, 5, {}, true, "41");
    l.build();
    assign_face_ids(m);
    freeze_source_ids(m);
  };
  auto vertex_at = [](Model& m, double x, double y) {
    for (auto v = m.arr.vertices_begin(); v != m.arr.vertices_end(); ++v) {
      XY p = m.to_global(v->point());
      if (p.x == x && p.y == y) return Arrangement::Vertex_handle(v);
    }
    return Arrangement::Vertex_handle();
  };
  auto local = [](const Model& m, double x, double y) {
    return Point(x / m.snap - double(m.ox), y / m.snap - double(m.oy));
  };
  auto face = [](Model& m) {
    for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f)
      if (!f->is_unbounded()) return Arrangement::Face_handle(f);
    return Arrangement::Face_handle();
  };
  auto seg = [&](Model& m, XY a, XY b) {
    Model::NewSegment s{local(m, a.x, a.y), local(m, b.x, b.y), face(m)->data().info, EdgeKind::Skeleton};
    s.va = vertex_at(m, a.x, a.y);
    s.vb = vertex_at(m, b.x, b.y);
    s.fh = face(m);
    return s;
  };
  {
    // the two diagonals cross at (5,5)
    Model m;
    square(m);
    Model::SplitOutcome out;
    EXPECT_FALSE(m.split_faces_in_place({seg(m, {0, 0}, {10, 10}), seg(m, {10, 0}, {0, 10})}, out));
    EXPECT_EQ(m.arr.number_of_edges(), 4u);
    // nor does the sweep: the arrangement's points are doubles, and it
    // does not construct a crossing (M2's segments never cross)
    EXPECT_THROW(m.split_faces({seg(m, {0, 0}, {10, 10}), seg(m, {10, 0}, {0, 10})}), ConstructedCrossing);
  }
  {
    // a segment ending inside a boundary edge, one along a boundary edge
    Model m;
    square(m);
    Model::SplitOutcome out;
    EXPECT_FALSE(m.split_faces_in_place({seg(m, {0, 0}, {10, 5})}, out));
    EXPECT_FALSE(m.split_faces_in_place({seg(m, {0, 0}, {5, 0})}, out));
    EXPECT_EQ(m.arr.number_of_edges(), 4u);
  }
  {
    // noded: a diagonal splits, a stub into the face is left out, a
    // floating triangle becomes a face of its own
    Model m;
    square(m);
    Model::SplitOutcome out;
    EXPECT_TRUE(m.split_faces_in_place({seg(m, {0, 0}, {10, 10}), seg(m, {10, 0}, {7, 2}), seg(m, {1, 6}, {2, 8}),
                                        seg(m, {2, 8}, {3, 6}), seg(m, {3, 6}, {1, 6})},
                                       out));
    EXPECT_TRUE(m.arr.is_valid());
    EXPECT_EQ(out.stubs, 1u);
    EXPECT_EQ(m.arr.number_of_faces(), 4u);  // unbounded, two halves, the triangle
    EXPECT_EQ(m.arr.number_of_edges(), 8u);
    EXPECT_EQ(m.faces.size(), 3u);
    EXPECT_EQ(out.part_of, (std::vector<int32_t>{0, 0, 0}));
  }
}

// A face's skeleton is a function of the face alone: the triangulation's
// insertion order (which decides among cocircular points, plentiful on a
// grid of square blocks with Steiner points) follows the face's vertices
// in (x, y) order, not the halfedges CGAL keeps for its boundaries, which
// depend on everything else in the arrangement. Here the same road face is
// built with other parcels beside it, placed to change the sweep's order;
// its parts must not change (the partitioned build, docs/partitioned.md,
// relies on this).
TEST(Skeletonize, AFaceSkeletonDoesNotDependOnTheRestOfTheArrangement) {
  auto road_parts = [](int variant) {
    Model m;
    Loader l(m);
    // (everything in one block of the local origin, model.h: the same
    // origin for every variant, as the partitioned build arranges)
    const double o = 500;
    add_rect(l, o, o, o + 130, o + 130);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) add_rect(l, o + 10 + 30 * i, o + 10 + 30 * j, o + 30 + 30 * i, o + 30 + 30 * j);
    add_parcel(l, "road", o + 5, o + 5, {}, true, "41");
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        add_parcel(l, "b" + std::to_string(i * 4 + j), o + 20 + 30 * i, o + 20 + 30 * j, {"1000AA"});
    // other land, apart from the road's face: left of it (earlier in the
    // sweep), right of it, and a dangling line inside a block
    for (int k = 0; k < variant; ++k) {
      // (some at the x of the road's own vertices: events of one x)
      const double x = k % 4 == 3 ? o + 10 + 30 * (k % 5) : (k % 2 ? 100.0 : 700.0) + 37 * k;
      const double y = k % 4 == 3 ? (k % 8 == 3 ? o - 40.0 - k : o + 140.0 + k) : (k % 3 ? 150.0 : 600.0) + 11 * k;
      add_rect(l, x, y, x + 20 + k, y + 15);
      add_parcel(l, "x" + std::to_string(k), x + 1, y + 1, {"2000AA"});
      if (k % 2) add_edge(l, {{o + 11.0 + k % 8, o + 11.0}, {o + 11.0 + k % 8, o + 28.0 - k % 8}});
    }
    l.build();
    assign_face_ids(m);
    freeze_source_ids(m);
    SkeletonOptions opt;
    opt.steiner_spacing = 5;
    skeletonize(m, opt);
    std::vector<std::vector<XY>> parts;
    for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
      if (f->data().info < 0 || !m.faces[f->data().info].infrastructure) continue;
      for (const Polygon& p : m.face_polygons(f)) parts.push_back(p.shell);
    }
    std::sort(parts.begin(), parts.end(), [](const std::vector<XY>& a, const std::vector<XY>& b) {
      return std::lexicographical_compare(a.begin(), a.end(), b.begin(), b.end(), [](const XY& p, const XY& q) {
        return std::tie(p.x, p.y) < std::tie(q.x, q.y);
      });
    });
    return parts;
  };
  const auto alone = road_parts(0);
  ASSERT_GT(alone.size(), 16u);
  for (int variant = 1; variant <= 24; ++variant) {
    const auto with = road_parts(variant);
    ASSERT_EQ(with.size(), alone.size()) << "variant " << variant;
    for (size_t i = 0; i < alone.size(); ++i) {
      ASSERT_EQ(with[i].size(), alone[i].size()) << "variant " << variant << " part " << i;
      for (size_t k = 0; k < alone[i].size(); ++k) {
        EXPECT_EQ(with[i][k].x, alone[i][k].x) << "variant " << variant << " part " << i;
        EXPECT_EQ(with[i][k].y, alone[i][k].y) << "variant " << variant << " part " << i;
      }
    }
  }
}
