#include "infrastructure_shape.h"

#include <cmath>
#include <cstdint>
#include <cstdio>

#include "union_find.h"

namespace ppc {

ShapeStats infrastructure_by_shape(Model& m) {
  Stopwatch sw;
  ShapeStats st;
  const size_t n = m.faces.size();
  std::vector<char> cand(n, 0);
  std::vector<double> area(n, 0);
  size_t seen = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    const int32_t i = f->data().info;
    if (i < 0) continue;
    if ((++seen & 1023) == 0) m.poll();
    const FaceInfo& info = m.faces[i];
    const bool eligible = info.origin == FaceOrigin::Unaddressed && !info.infrastructure;
    // (the area only where it counts: a candidate's, or a coded face's for the measurement)
    if (eligible || (info.parcel >= 0 && m.parcels[info.parcel].coded_infrastructure)) area[i] = m.face_area(f);
    if (!eligible) continue;
    if (area[i] < kShapeMinArea) continue;
    // the perimeter in whole nanometres: the same sum in any edge order
    int64_t p_nm = 0;
    auto walk = [&](Arrangement::Ccb_halfedge_const_circulator first) {
      auto e = first;
      do {
        const XY a = m.to_global(e->source()->point()), b = m.to_global(e->target()->point());
        p_nm += std::llround(std::hypot(b.x - a.x, b.y - a.y) * 1e9);
      } while (++e != first);
    };
    if (f->has_outer_ccb()) walk(f->outer_ccb());
    for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) walk(*h);
    const double p = double(p_nm) * 1e-9;
    if (p <= 0) continue;
    if (2 * area[i] / p <= kShapeMaxWidth && p * p / (4 * area[i]) >= kShapeMinElongation) {
      cand[i] = 1;
      ++st.candidates;
    }
  }
  // networks: candidates joined across the edges between them; a network
  // counts when it has two faces or more or touches infrastructure
  UnionFind uf(n);
  auto find = [&](int32_t x) { return uf.find(x); };
  std::vector<char> touches(n, 0);
  seen = 0;
  for (auto e = m.arr.edges_begin(); e != m.arr.edges_end(); ++e) {
    if ((++seen & 4095) == 0) m.poll();
    const int32_t a = e->face()->data().info, b = e->twin()->face()->data().info;
    if (a < 0 || b < 0 || a == b) continue;
    if (cand[a] && cand[b]) {
      uf.join(a, b);
    } else if (cand[a] && m.faces[b].infrastructure) {
      touches[a] = 1;
    } else if (cand[b] && m.faces[a].infrastructure) {
      touches[b] = 1;
    }
  }
  std::vector<int32_t> size(n, 0);
  std::vector<char> net_touches(n, 0);
  for (size_t i = 0; i < n; ++i)
    if (cand[i]) {
      const int32_t r = find(static_cast<int32_t>(i));
      ++size[r];
      if (touches[i]) net_touches[r] = 1;
    }
  for (size_t i = 0; i < n; ++i) {
    FaceInfo& info = m.faces[i];
    if (cand[i]) {
      const int32_t r = find(static_cast<int32_t>(i));
      if (size[r] >= 2 || net_touches[r]) {
        info.infrastructure = true;
        info.origin = FaceOrigin::Infrastructure;
        ++st.classified;
        st.classified_area += area[i];
      }
    }
    const bool coded = info.parcel >= 0 && m.parcels[info.parcel].coded_infrastructure;
    if (coded) st.coded_area += area[i];
    if (coded && cand[i] && info.infrastructure) st.both_area += area[i];
  }
  const double t = sw.seconds();
  m.stat("faces_of_road_shape", double(st.candidates));
  m.stat("faces_infrastructure_by_shape", double(st.classified));
  m.stat("area_infrastructure_by_shape", st.classified_area);
  m.stat("seconds_infrastructure_by_shape", t);
  std::string measured;
  if (m.infrastructure_mode == 1 && st.coded_area > 0) {
    const double precision = st.classified_area > 0 ? st.both_area / st.classified_area : 0;
    const double recall = st.both_area / st.coded_area;
    m.stat("shape_precision_by_area", precision);
    m.stat("shape_recall_by_area", recall);
    char buf[160];
    std::snprintf(buf, sizeof buf, "; against the culture codes, by area: precision %.3f, recall %.3f", precision, recall);
    measured = buf;
  } else if (m.infrastructure_mode == 1) {
    measured = "; no parcel is coded infrastructure to measure against";
  }
  char a[64];
  std::snprintf(a, sizeof a, "%.0f", st.classified_area);
  m.note("infrastructure by shape: " + count_of(st.candidates, "face", "faces") + " without address long and narrow, " +
         std::to_string(st.classified) + " of them in a network made infrastructure (" + a + " m2)" + measured +
         m.secs(t));
  return st;
}

}  // namespace ppc
