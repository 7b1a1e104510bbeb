// Recommendation 3 (split_multi_postcode.cpp): faces with several postcodes split into equal
// strips, one postcode each, placed next to their neighbours.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <string>

#include "assign.h"
#include "helpers.h"
#include "merge.h"
#include "output.h"
#include "split_multi_postcode.h"

using namespace ppc;
using namespace ppc::test;

namespace {

// postcode set -> total area of the faces that carry it
std::map<std::string, double> area_by_code(const Model& m) {
  std::map<std::string, double> out;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    int32_t fi = f->data().info;
    if (fi < 0) continue;
    std::string key;
    if (m.faces[fi].code >= 0)
      for (const std::string& c : m.codes[m.faces[fi].code]) key += (key.empty() ? "" : ",") + c;
    out[key] += m.face_area(f);
  }
  return out;
}

size_t bounded_faces(const Model& m) {
  size_t n = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) n += f->data().info >= 0;
  return n;
}

// A block 60 x 20 with three addresses, between a west neighbour (1000AC)
// and an east neighbour (1000AA): the strips run west to east.
void block(Loader& l) {
  add_rect(l, -20, 0, 80, 20);
  add_edge(l, {{0, 0}, {0, 20}});
  add_edge(l, {{60, 0}, {60, 20}});
  add_parcel(l, "W", -10, 10, {"1000AC"});
  add_parcel(l, "apartments", 30, 10, {"1000AA", "1000AB", "1000AC"});
  add_parcel(l, "E", 70, 10, {"1000AA"});
}

}  // namespace

TEST(Split, ThreePostcodesGiveThreeEqualStrips) {
  Model m;
  Loader l(m);
  block(l);
  l.build();
  SplitResult r = split_multi_postcode_faces(m);
  EXPECT_EQ(r.faces, 1u);
  EXPECT_EQ(r.parts, 3u);
  EXPECT_EQ(r.cuts, 2u);
  EXPECT_EQ(r.failed, 0u);
  EXPECT_EQ(bounded_faces(m), 5u);
  auto a = area_by_code(m);
  // grid units of 1 mm: areas in m^2 from face_area
  EXPECT_NEAR(a["1000AB"], 400, 1e-6);
  EXPECT_NEAR(a["1000AA"], 400 + 400, 1e-6);  // its strip and E
  EXPECT_NEAR(a["1000AC"], 400 + 400, 1e-6);  // its strip and W
  EXPECT_EQ(a.count("1000AA,1000AB,1000AC"), 0u);
  // the strip next to W carries W's postcode, the one next to E E's
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    int32_t fi = f->data().info;
    if (fi < 0 || m.faces[fi].parcel < 0 || m.parcels[m.faces[fi].parcel].id != "apartments") continue;
    double minx = 1e300;
    auto c = f->outer_ccb();
    auto e = c;
    do minx = std::min(minx, m.to_global(c->source()->point()).x);
    while (++c != e);
    const std::string& code = m.codes[m.faces[fi].code][0];
    if (minx < 1) EXPECT_EQ(code, "1000AC");
    else if (minx > 39) EXPECT_EQ(code, "1000AA");
    else EXPECT_EQ(code, "1000AB");
    EXPECT_EQ(m.faces[fi].iteration, 0);
    EXPECT_EQ(m.faces[fi].origin, FaceOrigin::Addressed);
  }
}

TEST(Split, RegionsCarryOnePostcodeAfterMerge) {
  Model m;
  Loader l(m);
  block(l);
  l.build();
  split_multi_postcode_faces(m);
  assign(m);
  assign_face_ids(m);
  MergeResult g = merge(m);
  ASSERT_EQ(g.regions.size(), 3u);
  for (const auto& reg : g.regions) {
    ASSERT_GE(reg.code, 0);
    EXPECT_EQ(m.codes[reg.code].size(), 1u);
  }
}

TEST(Split, NonConvexFaceKeepsEveryPostcode) {
  // a U-shaped parcel with two postcodes: a cut across both arms leaves
  // several pieces; every postcode keeps a part, and the area splits evenly
  Model m;
  Loader l(m);
  add_edge(l, {{0, 0}, {30, 0}, {30, 30}, {20, 30}, {20, 10}, {10, 10}, {10, 30}, {0, 30}, {0, 0}});
  add_parcel(l, "U", 5, 5, {"2000AA", "2000AB"});
  l.build();
  SplitResult r = split_multi_postcode_faces(m);
  EXPECT_EQ(r.faces, 1u);
  EXPECT_EQ(r.failed, 0u);
  EXPECT_GE(r.parts, 2u);
  auto a = area_by_code(m);
  EXPECT_NEAR(a["2000AA"], 350, 1e-6);
  EXPECT_NEAR(a["2000AB"], 350, 1e-6);
}

TEST(Split, SinglePostcodeFacesAndRoadsAreLeftAlone) {
  Model m;
  Loader l(m);
  add_rect(l, 0, 0, 10, 10);
  add_rect(l, 10, 0, 20, 10);
  add_parcel(l, "a", 5, 5, {"3000AA"});
  add_parcel(l, "road", 15, 5, {}, true, "41");
  l.build();
  SplitResult r = split_multi_postcode_faces(m);
  EXPECT_EQ(r.faces, 0u);
  EXPECT_EQ(r.cuts, 0u);
  EXPECT_EQ(bounded_faces(m), 2u);
}

TEST(Split, SlantedParcelWithCollinearVertices) {
  // a parcel of the generated town (RD coordinates, 1 mm grid): a slanted
  // quadrilateral whose long side has collinear intermediate vertices
  Model m;
  Loader l(m);
  add_edge(l, {{153905.831, 461305.453}, {153902.699, 461337.712}, {153899.003, 461337.334}, {153893.375, 461336.759},
               {153886.305, 461336.036}, {153879.44, 461335.335}, {153873.93, 461334.771}, {153870.519, 461334.423},
               {153873.634, 461302.328}, {153905.831, 461305.453}});
  add_parcel(l, "A 10310", 153888, 461320, {"1000AA", "1000AB", "1000AC", "1000AD"});
  l.build();
  SplitResult r = split_multi_postcode_faces(m);
  EXPECT_EQ(r.failed, 0u);
  EXPECT_EQ(r.faces, 1u);
  EXPECT_EQ(r.parts, 4u);
  auto a = area_by_code(m);
  double total = 0;
  for (auto& [k, v] : a) total += v;
  for (const char* c : {"1000AA", "1000AB", "1000AC", "1000AD"}) EXPECT_NEAR(a[c], total / 4, 1e-6 * total) << c;
}
