#include "merge.h"
#include "segtable.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <cstdio>
#include <tuple>

namespace ppc {

double face_quality(const FaceInfo& f) {
  if (f.code < 0 || f.iteration < 0) return 0;
  return 1.0 / std::sqrt(double(f.iteration) + 1.0);
}

namespace {
int32_t find(std::vector<int32_t>& p, int32_t x) {
  while (p[x] != x) x = p[x] = p[p[x]];
  return x;
}
}  // namespace

MergeResult merge(Model& m) {
  Stopwatch sw;
  MergeResult res;
  const size_t n = m.faces.size();
  std::vector<int32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  // Edges to keep: the ones with different postcode sets on their sides
  // (or the outside). Removing the others one by one makes CGAL move holes
  // between faces at every merge; one sweep over the kept edges into an
  // empty arrangement builds the regions directly. The kept edges are edges
  // of one arrangement, so they are disjoint but at their ends: the sweep
  // need not look for crossings.
  auto code_of = [&](int32_t fi) { return fi < 0 ? -2 : m.faces[fi].code; };
  std::vector<Segment> kept;
  SegmentTable<int32_t> left_face;  // directed kept edge -> the face on its left
  size_t seen = 0;
  for (auto e = m.arr.edges_begin(); e != m.arr.edges_end(); ++e) {
    if ((++seen & 4095) == 0) m.poll();
    int32_t a = e->face()->data().info, b = e->twin()->face()->data().info;
    if (a >= 0 && b >= 0 && code_of(a) == code_of(b)) {
      ++res.edges_removed;
      int32_t ra = find(parent, a), rb = find(parent, b);
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
      continue;
    }
    kept.emplace_back(e->source()->point(), e->target()->point());
    if (a >= 0) left_face.add(e->source()->point(), e->target()->point(), a);
    if (b >= 0) left_face.add(e->target()->point(), e->source()->point(), b);
  }
  m.poll();
  left_face.build();
  m.poll();
  // Per region (postcode set): counts and Q over its faces.
  std::map<int32_t, Region> by_code;
  double q_sum = 0;
  for (size_t i = 0; i < n; ++i) {
    const FaceInfo& f = m.faces[i];
    Region& r = by_code[f.code];
    r.code = f.code;
    ++r.faces;
    if (f.iteration == 0) ++r.addressed;
    if (f.iteration > 0) ++r.assigned;
    r.q += face_quality(f);
    q_sum += face_quality(f);
  }
  res.map_q = n ? q_sum / double(n) : 0;
  Arrangement regions;
  m.insert_polled<true>(regions, kept.begin(), kept.end());
  std::vector<Segment>().swap(kept);
  m.poll();
  for (auto f = regions.faces_begin(); f != regions.faces_end(); ++f) {
    if (f->is_unbounded()) continue;
    m.poll();
    int32_t fi = -1;
    auto walk = [&](Arrangement::Ccb_halfedge_const_circulator first) {
      auto c = first;
      do {
        if (const int32_t* lf = left_face.find(c->source()->point(), c->target()->point())) {
          fi = *lf;
          return;
        }
      } while (++c != first);
    };
    if (f->has_outer_ccb()) walk(f->outer_ccb());
    if (fi < 0) continue;  // cannot happen: every region edge came from the face map
    Region& r = by_code[m.faces[fi].code];
    ++r.parts;
    for (Polygon& p : m.face_polygons(f)) r.geom.push_back(std::move(p));
    r.area += m.face_area(f);
  }
  // freed here, each with a poll after it, not in one stretch at the return
  m.poll();
  left_face = SegmentTable<int32_t>();
  m.poll();
  regions.clear();
  m.poll();
  // Sorted by postcode set; the unassigned region (-1) last.
  std::vector<Region> out;
  for (auto& [code, r] : by_code) {
    r.q = r.faces ? r.q / r.faces : 0;
    out.push_back(std::move(r));
  }
  std::sort(out.begin(), out.end(), [&](const Region& a, const Region& b) {
    if ((a.code < 0) != (b.code < 0)) return b.code < 0;
    if (a.code < 0) return false;
    return m.codes[a.code] < m.codes[b.code];
  });
  // Polygons of a region in a stable order (by first shell vertex).
  for (Region& r : out)
    std::sort(r.geom.begin(), r.geom.end(), [](const Polygon& a, const Polygon& b) {
      return std::tie(a.shell[0].x, a.shell[0].y) < std::tie(b.shell[0].x, b.shell[0].y);
    });
  res.regions = std::move(out);
  double t = sw.seconds();
  size_t multi = 0;
  for (const Region& r : res.regions)
    if (r.parts > 1) ++multi;
  m.stat("edges_removed", double(res.edges_removed));
  m.stat("regions", double(res.regions.size()));
  m.stat("regions_with_several_parts", double(multi));
  m.stat("map_q", res.map_q);
  m.stat("seconds_M4", t);
  char q[32];
  std::snprintf(q, sizeof q, "%.4f", res.map_q);
  m.note("M4 merge: " + std::to_string(res.edges_removed) + " edges removed -> " +
         std::to_string(res.regions.size()) + " regions (" + std::to_string(multi) +
         " with several parts), map Q = " + q + m.secs(t));
  return res;
}

}  // namespace ppc
