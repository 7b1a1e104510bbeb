// The small hand-made towns of the step tests (skeletonize_test.cpp,
// assign_test.cpp, merge_test.cpp, pipeline_test.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "helpers.h"
#include "output.h"

namespace ppc::test {

// A straight road [0,100]x[0,10] between two rows of parcels: north
// N1 [0,50]x[10,30] (1000AA) and N2 [50,100]x[10,30] (1000AB), south
// S [0,100]x[-20,0] (2000AA).
inline void street(Loader& l) {
  add_edge(l, {{0, -20}, {100, -20}, {100, 0}, {100, 10}, {100, 30}, {50, 30}, {0, 30}, {0, 10}, {0, 0}, {0, -20}});
  add_edge(l, {{0, 0}, {100, 0}});
  add_edge(l, {{0, 10}, {50, 10}, {100, 10}});
  add_edge(l, {{50, 10}, {50, 30}});
  add_parcel(l, "N1", 25, 20, {"1000AA"});
  add_parcel(l, "N2", 75, 20, {"1000AB"});
  add_parcel(l, "S", 50, -10, {"2000AA"});
  add_parcel(l, "road", 50, 5, {}, true, "41");
}

// The road grid of the SQL tests: a square with four blocks as holes.
inline void grid(Loader& l) {
  add_rect(l, 0, 0, 100, 100);
  add_rect(l, 5, 5, 45, 45);
  add_rect(l, 55, 5, 95, 45);
  add_rect(l, 5, 55, 45, 95);
  add_rect(l, 55, 55, 95, 95);
  add_edge(l, {{25, 5}, {25, 45}});
  add_parcel(l, "road", 50, 50, {}, true, "41");
  add_parcel(l, "a1", 15, 25, {"1000AA"});
  add_parcel(l, "a2", 35, 25, {"1000AB"});
  add_parcel(l, "b", 75, 25, {"1000AC"});
  add_parcel(l, "c", 25, 75, {"1000AD"});
  add_parcel(l, "d", 75, 75, {"1000AE"});
}

// A town loaded (M1) with its ids frozen, ready for M2.
inline void load_town(Model& m, void (*town)(Loader&)) {
  Loader l(m);
  town(l);
  l.build();
  assign_face_ids(m);
  freeze_source_ids(m);
}

inline double infra_area(const Model& m) {
  double a = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f)
    if (f->data().info >= 0 && m.faces[f->data().info].infrastructure) a += m.face_area(f);
  return a;
}

inline size_t infra_parts(const Model& m) {
  size_t n = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f)
    if (f->data().info >= 0 && m.faces[f->data().info].infrastructure) ++n;
  return n;
}

// The infrastructure parts of a skeletonized model: (source id, area), sorted.
inline std::vector<std::pair<int32_t, double>> parts_of(const Model& m) {
  std::vector<std::pair<int32_t, double>> out;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f)
    if (f->data().info >= 0 && m.faces[f->data().info].infrastructure)
      out.push_back({m.faces[f->data().info].source_id, std::round(m.face_area(f) * 1e6) / 1e6});
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace ppc::test
