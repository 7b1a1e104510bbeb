// Infrastructure by shape (infrastructure_shape.h): long, narrow faces
// without address that form a network become infrastructure.
#include <gtest/gtest.h>

#include "assign.h"
#include "infrastructure_shape.h"
#include "skeletonize.h"
#include "towns.h"

using namespace ppc;
using namespace ppc::test;

namespace {

// a parcel whose culture code says road (coded) or not, as the build sees
// it with infrastructure => 'shape': never infrastructure by its code
void parcel(Loader& l, const std::string& id, double x, double y, std::vector<std::string> pcs, bool coded) {
  Parcel p;
  p.id = id;
  p.culture = coded ? "41" : "11";
  p.coded_infrastructure = coded;
  p.postcodes = std::move(pcs);
  p.rowref = id;
  auto w = point(x, y);
  l.add_parcel(std::move(p), w.data(), w.size());
}

// a street (y 45..55, in two halves at x 100) between two blocks; a lone
// strip (y 0..8) along the south edge
void town(Loader& l, bool coded) {
  add_rect(l, 0, 0, 200, 100);
  add_edge(l, {{0, 45}, {200, 45}});
  add_edge(l, {{0, 55}, {200, 55}});
  add_edge(l, {{100, 45}, {100, 100}});
  add_edge(l, {{0, 8}, {200, 8}});
  parcel(l, "road_w", 50, 50, {}, coded);
  parcel(l, "road_e", 150, 50, {}, coded);
  parcel(l, "nw", 50, 80, {"1000AA"}, false);
  parcel(l, "ne", 150, 80, {}, false);
  parcel(l, "s", 100, 30, {"1000BB"}, false);
  parcel(l, "strip", 100, 4, {}, false);
}

bool infra(const Model& m, const std::string& parcel_id) {
  for (const FaceInfo& f : m.faces)
    if (f.parcel >= 0 && m.parcels[f.parcel].id == parcel_id) return f.infrastructure;
  ADD_FAILURE() << "no face of " << parcel_id;
  return false;
}

}  // namespace

TEST(InfrastructureShape, ALongNarrowNetworkWithoutAddressIsARoad) {
  Model m;
  m.infrastructure_mode = 1;
  Loader l(m);
  town(l, true);
  l.build();
  ShapeStats st = infrastructure_by_shape(m);
  EXPECT_TRUE(infra(m, "road_w"));
  EXPECT_TRUE(infra(m, "road_e"));
  EXPECT_FALSE(infra(m, "strip"));  // long and narrow, but alone
  EXPECT_FALSE(infra(m, "ne"));     // compact
  EXPECT_FALSE(infra(m, "nw"));     // addressed
  EXPECT_EQ(st.candidates, 3u);
  EXPECT_EQ(st.classified, 2u);
  EXPECT_NEAR(st.classified_area, 2000, 1e-6);
  EXPECT_NEAR(stat(m, "shape_precision_by_area"), 1.0, 1e-12);
  EXPECT_NEAR(stat(m, "shape_recall_by_area"), 1.0, 1e-12);
  // and M2 splits the street between its neighbours
  skeletonize(m, SkeletonOptions{});
  assign(m);
  for (const FaceInfo& f : m.faces) EXPECT_GE(f.code, 0);
}

TEST(InfrastructureShape, WithoutCodesThereIsNothingToMeasure) {
  Model m;
  m.infrastructure_mode = 1;
  Loader l(m);
  town(l, false);
  l.build();
  infrastructure_by_shape(m);
  EXPECT_TRUE(infra(m, "road_w"));
  EXPECT_EQ(stat(m, "shape_precision_by_area"), -1);  // not recorded
}

TEST(InfrastructureShape, AStripTouchingCodedInfrastructureJoinsIt) {
  // mode 2 (both): the street's west half is coded, the east half is not;
  // the east half alone is a network of one face, but it touches the coded
  // half
  Model m;
  m.infrastructure_mode = 2;
  Loader l(m);
  add_rect(l, 0, 0, 200, 100);
  add_edge(l, {{0, 45}, {200, 45}});
  add_edge(l, {{0, 55}, {200, 55}});
  add_edge(l, {{100, 45}, {100, 55}});
  {
    Parcel p;
    p.id = "road_w";
    p.culture = "41";
    p.coded_infrastructure = p.infrastructure = true;
    p.rowref = "road_w";
    auto w = point(50, 50);
    l.add_parcel(std::move(p), w.data(), w.size());
  }
  parcel(l, "road_e", 150, 50, {}, false);
  parcel(l, "n", 100, 80, {"1000AA"}, false);
  parcel(l, "s", 100, 20, {"1000BB"}, false);
  l.build();
  ShapeStats st = infrastructure_by_shape(m);
  EXPECT_TRUE(infra(m, "road_w"));
  EXPECT_TRUE(infra(m, "road_e"));
  EXPECT_EQ(st.classified, 1u);
}
