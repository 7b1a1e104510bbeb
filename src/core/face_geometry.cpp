// ppc core: the geometry of the arrangement's faces: their polygons (rings
// split where a boundary touches itself, starting at their smallest vertex,
// holes attached to their shells) and their areas, summed in a fixed order.
#include "model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numeric>
#include <string>
#include <tuple>
#include <unordered_map>
#include <unordered_set>

namespace ppc {

namespace {

using Ccb = Arrangement::Ccb_halfedge_const_circulator;

// (relative to the ring's first vertex: in global coordinates the rounding
// of the products drowned a sliver's area, and a 0.3 mm skeleton triangle
// on the Otterlo BGT came out as a hole, its face as MULTIPOLYGON EMPTY)
double signed_area(const Ring& r) {
  double a = 0;
  const double x0 = r[0].x, y0 = r[0].y;
  for (size_t i = 0; i + 1 < r.size(); ++i)
    a += (r[i].x - x0) * (r[i + 1].y - y0) - (r[i + 1].x - x0) * (r[i].y - y0);
  return a / 2;
}

bool xy_less(const XY& a, const XY& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); }

// A closed ring rotated to start at its lexicographically smallest vertex:
// the same face gives the same bytes whichever halfedge CGAL starts at.
void start_at_smallest(Ring& r) {
  r.pop_back();
  std::rotate(r.begin(), std::min_element(r.begin(), r.end(), xy_less), r.end());
  r.push_back(r.front());
}

// Splits the closed walk of a CCB into simple loops at repeated vertices.
void ccb_loops(const Model& m, Ccb first, std::vector<Ring>& out) {
  {
    // the common case: a short walk in which no vertex repeats is the ring
    const void* seen[64];
    size_t n = 0;
    Ccb c = first;
    do seen[n++] = &*c->source();
    while (++c != first && n < 64);
    if (c == first) {
      std::sort(seen, seen + n);
      if (std::adjacent_find(seen, seen + n) == seen + n) {
        if (n < 3) return;
        Ring r;
        r.reserve(n + 1);
        do r.push_back(m.to_global(c->source()->point()));
        while (++c != first);
        r.push_back(r.front());
        start_at_smallest(r);
        out.push_back(std::move(r));
        return;
      }
    }
  }
  std::vector<Arrangement::Vertex_const_handle> stack;
  std::unordered_map<const void*, size_t> pos;
  auto emit = [&](size_t from) {
    Ring r;
    r.reserve(stack.size() - from + 1);
    for (size_t i = from; i < stack.size(); ++i) r.push_back(m.to_global(stack[i]->point()));
    r.push_back(r.front());
    start_at_smallest(r);
    if (r.size() >= 4) out.push_back(std::move(r));
  };
  Ccb c = first;
  do {
    auto v = c->source();
    auto it = pos.find(&*v);
    if (it != pos.end()) {
      size_t j = it->second;
      emit(j);
      for (size_t i = j + 1; i < stack.size(); ++i) pos.erase(&*stack[i]);
      stack.resize(j + 1);
    } else {
      pos.emplace(&*v, stack.size());
      stack.push_back(v);
    }
  } while (++c != first);
  if (stack.size() >= 3) emit(0);
}

}  // namespace

void attach_holes(MultiPolygon& shells, std::vector<Ring>& holes) {
  if (shells.size() == 1) {
    for (Ring& h : holes) shells[0].holes.push_back(std::move(h));
  } else if (!shells.empty()) {
    for (Ring& h : holes) {
      size_t best = 0;
      double best_area = -1;
      for (size_t i = 0; i < shells.size(); ++i) {
        const Ring& s = shells[i].shell;
        double minx = s[0].x, maxx = s[0].x, miny = s[0].y, maxy = s[0].y;
        for (const XY& p : s) {
          minx = std::min(minx, p.x), maxx = std::max(maxx, p.x);
          miny = std::min(miny, p.y), maxy = std::max(maxy, p.y);
        }
        if (h[0].x < minx || h[0].x > maxx || h[0].y < miny || h[0].y > maxy) continue;
        double a = signed_area(s);
        if (best_area < 0 || a < best_area) best = i, best_area = a;
      }
      shells[best].holes.push_back(std::move(h));
    }
  }
  holes.clear();
}

MultiPolygon Model::face_polygons(Arrangement::Face_const_handle f) const {
  std::vector<Ring> loops;
  if (f->has_outer_ccb()) ccb_loops(*this, f->outer_ccb(), loops);
  for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) ccb_loops(*this, *h, loops);
  // shells and holes in the order of their first vertex, not CGAL's
  std::sort(loops.begin(), loops.end(), [](const Ring& a, const Ring& b) { return xy_less(a[0], b[0]); });
  MultiPolygon shells;
  std::vector<Ring> holes;
  for (Ring& r : loops) {
    if (signed_area(r) > 0)
      shells.push_back(Polygon{std::move(r), {}});
    else
      holes.push_back(std::move(r));
  }
  attach_holes(shells, holes);
  return shells;
}

double Model::face_area(Arrangement::Face_const_handle f) const {
  // Shoelace in local grid units (small numbers, little cancellation), each
  // boundary cycle summed from its smallest vertex and the cycles added in
  // the order of those vertices: the last bits do not depend on where CGAL
  // starts a cycle or in which order it keeps the holes.
  auto ccb_area = [](Ccb first) {
    Ccb start = first, c = first;
    XY lo = approx_xy(first->source()->point());
    while (++c != first) {
      const XY p = approx_xy(c->source()->point());
      if (xy_less(p, lo)) lo = p, start = c;
    }
    double a = 0;
    c = start;
    do {
      const XY p = approx_xy(c->source()->point()), q = approx_xy(c->target()->point());
      a += p.x * q.y - q.x * p.y;
    } while (++c != start);
    return std::make_pair(lo, a / 2);
  };
  if (f->number_of_inner_ccbs() == 0) return f->has_outer_ccb() ? ccb_area(f->outer_ccb()).second * snap * snap : 0;
  std::vector<std::pair<XY, double>> parts;
  if (f->has_outer_ccb()) parts.push_back(ccb_area(f->outer_ccb()));
  for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) parts.push_back(ccb_area(*h));
  std::sort(parts.begin(), parts.end(), [](const auto& x, const auto& y) { return xy_less(x.first, y.first); });
  double a = 0;
  for (const auto& p : parts) a += p.second;
  return a * snap * snap;
}

}  // namespace ppc
