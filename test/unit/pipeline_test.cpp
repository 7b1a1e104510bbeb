// The steps together: the same map whatever the order of the input rows.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "assign.h"
#include "merge.h"
#include "skeletonize.h"
#include "towns.h"

using namespace ppc;
using namespace ppc::test;

TEST(Pipeline, ShuffledInputGivesTheSameMap) {
  auto run = [](unsigned seed) {
    Model m;
    Loader l(m);
    std::vector<std::vector<XY>> edges = {{{0, 0}, {100, 0}, {100, 100}, {0, 100}, {0, 0}},
                                          {{5, 5}, {45, 5}, {45, 45}, {5, 45}, {5, 5}},
                                          {{55, 5}, {95, 5}, {95, 45}, {55, 45}, {55, 5}},
                                          {{5, 55}, {45, 55}, {45, 95}, {5, 95}, {5, 55}},
                                          {{55, 55}, {95, 55}, {95, 95}, {55, 95}, {55, 55}},
                                          {{25, 5}, {25, 45}}};
    std::vector<std::tuple<std::string, XY, std::vector<std::string>, bool>> ps = {
        {"road", {50, 50}, {}, true},          {"a1", {15, 25}, {"1000AA"}, false},
        {"a2", {35, 25}, {"1000AB"}, false},   {"b", {75, 25}, {"1000AC"}, false},
        {"c", {25, 75}, {"1000AD"}, false},    {"d", {75, 75}, {}, false}};
    std::mt19937 g(seed);
    std::shuffle(edges.begin(), edges.end(), g);
    std::shuffle(ps.begin(), ps.end(), g);
    for (auto& e : edges) add_edge(l, e);
    for (auto& [id, p, pcs, infra] : ps) add_parcel(l, id, p.x, p.y, pcs, infra, infra ? "41" : "11");
    l.build();
    assign_face_ids(m);
    freeze_source_ids(m);
    skeletonize(m, SkeletonOptions{});
    assign(m);
    assign_face_ids(m);
    auto rows = face_rows(m);
    MergeResult mr = merge(m);
    std::vector<std::vector<uint8_t>> out;
    WkbWriter w(m.srid);
    for (auto& r : rows) out.push_back(r.wkb.bytes());
    for (auto& r : mr.regions) out.push_back(w.multipolygon(r.geom));
    return out;
  };
  auto a = run(1);
  for (unsigned s = 2; s < 6; ++s) EXPECT_EQ(run(s), a) << "seed " << s;
}

// Issue 16, item 5: a dangling line crossing a road's boundary is removed
// with every trace of it (the vertices it made on the boundary): the map is
// byte for byte the one built without it.
TEST(Pipeline, DanglingEdgesLeaveNoTrace) {
  auto run = [](const std::vector<std::vector<XY>>& extra) {
    Model m;
    Loader l(m);
    // two blocks either side of a road, the road cut at x = 50
    add_rect(l, 0, 0, 100, 40);
    add_rect(l, 0, 50, 100, 90);
    add_rect(l, 0, 40, 100, 50);
    add_edge(l, {{50, 40}, {50, 50}});
    add_edge(l, {{30, 0}, {30, 40}});
    for (const auto& e : extra) add_edge(l, e);
    add_parcel(l, "a", 10, 20, {"1000AA"});
    add_parcel(l, "b", 60, 20, {"1000AB"});
    add_parcel(l, "c", 50, 70, {"1000AC"});
    add_parcel(l, "r1", 20, 45, {}, true, "41");
    add_parcel(l, "r2", 80, 45, {}, true, "41");
    l.build();
    assign_face_ids(m);
    freeze_source_ids(m);
    skeletonize(m, SkeletonOptions{});
    assign(m);
    assign_face_ids(m);
    std::vector<std::vector<uint8_t>> out;
    for (auto& r : face_rows(m)) out.push_back(r.wkb.bytes());
    MergeResult mr = merge(m);
    WkbWriter w(m.srid);
    for (auto& r : mr.regions) out.push_back(w.multipolygon(r.geom));
    return std::make_pair(out, stat(m, "dangling_edges_removed"));
  };
  const auto clean = run({});
  EXPECT_EQ(clean.second, 0);
  const std::vector<std::vector<std::vector<XY>>> cases = {
      {{{20, 47}, {20, 55}}},                       // from inside the road across its boundary into a block
      {{{70, 44}, {70, 55}}},                       // from the road across its boundary, into a block
      {{{40, 45}, {45, 40}, {45, 38}}},             // a bend, ending inside a block
      {{{30, 40}, {30, 46}}},                       // on from a node into the road
      {{{10, 40}, {10, 43}}, {{10, 43}, {12, 44}}}, // two rows, ending on a boundary
      {{{-5, 45}, {5, 45}}},                        // in from outside the town
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const auto dirty = run(cases[i]);
    EXPECT_GT(dirty.second, 0) << "case " << i;
    EXPECT_EQ(dirty.first, clean.first) << "case " << i;
  }
}
