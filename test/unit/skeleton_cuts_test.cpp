// M2 across parcel cuts (SkeletonOptions::join_cuts) and at rounded
// crossings (SkeletonOptions::pair_across_slivers), issue 16 item 6.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "skeletonize.h"
#include "towns.h"

using namespace ppc;
using namespace ppc::test;

namespace {

// A straight road [0,150]x[0,10] cut across into `n` road parcels at equal
// distances (culture 41 each), between a row of parcels to the north and
// one to the south.
void cut_street(Loader& l, int n) {
  add_edge(l, {{0, -20}, {150, -20}, {150, 0}, {150, 10}, {150, 30}, {0, 30}, {0, 10}, {0, 0}, {0, -20}});
  add_edge(l, {{0, 0}, {150, 0}});
  add_edge(l, {{0, 10}, {150, 10}});
  for (int k = 1; k < n; ++k) add_edge(l, {{150.0 * k / n, 0}, {150.0 * k / n, 10}});
  add_parcel(l, "N", 75, 20, {"1000AA"});
  add_parcel(l, "S", 75, -10, {"2000AA"});
  for (int k = 0; k < n; ++k) add_parcel(l, "road" + std::to_string(k), 150.0 * (k + 0.5) / n, 5, {}, true, "41");
}
void two_roads(Loader& l) { cut_street(l, 2); }
void three_roads(Loader& l) { cut_street(l, 3); }

// The same road, but cut along its length into two strips of 5 m.
void strips(Loader& l) {
  add_edge(l, {{0, -20}, {150, -20}, {150, 0}, {150, 5}, {150, 10}, {150, 30}, {0, 30}, {0, 10}, {0, 5}, {0, 0},
               {0, -20}});
  add_edge(l, {{0, 0}, {150, 0}});
  add_edge(l, {{0, 5}, {150, 5}});
  add_edge(l, {{0, 10}, {150, 10}});
  add_parcel(l, "N", 75, 20, {"1000AA"});
  add_parcel(l, "S", 75, -10, {"2000AA"});
  add_parcel(l, "lane1", 75, 2.5, {}, true, "41");
  add_parcel(l, "lane2", 75, 7.5, {}, true, "41");
}

// A crossing of two 10 m roads (centrelines x = 0 and y = 0) in a square
// [-60,60]^2, four blocks in the quadrants, each block's corner at the
// crossing rounded (radius 4 m, `g_arc` pieces; radius 4.5 m for the
// north-east and south-west blocks, so that the crossing is not symmetric).
int g_arc = 3;
void rounded_crossing(Loader& l) {
  add_rect(l, -60, -60, 60, 60);
  const double pi = std::acos(-1.0);
  for (int qx : {-1, 1})
    for (int qy : {-1, 1}) {
      const double r = qx == qy ? 4.5 : 4;
      // the block [5,55]^2 mirrored into the quadrant, corner (5,5) rounded
      std::vector<XY> ring{{55, 5}, {55, 55}, {5, 55}};
      for (int k = 0; k <= g_arc; ++k) {
        const double a = pi - (pi / 2) * k / g_arc;
        ring.push_back({5 + r + r * std::cos(a), 5 + r - r * std::sin(a)});
      }
      ring.push_back({55, 5});
      std::vector<XY> out;
      for (XY p : ring) out.push_back({std::round(qx * p.x * 1000) / 1000, std::round(qy * p.y * 1000) / 1000});
      add_edge(l, out);
    }
  add_parcel(l, "road", 0, 0, {}, true, "41");
  add_parcel(l, "sw", -30, -30, {"1000AA"});
  add_parcel(l, "se", 30, -30, {"1000AB"});
  add_parcel(l, "nw", -30, 30, {"1000AC"});
  add_parcel(l, "ne", 30, 30, {"1000AD"});
}

struct Skel {
  Model m;
  SkeletonResult r;
};

void run(Skel& x, void (*town)(Loader&), SkeletonOptions opt) {
  load_town(x.m, town);
  x.r = skeletonize(x.m, opt);
}

// Largest distance of a skeleton segment (not branch) point from the line
// y = 5, sampled, over the segments with x in [x0, x1].
double max_off_centre(Skel& x, double x0, double x1) {
  double worst = 0;
  for (const SkeletonSegment& s : x.r.segments) {
    if (s.kind != 1) continue;
    XY a = x.m.to_global(s.x0, s.y0), b = x.m.to_global(s.x1, s.y1);
    for (int k = 0; k <= 10; ++k) {
      const double px = a.x + (b.x - a.x) * k / 10, py = a.y + (b.y - a.y) * k / 10;
      if (px < x0 || px > x1) continue;
      worst = std::max(worst, std::fabs(py - 5));
    }
  }
  return worst;
}

}  // namespace

TEST(SkeletonCuts, TwoRoadFacesJoinAtTheCutMidpoint) {
  for (double spacing : {0.0, 5.0, 25.0})
    for (bool in_place : {true, false}) {
      Skel x;
      SkeletonOptions opt;
      opt.steiner_spacing = spacing;
      opt.split_in_place = in_place;
      run(x, two_roads, opt);
      EXPECT_EQ(stat(x.m, "cuts_joined"), 1) << spacing;
      EXPECT_EQ(stat(x.m, "boundary_edges_split"), 0);
      EXPECT_EQ(stat(x.m, "split_in_place"), in_place ? 1 : 0);
      EXPECT_TRUE(x.m.arr.is_valid());
      EXPECT_NEAR(infra_area(x.m), 1500, 1e-6);
      // both faces' skeletons end at (75, 5)
      std::set<int32_t> faces_at_mid;
      for (const SkeletonSegment& s : x.r.segments) {
        if (s.kind != 1) continue;
        for (XY p : {x.m.to_global(s.x0, s.y0), x.m.to_global(s.x1, s.y1)})
          if (p.x == 75 && p.y == 5) faces_at_mid.insert(s.face);
      }
      EXPECT_EQ(faces_at_mid.size(), 2u) << spacing;
      // an arrangement vertex there: the two halves of the cut and one skeleton edge from each side
      int degree = -1;
      for (auto v = x.m.arr.vertices_begin(); v != x.m.arr.vertices_end(); ++v) {
        XY p = x.m.to_global(v->point());
        if (p.x == 75 && p.y == 5) degree = static_cast<int>(v->degree());
      }
      EXPECT_EQ(degree, 4) << spacing;
      // no branches to the cut's ends (75,0) and (75,10)
      for (const SkeletonSegment& s : x.r.segments) {
        if (s.kind != 2) continue;
        XY a = x.m.to_global(s.x0, s.y0);
        EXPECT_FALSE(a.x == 75) << a.y;
      }
    }
}

TEST(SkeletonCuts, StraightRoadInThreeParcelsStaysOnItsCentreline) {
  // (without Steiner points a road end at the map border is one 2-triangle
  // from a corner to x = 25: not measured then)
  for (double spacing : {5.0, 15.0, 25.0}) {
    Skel x;
    SkeletonOptions opt;
    opt.steiner_spacing = spacing;
    run(x, three_roads, opt);
    EXPECT_EQ(stat(x.m, "cuts_joined"), 2);
    EXPECT_TRUE(x.m.arr.is_valid());
    // away from the two road ends (where the skeleton runs into a corner)
    EXPECT_LT(max_off_centre(x, 12, 138), 0.01) << spacing;
    Skel off;
    opt.join_cuts = false;
    run(off, three_roads, opt);
    EXPECT_EQ(stat(off.m, "cuts_joined"), 0);
    EXPECT_GT(max_off_centre(off, 12, 138), 2) << spacing;  // into the cut's corners
  }
}

TEST(SkeletonCuts, CutAlongTheRoadStaysClosed) {
  Skel x;
  SkeletonOptions opt;
  opt.steiner_spacing = 5;
  run(x, strips, opt);
  EXPECT_EQ(stat(x.m, "cuts_joined"), 0);
  EXPECT_EQ(stat(x.m, "boundary_edges_split"), 0);
  EXPECT_TRUE(x.m.arr.is_valid());
  EXPECT_NEAR(infra_area(x.m), 1500, 1e-6);
}

TEST(SkeletonCuts, EdgeBetweenKindsOpensWhereBothFacesEnd) {
  // a road that goes on as water (two codes): both faces end at x = 75
  auto town = [](Loader& l) {
    add_edge(l, {{0, -20}, {150, -20}, {150, 0}, {150, 10}, {150, 30}, {0, 30}, {0, 10}, {0, 0}, {0, -20}});
    add_edge(l, {{0, 0}, {75, 0}, {150, 0}});
    add_edge(l, {{0, 10}, {75, 10}, {150, 10}});
    add_edge(l, {{75, 0}, {75, 10}});
    add_parcel(l, "N", 75, 20, {"1000AA"});
    add_parcel(l, "S", 75, -10, {"2000AA"});
    add_parcel(l, "road", 30, 5, {}, true, "41");
    add_parcel(l, "water", 120, 5, {}, true, "89");
  };
  Skel x;
  SkeletonOptions opt;
  opt.steiner_spacing = 5;
  run(x, town, opt);
  EXPECT_EQ(stat(x.m, "cuts_joined"), 1);
  EXPECT_LT(max_off_centre(x, 12, 138), 0.01);
}

// A canal (y in [0,15]) under a bridge: the road [60,70] x [-30,45] runs
// over it. Blocks in the four corners.
void bridge(Loader& l) {
  add_edge(l, {{0, -30}, {60, -30}, {70, -30}, {130, -30}, {130, 0}, {130, 15}, {130, 45}, {70, 45}, {60, 45}, {0, 45},
               {0, 15}, {0, 0}, {0, -30}});
  add_edge(l, {{60, -30}, {60, 0}, {60, 15}, {60, 45}});
  add_edge(l, {{70, -30}, {70, 0}, {70, 15}, {70, 45}});
  add_edge(l, {{0, 0}, {60, 0}});
  add_edge(l, {{0, 15}, {60, 15}});
  add_edge(l, {{70, 0}, {130, 0}});
  add_edge(l, {{70, 15}, {130, 15}});
  add_parcel(l, "road", 65, 7.5, {}, true, "41");
  add_parcel(l, "canal-w", 30, 7.5, {}, true, "89");
  add_parcel(l, "canal-e", 100, 7.5, {}, true, "89");
  add_parcel(l, "sw", 30, -15, {"1000AA"});
  add_parcel(l, "nw", 30, 30, {"1000AB"});
  add_parcel(l, "se", 100, -15, {"1000AC"});
  add_parcel(l, "ne", 100, 30, {"1000AD"});
}

TEST(SkeletonCuts, CanalSkeletonRunsToTheMiddleOfTheBridgeSide) {
  for (double spacing : {0.0, 5.0, 25.0}) {
    Skel x;
    SkeletonOptions opt;
    opt.steiner_spacing = spacing;
    run(x, bridge, opt);
    EXPECT_EQ(stat(x.m, "cuts_joined"), 2) << spacing;
    EXPECT_EQ(stat(x.m, "boundary_edges_split"), 0);
    EXPECT_TRUE(x.m.arr.is_valid());
    int at_sides = 0;
    for (const SkeletonSegment& s : x.r.segments) {
      if (s.kind != 1) continue;
      XY a = x.m.to_global(s.x0, s.y0), b = x.m.to_global(s.x1, s.y1);
      for (XY p : {a, b})
        if ((p.x == 60 || p.x == 70) && p.y == 7.5) ++at_sides;
      // the road's skeleton stays at x = 65, the canal's at y = 7.5 (away
      // from the map border; without Steiner points a canal face is two
      // triangles)
      const bool road = x.m.parcels[x.m.faces[s.face].parcel].id == "road";
      for (int k = 0; k <= 10; ++k) {
        XY p{a.x + (b.x - a.x) * k / 10, a.y + (b.y - a.y) * k / 10};
        if (road && p.y > -10 && p.y < 25) {
          EXPECT_NEAR(p.x, 65, 1e-6) << spacing;
        } else if (!road && spacing > 0 && p.x > 10 && p.x < 120) {
          EXPECT_NEAR(p.y, 7.5, 1e-6) << spacing << " at " << p.x;
        }
      }
    }
    EXPECT_EQ(at_sides, 2) << spacing;
  }
}

// Distance of a point from the nearest centreline (x = 0 or y = 0).
static double off_cross(XY p) { return std::min(std::fabs(p.x), std::fabs(p.y)); }

TEST(SkeletonCuts, RoundedCrossingPairsItsZeroTriangles) {
  for (int arc : {3, 5}) {
    g_arc = arc;
    double worst[2] = {0, 0};
    for (int pair = 0; pair < 2; ++pair) {
      Skel x;
      SkeletonOptions opt;
      opt.pair_across_slivers = pair == 1;
      load_town(x.m, rounded_crossing);
      const double before = infra_area(x.m);
      x.r = skeletonize(x.m, opt);
      EXPECT_TRUE(x.m.arr.is_valid());
      EXPECT_EQ(stat(x.m, "boundary_edges_split"), 0);
      EXPECT_NEAR(infra_area(x.m), before, 1e-6 * before);
      // the two 0-triangles between the four arcs are two sliver 1-triangles apart
      EXPECT_EQ(stat(x.m, "zero_pairs_across_slivers"), pair) << "arc " << arc;
      for (const SkeletonSegment& s : x.r.segments) {
        if (s.kind != 1) continue;
        XY a = x.m.to_global(s.x0, s.y0), b = x.m.to_global(s.x1, s.y1);
        for (int k = 0; k <= 10; ++k) {
          XY p{a.x + (b.x - a.x) * k / 10, a.y + (b.y - a.y) * k / 10};
          if (std::max(std::fabs(p.x), std::fabs(p.y)) > 50) continue;  // the map border
          worst[pair] = std::max(worst[pair], off_cross(p));
        }
      }
    }
    EXPECT_LT(worst[1], 1.0) << "arc " << arc;
    EXPECT_LT(worst[1], worst[0]) << "arc " << arc;
  }
  g_arc = 3;
}

// S2.5 in place moves the holes of a split face to their parts once, at the
// end (relocate_after_splits): a road face with a 6 x 6 grid of blocks as
// holes, a third of them single parcels that no branch touches (untouched
// holes), the rest two parcels each (nodes, so branches). In place and by
// the sweep give the same faces, byte for byte, and every part's holes lie
// inside it.
TEST(SkeletonCuts, HolesOfASplitFaceGoToTheirParts) {
  auto build = [](bool in_place, Model& m) {
    Loader l(m);
    add_rect(l, 0, 0, 200, 200);
    add_parcel(l, "road", 2, 2, {}, true, "41");
    int k = 0;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j, ++k) {
        const double x0 = 10 + 32 * i, y0 = 10 + 32 * j;
        add_rect(l, x0, y0, x0 + 20, y0 + 20);
        const std::string id = std::to_string(100 + k);
        if (k % 3 == 0) {
          add_parcel(l, "b" + id, x0 + 10, y0 + 10, {"1000A" + std::string(1, char('A' + k % 20))});
        } else {
          add_edge(l, {{x0 + 10, y0}, {x0 + 10, y0 + 20}});
          add_parcel(l, "b" + id + "w", x0 + 5, y0 + 10, {"1000B" + std::string(1, char('A' + k % 20))});
          add_parcel(l, "b" + id + "e", x0 + 15, y0 + 10, {"1000C" + std::string(1, char('A' + k % 20))});
        }
      }
    l.build();
    assign_face_ids(m);
    freeze_source_ids(m);
    SkeletonOptions opt;
    opt.steiner_spacing = 10;
    opt.split_in_place = in_place;
    skeletonize(m, opt);
    EXPECT_EQ(stat(m, "split_in_place"), in_place ? 1 : 0);
    EXPECT_TRUE(m.arr.is_valid());
    assign_face_ids(m);
    std::vector<std::vector<uint8_t>> out;
    for (auto& r : face_rows(m).rows) out.push_back(r.wkb.bytes());
    return out;
  };
  Model a, b;
  const auto in_place = build(true, a), swept = build(false, b);
  EXPECT_EQ(in_place, swept);
  EXPECT_GT(stat(a, "new_faces"), 36);
  // every hole of every face lies inside the face's outer boundary
  size_t holes = 0;
  for (auto f = a.arr.faces_begin(); f != a.arr.faces_end(); ++f) {
    if (f->is_unbounded()) continue;
    std::vector<XY> ring;
    auto c = f->outer_ccb(), e = c;
    do ring.push_back(approx_xy(c->source()->point()));
    while (++c != e);
    for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h, ++holes) {
      const XY q = approx_xy((*h)->source()->point());
      bool in = false;
      for (size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++)
        if ((ring[i].y > q.y) != (ring[j].y > q.y) &&
            q.x < (ring[j].x - ring[i].x) * (q.y - ring[i].y) / (ring[j].y - ring[i].y) + ring[i].x)
          in = !in;
      EXPECT_TRUE(in) << "a hole at " << q.x << " " << q.y << " outside its face";
    }
  }
  EXPECT_GE(holes, 12u);
}
