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
    for (auto& r : rows) out.push_back(r.wkb);
    for (auto& r : mr.regions) out.push_back(w.multipolygon(r.geom));
    return out;
  };
  auto a = run(1);
  for (unsigned s = 2; s < 6; ++s) EXPECT_EQ(run(s), a) << "seed " << s;
}
