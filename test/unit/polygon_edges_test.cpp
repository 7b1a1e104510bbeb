// ppc_edges_from_polygons' core (polygon_edges.cpp): shared boundaries once,
// node-to-node lines, gaps and overlaps counted from the ring directions,
// holes, rings given clockwise, and cancel.
#include <gtest/gtest.h>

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

TEST(PolygonEdges, CrossingsAtGridPointsAreNodedBetweenAreRefused) {
  {
    Model m;
    PolygonEdges pe(m);
    add(pe, polygon({rect(0, 4, 20, 6)}));   // two bars crossing at grid points
    add(pe, polygon({rect(9, -5, 11, 15)}));
    const PolygonEdgesResult r = pe.run();
    EXPECT_EQ(r.crossings, 0u);
    EXPECT_EQ(r.overlaps, 1u);
    EXPECT_NEAR(r.overlap_area, 4.0, 1e-9);
    EXPECT_EQ(r.faces, 5u);
  }
  Model m;
  PolygonEdges pe(m);
  // a bar whose edge crosses the other's between grid points
  add(pe, polygon({{{0, 0}, {10, 3.001}, {10, 4}, {0, 1}, {0, 0}}}));
  add(pe, polygon({rect(4.5, -2, 5.5, 6)}));
  EXPECT_THROW(pe.run(), InputError);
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
