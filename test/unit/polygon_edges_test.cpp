// ppc_edges_from_polygons' core (polygon_edges.cpp): shared boundaries once,
// node-to-node lines, gaps and overlaps counted from the ring directions,
// holes, rings given clockwise, and cancel.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "helpers.h"
#include "polygon_edges.h"

using namespace ppc;

namespace {

std::vector<uint8_t> polygon(std::vector<std::vector<XY>> rings) {
  Polygon p;
  p.shell = rings[0];
  for (size_t i = 1; i < rings.size(); ++i) p.holes.push_back(rings[i]);
  return WkbWriter(28992).polygon(p);
}
std::vector<XY> rect(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}, {x0, y0}};
}
void add(PolygonEdges& pe, const std::vector<uint8_t>& w) { pe.add(w.data(), w.size(), "t"); }

}  // namespace

TEST(PolygonEdges, SharedBoundaryOnceGapsAndOverlaps) {
  Model m;
  PolygonEdges pe(m);
  add(pe, polygon({rect(0, 0, 10, 10)}));
  add(pe, polygon({rect(10, 0, 20, 9)}));   // a 10 m2 gap under the next one
  add(pe, polygon({rect(0, 10, 20, 20)}));
  add(pe, polygon({rect(20, 0, 30, 20)}));
  auto cw = rect(12, -1, 14, 1);            // clockwise: made counter-clockwise
  std::reverse(cw.begin(), cw.end());
  add(pe, polygon({cw}));                   // overlaps the second by 2 m2
  const PolygonEdgesResult r = pe.run();
  EXPECT_EQ(r.polygons, 5u);
  EXPECT_EQ(r.duplicates, 0u);  // the shared sides differ in extent, none repeats exactly
  EXPECT_EQ(r.gaps, 1u);
  EXPECT_NEAR(r.gap_area, 10.0, 1e-9);
  EXPECT_EQ(r.overlaps, 1u);
  EXPECT_NEAR(r.overlap_area, 2.0, 1e-9);
  EXPECT_EQ(r.inconsistent, 0u);
  EXPECT_EQ(r.faces, 7u);  // 4 parcels (one notched), the gap, the overlap, the overlap's part outside
  // every line runs node to node and is canonical: from its smaller end
  for (const auto& l : r.edges) {
    ASSERT_GE(l.size(), 2u);
    EXPECT_TRUE(l.front().x < l.back().x || (l.front().x == l.back().x && l.front().y <= l.back().y));
  }
}

TEST(PolygonEdges, HoleFilledByAParcelIsOneRing) {
  Model m;
  PolygonEdges pe(m);
  add(pe, polygon({rect(0, 0, 30, 30), rect(10, 10, 20, 20)}));
  add(pe, polygon({rect(10, 10, 20, 20)}));
  const PolygonEdgesResult r = pe.run();
  EXPECT_EQ(r.duplicates, 4u);  // the hole's ring and the parcel's are the same segments
  EXPECT_EQ(r.gaps, 0u);
  EXPECT_EQ(r.overlaps, 0u);
  ASSERT_EQ(r.edges.size(), 2u);  // two closed rings of degree-2 vertices
  for (const auto& l : r.edges) {
    EXPECT_EQ(l.size(), 5u);
    EXPECT_EQ(l.front().x, l.back().x);
    EXPECT_EQ(l.front().y, l.back().y);
  }
  // a ring starts at its smallest point
  EXPECT_EQ(r.edges[0].front().x, 0.0);
  EXPECT_EQ(r.edges[1].front().x, 10.0);
}

TEST(PolygonEdges, CrossingsAtGridPointsAreNodedBetweenAreSnapRounded) {
  {
    Model m;
    PolygonEdges pe(m);
    add(pe, polygon({rect(0, 4, 20, 6)}));   // two bars crossing at grid points
    add(pe, polygon({rect(9, -5, 11, 15)}));
    const PolygonEdgesResult r = pe.run();
    EXPECT_EQ(r.crossings, 0u);
    EXPECT_EQ(r.segments_rounded, 0u);
    EXPECT_EQ(r.overlaps, 1u);
    EXPECT_NEAR(r.overlap_area, 4.0, 1e-9);
    EXPECT_EQ(r.faces, 5u);
  }
  Model m;
  PolygonEdges pe(m);
  // a bar whose lower edge crosses the other's sides between grid points
  // (at y = 1.35045 on x = 4.5 and 1.65055 on x = 5.5; the upper edge at
  // the grid points 2.35 and 2.65)
  add(pe, polygon({{{0, 0}, {10, 3.001}, {10, 4}, {0, 1}, {0, 0}}}));
  add(pe, polygon({rect(4.5, -2, 5.5, 6)}));
  const PolygonEdgesResult r = pe.run();
  EXPECT_EQ(r.crossings, 2u);
  // the lower edge bends through the two pixel centres; the vertical sides
  // run through those centres already and keep their course
  EXPECT_EQ(r.segments_rounded, 1u);
  EXPECT_EQ(r.inconsistent, 0u);
  EXPECT_EQ(r.overlaps, 1u);
  EXPECT_NEAR(r.overlap_area, 0.9995, 0.001);  // the band of the bar inside the other
  for (const auto& l : r.edges)
    for (const XY& p : l) {
      EXPECT_NEAR(std::round(p.x * 1000), p.x * 1000, 1e-6);
      EXPECT_NEAR(std::round(p.y * 1000), p.y * 1000, 1e-6);
    }
}

// Random overlapping quadrilaterals on a 2 m square (crossings between grid
// points everywhere, pixels of 1 mm): after snap rounding every vertex is a
// grid point, the lines meet only at their ends (noding them again splits
// nothing), and the polygon counts agree whichever way a face is reached.
// PPC_SR_ROUNDS and PPC_SR_QUADS make it longer (300 and 20 pass).
TEST(PolygonEdges, SnapRoundingLeavesNoCrossing) {
  uint64_t state = 0x2545F4914F6CDD1Dull;
  auto rnd = [&](int n) {
    state ^= state << 13, state ^= state >> 7, state ^= state << 17;
    return static_cast<double>(state % static_cast<uint64_t>(n));
  };
  size_t rounded = 0;
  for (int round = 0; round < (std::getenv("PPC_SR_ROUNDS") ? std::atoi(std::getenv("PPC_SR_ROUNDS")) : 40); ++round) {
    Model m;
    PolygonEdges pe(m);
    for (int k = 0; k < (std::getenv("PPC_SR_QUADS") ? std::atoi(std::getenv("PPC_SR_QUADS")) : 6); ++k) {
      // a convex quadrilateral: four points around a centre, in order
      const double cx = 200 + rnd(1600), cy = 200 + rnd(1600);
      std::vector<XY> q;
      for (int a = 0; a < 4; ++a) {
        const double ang = (a + rnd(100) / 200.0) * M_PI / 2, rad = 50 + rnd(400);
        q.push_back({(cx + std::round(rad * std::cos(ang))) / 1000, (cy + std::round(rad * std::sin(ang))) / 1000});
      }
      q.push_back(q.front());
      add(pe, polygon({q}));
    }
    const PolygonEdgesResult r = pe.run();
    rounded += r.segments_rounded;
    EXPECT_EQ(r.inconsistent, 0u) << round;
    std::vector<Segment> segs;
    for (const auto& l : r.edges)
      for (size_t i = 0; i + 1 < l.size(); ++i) {
        for (const XY& p : {l[i], l[i + 1]}) {
          EXPECT_NEAR(std::round(p.x * 1000), p.x * 1000, 1e-6) << round;
          EXPECT_NEAR(std::round(p.y * 1000), p.y * 1000, 1e-6) << round;
        }
        segs.emplace_back(Point(std::round(l[i].x * 1000), std::round(l[i].y * 1000)),
                          Point(std::round(l[i + 1].x * 1000), std::round(l[i + 1].y * 1000)));
      }
    Arrangement arr;
    CGAL::insert(arr, segs.begin(), segs.end());
    EXPECT_EQ(arr.number_of_edges(), segs.size()) << "round " << round << ": the lines were not noded";
    // and run node to node: a point inside a line has degree 2
    std::map<std::pair<double, double>, int> degree;
    for (const auto& l : r.edges)
      for (size_t i = 0; i + 1 < l.size(); ++i) ++degree[{l[i].x, l[i].y}], ++degree[{l[i + 1].x, l[i + 1].y}];
    for (const auto& l : r.edges)
      for (size_t i = 1; i + 1 < l.size(); ++i)
        EXPECT_EQ((degree[{l[i].x, l[i].y}]), 2) << "round " << round << ": a node inside a line";
  }
  EXPECT_GT(rounded, 0u);
}

// A ring that touches the rest at one node (a triangle on the corner of a
// square) is a closed line from that node back to it: the node is its end,
// not a point inside it, though its smallest point lies elsewhere (the
// real-data check "edges meet only at their ends" found this on the BGT).
TEST(PolygonEdges, ClosedLineThroughANodeEndsThere) {
  Model m;
  PolygonEdges pe(m);
  add(pe, polygon({rect(0, 0, 10, 10)}));
  add(pe, polygon({{{10, 10}, {15, 20}, {5, 20}, {10, 10}}}));
  const PolygonEdgesResult r = pe.run();
  size_t through = 0;
  for (const auto& l : r.edges) {
    for (size_t i = 1; i + 1 < l.size(); ++i) EXPECT_FALSE(l[i].x == 10 && l[i].y == 10) << "the node inside a line";
    if (l.front().x == 10 && l.front().y == 10) ++through;
  }
  EXPECT_EQ(through, 2u);  // the square's ring and the triangle's, both closed at the node
}

// One polygon with edges 100 km long beside 10,000 squares of 1 m, and a
// crossing between grid points: the grid of cells is sized by the mean
// length (19 m), and a long edge is kept in the cells along it, not in the
// 2.8e7 cells of its box.
TEST(PolygonEdges, LongEdgesAmongSmallPolygons) {
  Model m;
  PolygonEdges pe(m);
  add(pe, polygon({{{0, 0}, {100000, 0.5}, {0, 100000}, {0, 0}}}));
  for (int i = 0; i < 10000; ++i) {
    const double x = -400 + 3 * (i % 100), y = 10 + 3 * (i / 100);  // beside the long polygon
    add(pe, polygon({{{x, y}, {x + 1, y + 0.0003}, {x + 1.0007, y + 1}, {x, y + 1}, {x, y}}}));
  }
  add(pe, polygon({{{50000, -1}, {50001, 1.7}, {50000.5, 2}, {50000, -1}}}));  // across the long edge, off the grid
  const PolygonEdgesResult r = pe.run();
  EXPECT_GT(r.crossings, 0u);
  EXPECT_EQ(r.inconsistent, 0u);
  EXPECT_EQ(r.overlaps, 1u);
}

TEST(PolygonEdges, BadInput) {
  Model m;
  PolygonEdges pe(m);
  const auto l = test::line({{0, 0}, {1, 1}});
  EXPECT_THROW(pe.add(l.data(), l.size(), "t"), InputError);
  const auto other = WkbWriter(3857).polygon(Polygon{rect(0, 0, 1, 1), {}});
  add(pe, polygon({rect(0, 0, 1, 1)}));
  EXPECT_THROW(pe.add(other.data(), other.size(), "t"), InputError);
  Model m2;
  PolygonEdges empty(m2);
  add(empty, polygon({rect(0, 0, 0.0001, 0.0001)}));  // nothing left on the grid
  EXPECT_THROW(empty.run(), InputError);
}

TEST(PolygonEdges, CancelIsHonoured) {
  Model m;
  PolygonEdges pe(m);
  for (int i = 0; i < 2000; ++i) add(pe, polygon({rect(i * 10, 0, i * 10 + 10, 10)}));
  int calls = 0;
  m.interrupted = [&] { return ++calls > 3; };
  EXPECT_THROW(pe.run(), Cancelled);
}
