#include "merge.h"

#include "stitch.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <cstdio>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <tuple>
#include <unordered_map>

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

struct XYHash {
  size_t operator()(const XY& p) const {
    uint64_t a, b;
    std::memcpy(&a, &p.x, 8), std::memcpy(&b, &p.y, 8);
    return std::hash<uint64_t>()(a * 0x9E3779B97F4A7C15ull ^ b);
  }
};
struct XYEq {
  bool operator()(const XY& p, const XY& q) const { return p.x == q.x && p.y == q.y; }
};

// The ring walks of M4 are split into simple loops at repeated vertices
// (where a region touches itself), as Model::face_polygons does for a CCB.
// The walk is read from its smallest halfedge (source, then target, in
// (x, y) order), so the loops do not depend on where the walk began.
void split_walk(const std::vector<XY>& walk, std::vector<std::vector<XY>>& out) {
  const size_t n = walk.size();
  size_t s0 = 0;
  auto less = [](const XY& p, const XY& q) { return std::tie(p.x, p.y) < std::tie(q.x, q.y); };
  for (size_t i = 1; i < n; ++i) {
    const XY &a = walk[i], &b = walk[(i + 1) % n], &c = walk[s0], &d = walk[(s0 + 1) % n];
    if (less(a, c) || (XYEq()(a, c) && less(b, d))) s0 = i;
  }
  std::vector<XY> stack;
  std::unordered_map<XY, size_t, XYHash, XYEq> pos;
  for (size_t k = 0; k < n; ++k) {
    const XY& v = walk[(s0 + k) % n];
    auto it = pos.find(v);
    if (it != pos.end()) {
      size_t j = it->second;
      if (stack.size() - j >= 3) out.emplace_back(stack.begin() + static_cast<std::ptrdiff_t>(j), stack.end());
      for (size_t i = j + 1; i < stack.size(); ++i) pos.erase(stack[i]);
      stack.resize(j + 1);
    } else {
      pos.emplace(v, stack.size());
      stack.push_back(v);
    }
  }
  if (stack.size() >= 3) out.push_back(std::move(stack));
}
}  // namespace

namespace {

// M4 in steps: join the faces across removed edges into parts, count and
// rate each region, trace the rings of every part, assemble the regions'
// polygons and areas, order them.
//
// Topo is the face map: the arrangement (ArrangementWalk below) or the
// stitched faces of a partitioned build (stitch.h). It gives halfedges H
// with face(h) (-1: outside), twin(h), next(h) around the face, source(h)
// (local coordinates), a mark per edge, and visits every edge once
// (each_edge) and every halfedge (each_halfedge).
template <class Topo>
class Merger {
 public:
  Merger(Model& m, Topo& t) : m_(m), t_(t), n_(m.faces.size()) {}

  MergeResult run() {
    Stopwatch sw;
    join_parts();
    rate_regions();
    trace_loops();
    assemble_regions();
    order_regions();
    report(sw.seconds());
    return std::move(res_);
  }

 private:
  using H = typename Topo::H;
  struct Loop {
    Ring ring;    // global coordinates, from its smallest vertex
    double area;  // signed, local grid units: > 0 a shell, < 0 a hole
  };

  int32_t code_of(int32_t fi) const { return fi < 0 ? -2 : m_.faces[fi].code; }
  // An edge is removed when the faces on its two sides have the same
  // postcode set.
  bool removed(H h) const {
    int32_t a = t_.face(h), b = t_.face(t_.twin(h));
    return a >= 0 && b >= 0 && code_of(a) == code_of(b);
  }

  // The faces a removed edge joins are one part of their region (union find).
  void join_parts() {
    parent_.resize(n_);
    std::iota(parent_.begin(), parent_.end(), 0);
    t_.each_edge([&](H e) {
      if ((++seen_ & 4095) == 0) m_.poll();
      t_.unmark(e);
      if (!removed(e)) return;
      ++res_.edges_removed;
      int32_t ra = find(parent_, t_.face(e)), rb = find(parent_, t_.face(t_.twin(e)));
      if (ra != rb) parent_[std::max(ra, rb)] = std::min(ra, rb);
    });
    m_.poll();
  }

  // Per region (postcode set): counts and Q over its faces, Q from the
  // number of faces per round (sum n_i / sqrt(i + 1) in round order): the
  // same faces in any order give the same bits.
  void rate_regions() {
    std::map<int32_t, std::vector<int64_t>> rounds_of;  // code -> faces per iteration
    std::vector<int64_t> rounds;
    auto q_of = [](const std::vector<int64_t>& per_round) {
      double q = 0;
      for (size_t i = 0; i < per_round.size(); ++i)
        if (per_round[i]) q += double(per_round[i]) / std::sqrt(double(i) + 1.0);
      return q;
    };
    for (size_t i = 0; i < n_; ++i) {
      const FaceInfo& f = m_.faces[i];
      Region& r = by_code_[f.code];
      r.code = f.code;
      ++r.faces;
      if (f.iteration == 0) ++r.addressed;
      if (f.iteration > 0) ++r.assigned;
      if (f.code < 0 || f.iteration < 0) continue;  // counts 0 (face_quality)
      std::vector<int64_t>& rr = rounds_of[f.code];
      const size_t it = static_cast<size_t>(f.iteration);
      if (rr.size() <= it) rr.resize(it + 1, 0);
      if (rounds.size() <= it) rounds.resize(it + 1, 0);
      ++rr[it], ++rounds[it];
    }
    for (auto& [code, rr] : rounds_of) by_code_[code].q = q_of(rr);
    res_.map_q = n_ ? q_of(rounds) / double(n_) : 0;
  }

  // The kept edges bound the regions: walking them with the region on the
  // left, and turning at each vertex past the removed edges, traces every
  // ring of every region straight from the face map (an arrangement of the
  // kept edges, swept anew, gave the same rings at 20 s of a 1M-parcel
  // build). The loops of each part (union-find root), in the order found.
  void trace_loops() {
    std::vector<XY> walk;
    std::vector<std::vector<XY>> loops;
    const size_t max_steps = 2 * t_.number_of_edges() + 1;
    t_.each_halfedge([&](H h) {
      if ((++seen_ & 4095) == 0) m_.poll();
      if (t_.marked(h) || t_.face(h) < 0 || removed(h)) return;
      walk.clear();
      H g = h;
      size_t steps = 0;
      do {
        t_.mark(g);
        walk.push_back(t_.source(g));
        H nx = t_.next(g);
        while (removed(nx)) {
          nx = t_.next(t_.twin(nx));
          if (++steps > max_steps) throw std::logic_error("M4: a region boundary does not close");
        }
        g = nx;
        if (++steps > max_steps) throw std::logic_error("M4: a region boundary does not close");
      } while (g != h);
      const int32_t part = find(parent_, t_.face(h));
      auto [it, fresh] = parts_.try_emplace(part);
      if (fresh) part_order_.push_back(part);
      loops.clear();
      split_walk(walk, loops);
      for (const std::vector<XY>& lp : loops) it->second.push_back(loop_of(lp));
    });
    m_.poll();
  }

  // A loop's ring from its smallest vertex, and its area summed from there.
  Loop loop_of(const std::vector<XY>& lp) const {
    Loop l;
    l.area = 0;
    size_t lo = 0;
    XY lo_xy = lp[0];
    for (size_t i = 1; i < lp.size(); ++i) {
      const XY p = lp[i];
      if (p.x < lo_xy.x || (p.x == lo_xy.x && p.y < lo_xy.y)) lo = i, lo_xy = p;
    }
    for (size_t k = 0; k < lp.size(); ++k) {
      const XY p = lp[(lo + k) % lp.size()], q = lp[(lo + k + 1) % lp.size()];
      l.area += p.x * q.y - q.x * p.y;
    }
    l.area /= 2;
    l.ring.reserve(lp.size() + 1);
    for (size_t i = 0; i < lp.size(); ++i) {
      const XY& p = lp[(lo + i) % lp.size()];
      l.ring.push_back(m_.to_global(p.x, p.y));
    }
    l.ring.push_back(l.ring.front());
    return l;
  }

  // Each part: its shells (normally one) with its holes. The area of a
  // region: its loops' areas (local units) added in the order of their first
  // vertex, not in the order the walks found them.
  void assemble_regions() {
    std::unordered_map<Region*, std::vector<std::pair<XY, double>>> loop_areas;
    for (int32_t part : part_order_) {
      std::vector<Loop>& ls = parts_[part];
      // (in the order of their first vertex, not of the walks: which shell
      // a hole goes to on a tie must not depend on the face map's order)
      std::sort(ls.begin(), ls.end(), [](const Loop& a, const Loop& b) {
        return std::tie(a.ring[0].x, a.ring[0].y, a.area) < std::tie(b.ring[0].x, b.ring[0].y, b.area);
      });
      Region& r = by_code_[m_.faces[part].code];
      ++r.parts;
      MultiPolygon shells;
      std::vector<Ring> holes;
      for (Loop& l : ls) {
        loop_areas[&r].push_back({l.ring[0], l.area});
        if (l.area > 0)
          shells.push_back(Polygon{std::move(l.ring), {}});
        else
          holes.push_back(std::move(l.ring));
      }
      attach_holes(shells, holes);  // (shells is never empty: a part has an outer boundary)
      for (Polygon& p : shells) {
        std::sort(p.holes.begin(), p.holes.end(), [](const Ring& a, const Ring& b) {
          return std::tie(a[0].x, a[0].y) < std::tie(b[0].x, b[0].y);
        });
        r.geom.push_back(std::move(p));
      }
      std::vector<Loop>().swap(ls);
    }
    m_.poll();
    decltype(parts_)().swap(parts_);
    for (auto& [r, la] : loop_areas) {
      std::sort(la.begin(), la.end(), [](const auto& a, const auto& b) {
        return std::tie(a.first.x, a.first.y, a.second) < std::tie(b.first.x, b.first.y, b.second);
      });
      double area = 0;
      for (const auto& x : la) area += x.second;
      r->area = area * m_.snap * m_.snap;
    }
    m_.poll();
  }

  // Sorted by postcode set, the unassigned region (-1) last; the polygons
  // of a region by their first shell vertex.
  void order_regions() {
    std::vector<Region> out;
    for (auto& [code, r] : by_code_) {
      r.q = r.faces ? r.q / r.faces : 0;
      out.push_back(std::move(r));
    }
    std::sort(out.begin(), out.end(), [&](const Region& a, const Region& b) {
      if ((a.code < 0) != (b.code < 0)) return b.code < 0;
      if (a.code < 0) return false;
      return m_.codes[a.code] < m_.codes[b.code];
    });
    for (Region& r : out)
      std::sort(r.geom.begin(), r.geom.end(), [](const Polygon& a, const Polygon& b) {
        return std::tie(a.shell[0].x, a.shell[0].y) < std::tie(b.shell[0].x, b.shell[0].y);
      });
    res_.regions = std::move(out);
  }

  void report(double t) {
    size_t multi = 0;
    for (const Region& r : res_.regions)
      if (r.parts > 1) ++multi;
    m_.stat("edges_removed", double(res_.edges_removed));
    m_.stat("regions", double(res_.regions.size()));
    m_.stat("regions_with_several_parts", double(multi));
    m_.stat("map_q", res_.map_q);
    m_.stat("seconds_M4", t);
    char q[32];
    std::snprintf(q, sizeof q, "%.4f", res_.map_q);
    m_.note("M4 merge: " + count_of(res_.edges_removed, "edge", "edges") + " removed -> " +
            count_of(res_.regions.size(), "region", "regions") + " (" + std::to_string(multi) +
            " with several parts), map Q = " + q + m_.secs(t));
  }

  Model& m_;
  Topo& t_;
  const size_t n_;
  MergeResult res_;
  size_t seen_ = 0;
  std::vector<int32_t> parent_;
  std::map<int32_t, Region> by_code_;
  std::unordered_map<int32_t, std::vector<Loop>> parts_;
  std::vector<int32_t> part_order_;
};

// The arrangement as M4's face map.
struct ArrangementWalk {
  using H = Arrangement::Halfedge_const_handle;
  const Model& m;
  template <class F>
  void each_edge(F&& f) const {
    for (auto e = m.arr.edges_begin(); e != m.arr.edges_end(); ++e) f(H(e));
  }
  template <class F>
  void each_halfedge(F&& f) const {
    for (auto h = m.arr.halfedges_begin(); h != m.arr.halfedges_end(); ++h) f(H(h));
  }
  int32_t face(H h) const { return h->face()->data().info; }
  H twin(H h) const { return h->twin(); }
  H next(H h) const { return h->next(); }
  XY source(H h) const { return approx_xy(h->source()->point()); }
  size_t number_of_edges() const { return m.arr.number_of_edges(); }
  void unmark(H e) const { e->data().mark = e->twin()->data().mark = 0; }
  void mark(H h) const { h->data().mark = 1; }
  bool marked(H h) const { return h->data().mark != 0; }
};

}  // namespace

MergeResult merge(Model& m) {
  ArrangementWalk w{m};
  return Merger<ArrangementWalk>(m, w).run();
}

MergeResult merge(Model& m, HalfedgeTable& t) { return Merger<HalfedgeTable>(m, t).run(); }

}  // namespace ppc
