#include "skeletonize.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Constrained_triangulation_face_base_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <CGAL/Spatial_sort_traits_adapter_2.h>
#include <CGAL/property_map.h>
#include <CGAL/hilbert_sort.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <list>
#include <numeric>
#include <set>
#include <unordered_map>

#include "wkb.h"

namespace ppc {

namespace {

// ---- the triangulation: doubles of the (local) arrangement coordinates ----
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
struct VInfo {
  int32_t v = -1;  // index into FaceBoundary::verts; -1: Steiner or constraint crossing
};
struct FInfo {
  int nesting = -1;
  int8_t type = -1;  // number of blocked edges; 4 = ignored (false 2-triangle)
  int32_t tri = -1;  // index into the face's triangle list
  bool inside() const { return nesting % 2 == 1; }
};
using Vb = CGAL::Triangulation_vertex_base_with_info_2<VInfo, K>;
using Fbi = CGAL::Triangulation_face_base_with_info_2<FInfo, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K, Fbi>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_predicates_tag>;
using TFace = CDT::Face_handle;
using TVertex = CDT::Vertex_handle;

// What one regular Steiner point costs M2 at its peak: the CDT vertex and
// its faces, the skeleton segment of its triangle, and that segment's edge
// in the arrangement after S2.5. Measured as the peak RssAnon growth of M2
// on one octagon road face with 1 and 2 million Steiner points (g++ 12 -O2,
// glibc malloc, x86-64, CGAL 5.5): 1,053 bytes per point, of which the CDT
// alone (vertex and 1.75 faces) is 176.
constexpr double kSteinerPointBytes = 1053;
// Steiner points of one face beyond which M2 refuses the spacing also
// without a memory ceiling (ppc.max_memory = 0): about 10 GB by the figure
// above, so that a mistyped spacing cannot take the machine's memory; it
// also keeps the triangle and segment indices far inside int32.
constexpr double kMaxSteinerPoints = 10e6;

struct P2 {
  double x = 0, y = 0;
};
inline P2 mid(P2 a, P2 b) { return {(a.x + b.x) / 2, (a.y + b.y) / 2}; }
// The centroid, summed in sorted order: the same doubles whichever vertex
// CGAL stores first in the triangle (which depends on the insertion order).
inline double sum3(double a, double b, double c) {
  if (a > b) std::swap(a, b);
  if (b > c) std::swap(b, c);
  if (a > b) std::swap(a, b);
  return (a + b) + c;
}
inline P2 centroid(P2 a, P2 b, P2 c) { return {sum3(a.x, b.x, c.x) / 3, sum3(a.y, b.y, c.y) / 3}; }
inline P2 of(const K::Point_2& p) { return {p.x(), p.y()}; }

// An end of a skeleton segment: a computed point, or an arrangement vertex.
struct End {
  P2 p;
  int32_t vertex = -1;
};
struct Seg {
  End a, b;
  int8_t kind;  // 1 skeleton, 2 branch
  int8_t type;  // triangle type, -1 branch
  std::vector<std::pair<double, P2>> splits;  // parameter along a->b, point
};

double tri_area(TFace t) {
  const auto &a = t->vertex(0)->point(), &b = t->vertex(1)->point(), &c = t->vertex(2)->point();
  return std::fabs((b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y())) / 2;
}

// Skeletonizes one face; appends its segments (local coordinates) to out.
class FaceSkeleton {
 public:
  FaceSkeleton(Model& m, const SkeletonOptions& opt, Arrangement::Face_handle f, SkeletonResult& res)
      : m_(m), opt_(opt), f_(f), res_(res), fi_(f->data().info) {}

  // Returns false (with an anomaly) when the face cannot be triangulated.
  bool run(std::vector<Seg>& out, std::vector<Arrangement::Vertex_handle>& verts_out) {
    collect_boundary();
    if (!triangulate()) return false;
    classify();
    make_segments();
    if (opt_.branches != Branches::None) make_branches();
    for (Seg& s : segs_) {
      tick();
      // vertex ids are local: rebase them onto the shared vertex table
      if (s.a.vertex >= 0) s.a.vertex = static_cast<int32_t>(verts_out.size()) + s.a.vertex;
      if (s.b.vertex >= 0) s.b.vertex = static_cast<int32_t>(verts_out.size()) + s.b.vertex;
      out.push_back(std::move(s));
    }
    verts_out.insert(verts_out.end(), verts_.begin(), verts_.end());
    return true;
  }

  size_t triangles() const { return tris_.size(); }
  size_t branches = 0, false2 = 0;
  int counts[4] = {0, 0, 0, 0};

 private:
  int32_t vid(Arrangement::Vertex_handle v) {
    auto it = index_.find(&*v);
    if (it != index_.end()) return it->second;
    int32_t i = static_cast<int32_t>(verts_.size());
    index_.emplace(&*v, i);
    verts_.push_back(v);
    const XY a = approx_xy(v->point());
    pts_.push_back({a.x, a.y});
    return i;
  }

  void collect_boundary() {
    auto walk = [&](Arrangement::Ccb_halfedge_circulator first) {
      auto c = first;
      do {
        tick();
        edges_.emplace_back(vid(c->source()), vid(c->target()));
      } while (++c != first);
    };
    if (f_->has_outer_ccb()) walk(f_->outer_ccb());
    for (auto h = f_->inner_ccbs_begin(); h != f_->inner_ccbs_end(); ++h) walk(*h);
  }

  // Every long loop of one face polls through this (a face can have
  // millions of triangles); Model::poll() is cheap, every 1024 steps of any
  // loop keeps the gaps short even under the sanitizers.
  void tick() {
    if ((++ticks_ & 1023) == 0) m_.poll();
  }

  // The order of CGAL::spatial_sort, a BRIO (a random order cut into
  // rounds, each a quarter of the next, each round in Hilbert order), made
  // in chunks with a poll between them: spatial_sort on millions of points
  // is one call of a second. A chunk is a random sample of its round, so
  // Hilbert order within chunks keeps the insertions local. Deterministic:
  // the shuffle has a fixed seed.
  std::vector<size_t> spatial_order(const std::vector<K::Point_2>& pts) {
    constexpr size_t kChunk = 16384;
    const size_t n = pts.size();
    std::vector<size_t> order(n);
    std::iota(order.begin(), order.end(), size_t(0));
    uint64_t state = 0x9e3779b97f4a7c15ULL;
    for (size_t i = n; i > 1; --i) {
      tick();
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;  // (Knuth's MMIX LCG)
      std::swap(order[i - 1], order[static_cast<size_t>((state >> 33) % i)]);
    }
    using Map = CGAL::Pointer_property_map<K::Point_2>::const_type;
    const CGAL::Spatial_sort_traits_adapter_2<K, Map> traits(CGAL::make_property_map(pts));
    for (size_t end = n; end > 16;) {  // (CGAL's thresholds: rounds of 16 points and more, ratio 1/4)
      const size_t begin = end / 4;
      for (size_t a = begin; a < end; a += kChunk) {
        CGAL::hilbert_sort(order.begin() + a, order.begin() + std::min(end, a + kChunk), traits);
        m_.poll();
      }
      end = begin;
    }
    return order;
  }

  // Inserts pts in a spatial order (n log n, where points in boundary order
  // make the Delaunay insertion quadratic, each point taking over the long
  // fan of its predecessor); out[i] is the vertex of pts[i]. Stops early
  // when inserted() returns false.
  void insert_sorted(const std::vector<K::Point_2>& pts, std::vector<TVertex>& out,
                     const std::function<bool(size_t, TVertex)>& inserted) {
    const std::vector<size_t> order = spatial_order(pts);
    out.assign(pts.size(), TVertex());
    TFace hint;
    for (size_t i : order) {
      tick();
      TVertex vh = cdt_.insert(pts[i], hint);
      out[i] = vh;
      hint = vh->face();
      if (!inserted(i, vh)) return;
    }
  }

  // The regular Steiner points of boundary edge e at `spacing` grid units:
  // floor(length / spacing) of them, evenly spaced strictly inside the edge.
  double steiner_count(const std::pair<int32_t, int32_t>& e, double spacing, double* len = nullptr) const {
    const P2 &a = pts_[e.first], &b = pts_[e.second];
    const double l = std::hypot(b.x - a.x, b.y - a.y);  // (hypot: no overflow at 1e300)
    if (len) *len = l;
    return std::floor(l / spacing);  // +inf when spacing underflows; checked by the caller
  }

  // Throws InputError when the Steiner points would not fit: more than the
  // memory ceiling allows, or than kMaxSteinerPoints. Counted in doubles
  // before anything is allocated (a tiny spacing makes counts beyond int64).
  void check_steiner_budget(double spacing) const {
    double total = 0, longest = 0;
    for (const auto& e : edges_) {
      double len;
      total += steiner_count(e, spacing, &len);
      longest = std::max(longest, len);
    }
    if (total == 0) return;
    const int64_t limit = m_.memory_limit();
    double allowed = kMaxSteinerPoints;
    double room = 0;
    if (limit > 0) {
      room = std::max(0.0, double(limit) - double(m_.memory_used()));
      allowed = std::min(allowed, std::floor(room / kSteinerPointBytes));
    }
    if (total <= allowed) return;  // (an infinite count fails this too)
    auto number = [](double n) {
      char buf[48];
      if (!std::isfinite(n))
        std::snprintf(buf, sizeof buf, "more than %g", std::numeric_limits<double>::max());
      else if (n < 1e15)
        std::snprintf(buf, sizeof buf, "%.0f", n);
      else
        std::snprintf(buf, sizeof buf, "%.3g", n);
      return std::string(buf);
    };
    char len_buf[64], spacing_buf[48];
    std::snprintf(len_buf, sizeof len_buf, "%.6g", longest * m_.snap);
    std::snprintf(spacing_buf, sizeof spacing_buf, "%g", opt_.steiner_spacing);
    const std::string parcel = face_parcel();
    std::string msg = "M2: steiner_spacing " + std::string(spacing_buf) + " m puts " + number(total) +
                      " Steiner points on the boundary of infrastructure face " + std::to_string(m_.faces[fi_].id) +
                      (parcel.empty() ? std::string() : " (parcel " + parcel + ")") + ", whose longest edge is " +
                      len_buf + " m; ";
    const bool by_memory = limit > 0 && allowed < kMaxSteinerPoints;
    if (by_memory) {
      char mem[128];
      std::snprintf(mem, sizeof mem, "about %s MB, more than the %.0f MB left under the memory limit of %.0f MB",
                    number(std::ceil(total * kSteinerPointBytes / 1048576.0)).c_str(), room / 1048576.0,
                    double(limit) / 1048576.0);
      msg += mem;
    } else {
      msg += "at most " + number(kMaxSteinerPoints) + " are allowed per face";
    }
    throw InputError(msg, std::string("Use a larger steiner_spacing, or steiner_spacing => 0 to add no regular Steiner "
                                      "points") +
                              (by_memory ? ", or raise the memory limit." : "."));
  }

  bool triangulate() {
    // The boundary vertices first, then the Steiner points: a Steiner point
    // that lands on a boundary vertex is dropped, two boundary vertices on
    // one point make the face untriangulable.
    std::vector<K::Point_2> points;
    points.reserve(pts_.size());
    for (const P2& p : pts_) points.emplace_back(p.x, p.y);
    bool ok = true;
    insert_sorted(points, handles_, [&](size_t i, TVertex vh) {
      if (vh->info().v != -1) return ok = false;
      vh->info().v = static_cast<int32_t>(i);
      return true;
    });
    if (!ok) {
      m_.add_anomaly("skeleton_skipped", face_parcel(), fi_, {},
                     "two boundary vertices round to the same point; the face was not split");
      return false;
    }
    const double spacing = opt_.steiner_spacing > 0 ? opt_.steiner_spacing / m_.snap : 0;
    std::vector<TVertex> steiner;
    std::vector<size_t> first(edges_.size() + 1, 0);  // edge k's Steiner points: [first[k], first[k + 1])
    if (spacing > 0) {
      check_steiner_budget(spacing);  // the counts below fit in size_t from here on
      for (size_t k = 0; k < edges_.size(); ++k)
        first[k + 1] = first[k] + static_cast<size_t>(steiner_count(edges_[k], spacing));
      points.clear();
      points.reserve(first.back());
      for (size_t k = 0; k < edges_.size(); ++k) {
        const P2 &a = pts_[edges_[k].first], &b = pts_[edges_[k].second];
        const double dx = b.x - a.x, dy = b.y - a.y;
        const size_t n = first[k + 1] - first[k];
        for (size_t i = 1; i <= n; ++i) {
          tick();
          const double t = double(i) / double(n + 1);
          points.emplace_back(a.x + t * dx, a.y + t * dy);
        }
      }
      insert_sorted(points, steiner, [](size_t, TVertex) { return true; });
      std::vector<K::Point_2>().swap(points);
    }
    // The constraints along each edge, through its Steiner points in order
    // (one that coincides with the previous point or a boundary vertex is
    // left out).
    for (size_t k = 0; k < edges_.size(); ++k) {
      const auto [a, b] = edges_[k];
      TVertex prev = handles_[a];
      for (size_t i = first[k]; i < first[k + 1]; ++i) {
        tick();
        const TVertex s = steiner[i];
        if (s == prev || s->info().v >= 0) continue;
        cdt_.insert_constraint(prev, s);
        prev = s;
      }
      tick();
      if (prev != handles_[b]) cdt_.insert_constraint(prev, handles_[b]);
    }
    mark_domains();
    return true;
  }

  void mark_region(TFace start, int index, std::list<CDT::Edge>& border) {
    if (start->info().nesting != -1) return;
    std::list<TFace> queue{start};
    while (!queue.empty()) {
      tick();
      TFace fh = queue.front();
      queue.pop_front();
      if (fh->info().nesting != -1) continue;
      fh->info().nesting = index;
      for (int i = 0; i < 3; ++i) {
        TFace n = fh->neighbor(i);
        if (n->info().nesting != -1) continue;
        if (fh->is_constrained(i))
          border.emplace_back(fh, i);
        else
          queue.push_back(n);
      }
    }
  }

  // Odd nesting level = inside the face (outer ring at level 1, holes at 2).
  void mark_domains() {
    for (TFace f : cdt_.all_face_handles()) {
      tick();
      f->info().nesting = -1;
    }
    std::list<CDT::Edge> border;
    mark_region(cdt_.infinite_face(), 0, border);
    while (!border.empty()) {
      CDT::Edge e = border.front();
      border.pop_front();
      TFace n = e.first->neighbor(e.second);
      if (n->info().nesting == -1) mark_region(n, e.first->info().nesting + 1, border);
    }
  }

  bool blocked(TFace t, int i) const {
    if (t->is_constrained(i)) return true;
    TFace n = t->neighbor(i);
    return !n->info().inside() || n->info().type == 4;
  }

  void classify() {
    for (TFace t : cdt_.finite_face_handles()) {
      tick();
      if (!t->info().inside()) continue;
      t->info().tri = static_cast<int32_t>(tris_.size());
      tris_.push_back(t);
      int c = 0;
      for (int i = 0; i < 3; ++i) c += t->is_constrained(i) ? 1 : 0;
      t->info().type = static_cast<int8_t>(c);
    }
    // (ii) false 2-triangles: small bulges are not road ends.
    if (opt_.false2_max_area > 0) {
      const double max_units = opt_.false2_max_area / (m_.snap * m_.snap);
      for (TFace t : tris_) {
        tick();
        if (t->info().type == 2 && tri_area(t) < max_units) t->info().type = 4, ++false2;
      }
      if (false2) {
        for (TFace t : tris_) {
          tick();
          if (t->info().type == 4) continue;
          int c = 0;
          for (int i = 0; i < 3; ++i) c += blocked(t, i) ? 1 : 0;
          t->info().type = static_cast<int8_t>(c);
        }
      }
    }
    for (TFace t : tris_) {
      tick();
      if (t->info().type >= 0 && t->info().type <= 3) ++counts[t->info().type];
    }
    if (opt_.keep_triangles) {
      for (TFace t : tris_) {
        tick();
        SkeletonTriangle st;
        st.face = fi_;
        st.type = t->info().type;
        for (int i = 0; i < 3; ++i) st.x[i] = t->vertex(i)->point().x(), st.y[i] = t->vertex(i)->point().y();
        res_.triangles.push_back(st);
      }
    }
    seg_of_tri_.assign(tris_.size(), {});
  }

  P2 pt(TFace t, int i) const { return of(t->vertex(i)->point()); }
  P2 m(TFace t, int i) const { return mid(pt(t, (i + 1) % 3), pt(t, (i + 2) % 3)); }
  End vend(TFace t, int i) const { return End{pt(t, i), t->vertex(i)->info().v}; }

  void add(TFace t, End a, End b, int8_t kind = 1) {
    if (a.p.x == b.p.x && a.p.y == b.p.y) return;
    seg_of_tri_[t->info().tri].push_back(static_cast<int32_t>(segs_.size()));
    segs_.push_back(Seg{a, b, kind, t->info().type, {}});
  }

  // The far end of the neighbour's skeleton segment that arrives at the
  // midpoint of edge i of t: gives the direction the skeleton comes from.
  P2 far_end(TFace t, int i) const {
    TFace n = t->neighbor(i);
    int j = n->index(t);
    switch (n->info().type) {
      case 1:
        for (int k = 0; k < 3; ++k)
          if (k != j && !blocked(n, k)) return m(n, k);
        break;
      case 2:
        return pt(n, j);
      default:
        break;
    }
    return centroid(pt(n, 0), pt(n, 1), pt(n, 2));
  }

  void junction_jones(TFace t) {
    P2 mm[3], d[3];
    for (int i = 0; i < 3; ++i) {
      mm[i] = m(t, i);
      P2 fe = far_end(t, i);
      d[i] = {mm[i].x - fe.x, mm[i].y - fe.y};
    }
    int best_a = 0, best_b = 1;
    double best = -2;
    for (int a = 0; a < 3; ++a)
      for (int b = a + 1; b < 3; ++b) {
        double na = std::hypot(d[a].x, d[a].y), nb = std::hypot(d[b].x, d[b].y);
        if (na == 0 || nb == 0) continue;
        double s = -(d[a].x * d[b].x + d[a].y * d[b].y) / (na * nb);
        if (s > best) best = s, best_a = a, best_b = b;
      }
    int c = 3 - best_a - best_b;
    P2 q = mid(mm[best_a], mm[best_b]);
    add(t, End{mm[best_a]}, End{q});
    add(t, End{q}, End{mm[best_b]});
    add(t, End{mm[c]}, End{q});
  }

  void make_segments() {
    std::vector<TFace> zeros;
    for (TFace t : tris_) {
      tick();
      switch (t->info().type) {
        case 2: {
          for (int k = 0; k < 3; ++k)
            if (!blocked(t, k)) {
              End apex = vend(t, k);
              // An apex that is no arrangement vertex (a Steiner point of a
              // sliver) would leave a stub: skip it.
              if (apex.vertex >= 0) add(t, apex, End{m(t, k)});
            }
          break;
        }
        case 1: {
          int c = 0;
          while (c < 3 && !blocked(t, c)) ++c;
          add(t, End{m(t, (c + 1) % 3)}, End{m(t, (c + 2) % 3)});
          break;
        }
        case 0:
          zeros.push_back(t);
          break;
        default:
          break;
      }
    }
    std::set<TFace> paired;
    if (opt_.junctions == Junctions::Jones) {
      // Crossings: two adjacent 0-triangles join their four segments at the
      // midpoint of the edge they share.
      for (TFace t : zeros) {
        tick();
        if (paired.count(t)) continue;
        int best = -1;
        double best_len = 0;
        for (int i = 0; i < 3; ++i) {
          TFace n = t->neighbor(i);
          if (n->info().type != 0 || !n->info().inside() || paired.count(n)) continue;
          P2 a = pt(t, (i + 1) % 3), b = pt(t, (i + 2) % 3);
          double len = std::hypot(a.x - b.x, a.y - b.y);
          if (best < 0 || len < best_len) best = i, best_len = len;
        }
        if (best < 0) continue;
        TFace n = t->neighbor(best);
        paired.insert(t);
        paired.insert(n);
        P2 s = m(t, best);
        int j = n->index(t);
        for (int k = 0; k < 3; ++k) {
          if (k != best) add(t, End{m(t, k)}, End{s});
          if (k != j) add(n, End{m(n, k)}, End{s});
        }
      }
    }
    for (TFace t : zeros) {
      tick();
      if (paired.count(t)) continue;
      if (opt_.junctions == Junctions::Jones) {
        junction_jones(t);
      } else {
        const P2 g = centroid(pt(t, 0), pt(t, 1), pt(t, 2));
        for (int i = 0; i < 3; ++i) add(t, End{m(t, i)}, End{g});
      }
    }
  }

  bool needs_branch(int32_t v) {
    auto av = verts_[v];
    if (av->degree() < 3) return false;
    if (!opt_.branches_at_postcode_boundaries_only) return true;
    std::set<int32_t> codes;
    auto c = av->incident_halfedges(), e = c;
    do {
      for (auto f : {c->face(), c->twin()->face()}) {
        if (f == f_ || f->data().info < 0) continue;
        codes.insert(m_.faces[f->data().info].code);
      }
    } while (++c != e);
    return codes.size() >= 2;
  }

  void make_branches() {
    std::vector<bool> reached(verts_.size(), false);
    for (const Seg& s : segs_) {
      tick();
      if (s.a.vertex >= 0) reached[s.a.vertex] = true;
      if (s.b.vertex >= 0) reached[s.b.vertex] = true;
    }
    for (int32_t v = 0; v < static_cast<int32_t>(verts_.size()); ++v) {
      tick();
      if (reached[v] || !needs_branch(v)) continue;
      TVertex vh = handles_[v];
      P2 p = pts_[v];
      bool done = false;
      if (opt_.branches == Branches::ClosestPoint) {
        // The star of a vertex is star-shaped from it: a segment from the
        // node to any skeleton point inside its incident triangles stays
        // inside the face.
        int32_t best_seg = -1;
        double best_d = 0, best_t = 0;
        auto fc = cdt_.incident_faces(vh), fe = fc;
        do {
          if (cdt_.is_infinite(fc) || !fc->info().inside() || fc->info().tri < 0) continue;
          for (int32_t si : seg_of_tri_[fc->info().tri]) {
            const Seg& s = segs_[si];
            double dx = s.b.p.x - s.a.p.x, dy = s.b.p.y - s.a.p.y;
            double len2 = dx * dx + dy * dy;
            double t = len2 > 0 ? ((p.x - s.a.p.x) * dx + (p.y - s.a.p.y) * dy) / len2 : 0;
            t = std::clamp(t, 0.0, 1.0);
            double cx = s.a.p.x + t * dx - p.x, cy = s.a.p.y + t * dy - p.y;
            double d = cx * cx + cy * cy;
            if (best_seg < 0 || d < best_d) best_seg = si, best_d = d, best_t = t;
          }
        } while (++fc != fe);
        if (best_seg >= 0 && best_d > 0) {
          Seg& s = segs_[best_seg];
          End target;
          if (best_t <= 1e-9) {
            target = s.a;
          } else if (best_t >= 1 - 1e-9) {
            target = s.b;
          } else {
            P2 c{s.a.p.x + best_t * (s.b.p.x - s.a.p.x), s.a.p.y + best_t * (s.b.p.y - s.a.p.y)};
            s.splits.emplace_back(best_t, c);
            target = End{c};
          }
          segs_.push_back(Seg{End{p, v}, target, 2, -1, {}});
          done = true;
        }
      }
      if (!done) {
        // S2.4.2: along the shortest incident open triangle edge to its midpoint.
        double best_len = 0;
        P2 best_mid;
        bool found = false;
        auto ec = cdt_.incident_edges(vh), ee = ec;
        do {
          TFace t = ec->first;
          int i = ec->second;
          if (cdt_.is_infinite(*ec) || t->is_constrained(i)) continue;
          TFace n = t->neighbor(i);
          if (!t->info().inside() || !n->info().inside() || t->info().type == 4 || n->info().type == 4) continue;
          P2 a = pt(t, (i + 1) % 3), b = pt(t, (i + 2) % 3);
          double len = std::hypot(a.x - b.x, a.y - b.y);
          if (!found || len < best_len) best_len = len, best_mid = mid(a, b), found = true;
        } while (++ec != ee);
        if (!found) continue;
        segs_.push_back(Seg{End{p, v}, End{best_mid}, 2, -1, {}});
      }
      ++branches;
    }
    // Split the skeleton segments where branches end on them.
    std::vector<Seg> extra;
    for (Seg& s : segs_) {
      tick();
      if (s.splits.empty()) continue;
      std::sort(s.splits.begin(), s.splits.end(), [](auto& x, auto& y) { return x.first < y.first; });
      End prev = s.a;
      End last = s.b;
      bool first = true;
      for (auto& [t, c] : s.splits) {
        if (c.x == prev.p.x && c.y == prev.p.y) continue;
        if (first) {
          s.b = End{c};
          first = false;
        } else {
          extra.push_back(Seg{prev, End{c}, s.kind, s.type, {}});
        }
        prev = End{c};
      }
      if (!(prev.p.x == last.p.x && prev.p.y == last.p.y)) extra.push_back(Seg{prev, last, s.kind, s.type, {}});
      s.splits.clear();
    }
    segs_.insert(segs_.end(), extra.begin(), extra.end());
  }

  std::string face_parcel() const {
    const FaceInfo& info = m_.faces[fi_];
    return info.parcel >= 0 ? m_.parcels[info.parcel].id : std::string();
  }

  Model& m_;
  const SkeletonOptions& opt_;
  Arrangement::Face_handle f_;
  SkeletonResult& res_;
  int32_t fi_;
  std::vector<Arrangement::Vertex_handle> verts_;
  std::vector<P2> pts_;
  std::unordered_map<const void*, int32_t> index_;
  std::vector<std::pair<int32_t, int32_t>> edges_;
  CDT cdt_;
  size_t ticks_ = 0;
  std::vector<TVertex> handles_;
  std::vector<TFace> tris_;
  std::vector<std::vector<int32_t>> seg_of_tri_;
  std::vector<Seg> segs_;
};

}  // namespace

SkeletonResult skeletonize(Model& m, const SkeletonOptions& opt) {
  Stopwatch sw;
  SkeletonResult res;
  std::vector<Arrangement::Face_handle> infra;
  size_t seen = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if ((++seen & 4095) == 0) m.poll();
    int32_t fi = f->data().info;
    if (fi >= 0 && m.faces[fi].infrastructure) infra.push_back(f);
  }
  // Deterministic order (the public M1 ids).
  std::sort(infra.begin(), infra.end(),
            [&](auto a, auto b) { return m.faces[a->data().info].id < m.faces[b->data().info].id; });

  std::vector<Seg> segs;
  std::vector<Arrangement::Face_handle> segs_fh;
  std::vector<Arrangement::Vertex_handle> verts;
  size_t triangles = 0, branches = 0, false2 = 0, skipped = 0;
  size_t counts[4] = {0, 0, 0, 0};
  for (size_t k = 0; k < infra.size(); ++k) {
    m.poll();
    int32_t fi = infra[k]->data().info;
    size_t first = segs.size();
    FaceSkeleton fs(m, opt, infra[k], res);
    if (!fs.run(segs, verts)) {
      ++skipped;
      continue;
    }
    triangles += fs.triangles();
    branches += fs.branches;
    false2 += fs.false2;
    for (int i = 0; i < 4; ++i) counts[i] += fs.counts[i];
    segs_fh.resize(segs.size(), infra[k]);
    for (size_t i = first; i < segs.size(); ++i) {
      if ((i & 4095) == 0) m.poll();
      const Seg& s = segs[i];
      res.segments.push_back(SkeletonSegment{fi, s.kind, s.type, s.a.p.x, s.a.p.y, s.b.p.x, s.b.p.y});
    }
  }
  double t_skel = sw.seconds();

  // S2.5: split the infrastructure faces by their skeletons.
  std::vector<Model::NewSegment> news;
  news.reserve(segs.size());
  for (size_t i = 0; i < segs.size(); ++i) {
    if ((i & 4095) == 0) m.poll();
    const Seg& g = segs[i];
    Model::NewSegment n{g.a.vertex >= 0 ? verts[g.a.vertex]->point() : Point(g.a.p.x, g.a.p.y),
                        g.b.vertex >= 0 ? verts[g.b.vertex]->point() : Point(g.b.p.x, g.b.p.y), segs_fh[i]->data().info,
                        EdgeKind::Skeleton};
    if (g.a.vertex >= 0) n.va = verts[g.a.vertex];
    if (g.b.vertex >= 0) n.vb = verts[g.b.vertex];
    n.fh = segs_fh[i];
    news.push_back(std::move(n));
  }
  std::vector<Arrangement::Face_handle>().swap(segs_fh);
  const size_t n_segments = segs.size();
  std::vector<Seg>().swap(segs);
  verts.clear();
  size_t faces_before = m.faces.size();
  // In place when the segments are cleanly noded (the usual case); else
  // one sweep over everything (split_faces clears the arrangement, so the
  // handles in news are not used there).
  Model::SplitOutcome split;
  const bool in_place = (opt.split_in_place || news.empty()) && m.split_faces_in_place(news, split);
  const std::string refused = split.refused;
  if (!in_place) split = m.split_faces(news);
  std::vector<Model::NewSegment>().swap(news);
  size_t boundary_splits = split.boundary_pieces, lost = split.lost, stubs = split.stubs;
  if (lost)
    m.add_anomaly("face_without_source", {}, -1, {}, std::to_string(lost) + " faces could not be traced back");
  if (boundary_splits)
    m.add_anomaly("skeleton_touches_boundary", {}, -1, {},
                  std::to_string(boundary_splits) + " boundary edges were split by skeleton segments");
  size_t parts = 0, parts_seen = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if ((++parts_seen & 4095) == 0) m.poll();
    int32_t fi = f->data().info;
    if (fi >= 0 && m.faces[fi].infrastructure) ++parts;
  }
  double t_all = sw.seconds();
  m.stat("infrastructure_faces", double(infra.size()));
  m.stat("triangles", double(triangles));
  m.stat("triangles_0", double(counts[0]));
  m.stat("triangles_1", double(counts[1]));
  m.stat("triangles_2", double(counts[2]));
  m.stat("false_2_triangles_ignored", double(false2));
  m.stat("skeleton_segments", double(n_segments));
  m.stat("branches", double(branches));
  m.stat("faces_skipped", double(skipped));
  m.stat("infrastructure_parts", double(parts));
  m.stat("new_faces", double(m.faces.size() - faces_before));
  m.stat("stub_edges_removed", double(stubs));
  m.stat("boundary_edges_split", double(boundary_splits));
  m.stat("split_in_place", in_place ? 1 : 0);
  m.stat("seconds_S2", t_skel);
  m.stat("seconds_S25", t_all - t_skel);
  m.note("M2 skeletonize: " + count_of(infra.size(), "infrastructure face", "infrastructure faces") + ", " +
         count_of(triangles, "triangle", "triangles") + " (" + std::to_string(counts[0]) + " 0-, " +
         std::to_string(counts[1]) + " 1-, " + std::to_string(counts[2]) + " 2-triangles, " +
         count_of(false2, "false 2-triangle", "false 2-triangles") + " ignored), " +
         count_of(n_segments, "skeleton segment", "skeleton segments") + " incl. " +
         count_of(branches, "branch", "branches") + m.secs(t_skel) + "; split into " +
         count_of(parts, "part", "parts") +
         (in_place ? " in place" : " by a sweep" + (refused.empty() ? "" : " (" + refused + ")")) +
         m.secs(t_all - t_skel));
  return res;
}

}  // namespace ppc
