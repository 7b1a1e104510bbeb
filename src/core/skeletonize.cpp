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

// Jones junctions: an arm's direction is read up to this many 1-triangles
// away from the 0-triangle; the third arm meets the other two's line no
// closer than this fraction of it to either end.
constexpr int kArmSteps = 8;
constexpr double kJunctionMin = 0.05;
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
  int32_t cut = -1;  // the point of opened cut `cut` (CutTable), an arrangement vertex from S2.5 on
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

// ---- cuts: edges between infrastructure faces of the same kind ----
struct Cut {
  Arrangement::Halfedge_handle he;  // the opened edge
  P2 p;                             // its midpoint: exact doubles, exactly on the edge
  Arrangement::Vertex_handle v;     // the vertex made at p before S2.5
  bool used = false;                // a skeleton segment ends at p
  bool end_only = false;            // between kinds: open only where the face ends (FaceSkeleton::open_ends)
};
struct CutTable {
  std::vector<Cut> cuts;
  std::unordered_map<const void*, int32_t> of_halfedge;  // both halfedges of each opened edge
};

// Infrastructure on both sides of h: 0 no, 1 of the same kind (the same
// culture code: a cut), 2 of different kinds (a bridge side, a quay).
int infra_pair(const Model& m, Arrangement::Halfedge_const_handle h) {
  auto f = h->face(), g = h->twin()->face();
  if (f == g || f->is_unbounded() || g->is_unbounded()) return 0;
  const int32_t a = f->data().info, b = g->data().info;
  if (a < 0 || b < 0 || !m.faces[a].infrastructure || !m.faces[b].infrastructure) return 0;
  const int32_t pa = m.faces[a].parcel, pb = m.faces[b].parcel;
  if (pa < 0 || pb < 0) return 0;
  const std::string &ca = m.parcels[pa].culture, &cb = m.parcels[pb].culture;
  return !ca.empty() && ca == cb ? 1 : 2;
}

// The edges to open (SkeletonOptions::join_cuts), per chain of edges
// between the same two infrastructure faces (joined at vertices of degree
// 2 where the chain turns by at most 45 degrees): the edge holding the chain's middle, when its midpoint P is exact and
// lies exactly on it, and no other boundary edge of the infrastructure
// faces involved (cuts left out) comes closer to P than ratio * |AB| / 2
// (A, B: the chain's ends). A cut (same kind) opens for both faces with
// kCutOpenRatio. An edge between different kinds (a bridge side) opens
// only for the face it ends (the water under a bridge), with
// kEndOpenRatio: that face's boundary turns away from the edge at both
// ends (45 to 135 degrees) while the other face's goes straight on (the
// road over the bridge; within 30 degrees); a quay stays closed.
CutTable find_cuts(Model& m, const std::vector<Arrangement::Face_handle>& infra) {
  CutTable table;
  std::unordered_map<const void*, bool> seen;  // edge (its first halfedge) -> visited
  auto key = [](Arrangement::Halfedge_const_handle h) -> const void* {
    return std::min<const void*>(&*h, &*h->twin());
  };
  auto xy = [](Arrangement::Vertex_const_handle v) {
    const XY a = approx_xy(v->point());
    return P2{a.x, a.y};
  };
  // the turn (radians, left positive) at the target of h to the next edge
  auto turn = [&](Arrangement::Halfedge_const_handle h, Arrangement::Halfedge_const_handle next) {
    const P2 a = xy(h->source()), b = xy(h->target()), c = xy(next->target());
    const double ux = b.x - a.x, uy = b.y - a.y, vx = c.x - b.x, vy = c.y - b.y;
    return std::atan2(ux * vy - uy * vx, ux * vx + uy * vy);
  };
  constexpr double kDeg = 3.14159265358979323846 / 180;
  struct Candidate {
    Arrangement::Halfedge_handle he;
    P2 p;
    double r;
    bool open_f, open_g;  // open for he->face(), for he->twin()->face()
    int kind;
    std::vector<const void*> chain;
  };
  std::vector<Candidate> cand;
  std::vector<Arrangement::Face_handle> involved;
  size_t ticks = 0;
  for (Arrangement::Face_handle f : infra) {
    bool has = false;
    auto scan = [&](Arrangement::Ccb_halfedge_circulator first) {
      auto c = first;
      do {
        if ((++ticks & 4095) == 0) m.poll();
        Arrangement::Halfedge_handle h = c;
        const int kind = infra_pair(m, h);
        if (kind == 0) continue;
        has = true;
        if (!seen.emplace(key(h), true).second) continue;
        // the chain through h: back, then forward, along vertices of degree 2
        std::vector<Arrangement::Halfedge_handle> chain{h};
        bool ring = false;
        // (a turn of more than 45 degrees ends a chain too: the side of a
        // bridge, then the quay of the same road along the canal)
        for (auto b = h; b->source()->degree() == 2 && std::fabs(turn(b->prev(), b)) <= 45 * kDeg;) {
          b = b->prev();
          if (b == h) {
            ring = true;
            break;
          }
          if (infra_pair(m, b) == 0) break;
          seen.emplace(key(b), true);
          chain.insert(chain.begin(), b);
        }
        for (auto e = h; !ring && e->target()->degree() == 2 && std::fabs(turn(e, e->next())) <= 45 * kDeg;) {
          e = e->next();
          if (e == chain.front()) {
            ring = true;
            break;
          }
          if (infra_pair(m, e) == 0) break;
          seen.emplace(key(e), true);
          chain.push_back(e);
        }
        if (ring) continue;  // a face bounded by one chain all round: nothing to join
        bool open_f = true, open_g = true;
        if (kind == 2) {
          // a face's boundary must turn away from the chain at both ends
          const double fa = turn(chain.front()->prev(), chain.front()), fb = turn(chain.back(), chain.back()->next());
          const auto gfirst = chain.back()->twin(), glast = chain.front()->twin();
          const double ga = turn(gfirst->prev(), gfirst), gb = turn(glast, glast->next());
          auto ends = [&](double a, double b) {
            return a >= 45 * kDeg && a <= 135 * kDeg && b >= 45 * kDeg && b <= 135 * kDeg;
          };
          open_f = ends(fa, fb);
          open_g = ends(ga, gb);
          if (!open_f && !open_g) continue;
        }
        std::vector<double> len(chain.size());
        double total = 0;
        for (size_t i = 0; i < chain.size(); ++i) {
          const P2 a = xy(chain[i]->source()), b = xy(chain[i]->target());
          total += len[i] = std::hypot(b.x - a.x, b.y - a.y);
        }
        size_t pick = 0;
        for (double run = 0; pick + 1 < chain.size() && run + len[pick] < total / 2; ++pick) run += len[pick];
        Arrangement::Halfedge_handle e = chain[pick];
        const P2 a{e->source()->point().x(), e->source()->point().y()},
            b{e->target()->point().x(), e->target()->point().y()};
        const P2 p = mid(a, b);
        const Point pe(p.x, p.y);
        if (!CGAL::collinear(e->source()->point(), pe, e->target()->point()) ||
            !CGAL::collinear_are_strictly_ordered_along_line(e->source()->point(), pe, e->target()->point()))
          continue;
        const P2 s = xy(chain.front()->source()), t = xy(chain.back()->target());
        const double d = std::hypot(t.x - s.x, t.y - s.y);
        if (!(d > 0)) continue;
        Candidate cd{e, p, (kind == 1 ? kCutOpenRatio : kEndOpenRatio) * d / 2, open_f, open_g, kind, {}};
        for (auto x : chain) cd.chain.push_back(key(x));
        std::sort(cd.chain.begin(), cd.chain.end());
        cand.push_back(std::move(cd));
      } while (++c != first);
    };
    if (f->has_outer_ccb()) scan(f->outer_ccb());
    for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) scan(*h);
    if (has) involved.push_back(f);
  }
  if (cand.empty()) return table;

  // The other boundary edges of the faces involved (cuts left out), in a
  // uniform grid of cells about one candidate diameter wide (pieces of at
  // most one cell length each go into the cells of their box).
  struct S {
    P2 a, b;
    const void* edge;
    const void* face;
  };
  std::vector<S> segs;
  double minx = std::numeric_limits<double>::max(), miny = minx;
  for (Arrangement::Face_handle f : involved) {
    auto walk = [&](Arrangement::Ccb_halfedge_circulator first) {
      auto c = first;
      do {
        if ((++ticks & 4095) == 0) m.poll();
        Arrangement::Halfedge_handle h = c;
        if (infra_pair(m, h) == 1) continue;
        const P2 a = xy(c->source()), b = xy(c->target());
        segs.push_back({a, b, key(h), &*f});
        minx = std::min({minx, a.x, b.x}), miny = std::min({miny, a.y, b.y});
      } while (++c != first);
    };
    if (f->has_outer_ccb()) walk(f->outer_ccb());
    for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) walk(*h);
  }
  std::vector<double> rs;
  for (const Candidate& c : cand) rs.push_back(c.r);
  std::nth_element(rs.begin(), rs.begin() + rs.size() / 2, rs.end());
  const double cell = std::max(2 * rs[rs.size() / 2], 1.0);
  auto cx = [&](double x) { return static_cast<int64_t>(std::floor((x - minx) / cell)); };
  auto cy = [&](double y) { return static_cast<int64_t>(std::floor((y - miny) / cell)); };
  auto ck = [](int64_t x, int64_t y) { return (static_cast<uint64_t>(x) << 32) ^ static_cast<uint64_t>(y & 0xffffffff); };
  std::vector<std::pair<uint64_t, uint32_t>> items;
  for (size_t i = 0; i < segs.size(); ++i) {
    if ((++ticks & 4095) == 0) m.poll();
    const S& s = segs[i];
    const double l = std::hypot(s.b.x - s.a.x, s.b.y - s.a.y);
    const double n = std::min(std::ceil(l / cell), 1e7);
    for (double k = 0; k < std::max(n, 1.0); ++k) {
      const double t0 = n > 0 ? k / n : 0, t1 = n > 0 ? (k + 1) / n : 1;
      const double x0 = s.a.x + t0 * (s.b.x - s.a.x), x1 = s.a.x + t1 * (s.b.x - s.a.x);
      const double y0 = s.a.y + t0 * (s.b.y - s.a.y), y1 = s.a.y + t1 * (s.b.y - s.a.y);
      for (int64_t x = cx(std::min(x0, x1)); x <= cx(std::max(x0, x1)); ++x)
        for (int64_t y = cy(std::min(y0, y1)); y <= cy(std::max(y0, y1)); ++y)
          items.emplace_back(ck(x, y), static_cast<uint32_t>(i));
    }
  }
  std::sort(items.begin(), items.end());
  items.erase(std::unique(items.begin(), items.end()), items.end());
  auto dist2 = [](P2 p, const S& s) {
    const double dx = s.b.x - s.a.x, dy = s.b.y - s.a.y, l2 = dx * dx + dy * dy;
    double t = l2 > 0 ? ((p.x - s.a.x) * dx + (p.y - s.a.y) * dy) / l2 : 0;
    t = std::clamp(t, 0.0, 1.0);
    const double ex = s.a.x + t * dx - p.x, ey = s.a.y + t * dy - p.y;
    return ex * ex + ey * ey;
  };
  for (const Candidate& c : cand) {
    m.poll();
    // a cut: no obstacle of any face; an edge between kinds: none of the face it opens for
    const void* faces[2] = {&*c.he->face(), &*c.he->twin()->face()};
    bool clear[2] = {c.open_f, c.open_g};
    for (int64_t x = cx(c.p.x - c.r); (clear[0] || clear[1]) && x <= cx(c.p.x + c.r); ++x)
      for (int64_t y = cy(c.p.y - c.r); (clear[0] || clear[1]) && y <= cy(c.p.y + c.r); ++y) {
        auto it = std::lower_bound(items.begin(), items.end(), std::make_pair(ck(x, y), uint32_t(0)));
        for (; it != items.end() && it->first == ck(x, y); ++it) {
          const S& s = segs[it->second];
          if (std::binary_search(c.chain.begin(), c.chain.end(), s.edge)) continue;
          if (dist2(c.p, s) >= c.r * c.r) continue;
          for (int k = 0; k < 2; ++k)
            if (c.kind == 1 || s.face == faces[k]) clear[k] = false;
        }
      }
    if (!clear[0] && !clear[1]) continue;
    const int32_t id = static_cast<int32_t>(table.cuts.size());
    table.cuts.push_back(Cut{c.he, c.p, {}, false, c.kind == 2});
    if (clear[0]) table.of_halfedge.emplace(&*c.he, id);
    if (clear[1]) table.of_halfedge.emplace(&*c.he->twin(), id);
  }
  return table;
}

// Skeletonizes one face; appends its segments (local coordinates) to out.
class FaceSkeleton {
 public:
  FaceSkeleton(Model& m, const SkeletonOptions& opt, Arrangement::Face_handle f, SkeletonResult& res,
               const CutTable& cuts)
      : m_(m), opt_(opt), f_(f), res_(res), fi_(f->data().info), cuts_(cuts) {}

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
  size_t branches = 0, false2 = 0, sliver_pairs = 0;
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
        int32_t cut = -1;
        if (!cuts_.of_halfedge.empty()) {
          auto it = cuts_.of_halfedge.find(&*c);
          if (it != cuts_.of_halfedge.end()) cut = it->second;
        }
        edge_cut_.push_back(cut);
      } while (++c != first);
    };
    if (f_->has_outer_ccb()) walk(f_->outer_ccb());
    for (auto h = f_->inner_ccbs_begin(); h != f_->inner_ccbs_end(); ++h) walk(*h);
    canonical_order();
  }

  // The face's vertices numbered in (x, y) order and its boundary edges
  // sorted by those numbers, so that everything after (the insertion order
  // of the triangulation, which decides among cocircular points; the order
  // of the skeleton's segments; every tie broken by a vertex number) is a
  // function of the face's geometry alone. The walk above starts at the
  // halfedges CGAL keeps for the face's boundaries, which depend on how the
  // arrangement was built: without this, an edge far away could change a
  // face's skeleton (measured with bench/partition_locality.sh; the
  // partitioned build needs each face's skeleton to be its own).
  void canonical_order() {
    const size_t n = pts_.size();
    std::vector<int32_t> by_xy(n);
    std::iota(by_xy.begin(), by_xy.end(), 0);
    std::sort(by_xy.begin(), by_xy.end(), [&](int32_t a, int32_t b) {
      return pts_[a].x < pts_[b].x || (pts_[a].x == pts_[b].x && pts_[a].y < pts_[b].y);
    });
    std::vector<int32_t> rank(n);
    for (size_t i = 0; i < n; ++i) rank[by_xy[i]] = static_cast<int32_t>(i);
    std::vector<Arrangement::Vertex_handle> verts(n);
    std::vector<P2> pts(n);
    for (size_t i = 0; i < n; ++i) verts[i] = verts_[by_xy[i]], pts[i] = pts_[by_xy[i]];
    verts_.swap(verts);
    pts_.swap(pts);
    for (auto& [v, i] : index_) i = rank[i];
    std::vector<size_t> order(edges_.size());
    std::iota(order.begin(), order.end(), size_t(0));
    for (auto& e : edges_) e = {rank[e.first], rank[e.second]};
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return edges_[a] < edges_[b]; });
    std::vector<std::pair<int32_t, int32_t>> edges(edges_.size());
    std::vector<int32_t> cut(edges_.size());
    for (size_t k = 0; k < order.size(); ++k) edges[k] = edges_[order[k]], cut[k] = edge_cut_[order[k]];
    edges_.swap(edges);
    edge_cut_.swap(cut);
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
      // (none on an opened cut: it stays one triangle edge, so that both
      // faces end their skeletons at its midpoint)
      for (size_t k = 0; k < edges_.size(); ++k)
        first[k + 1] = first[k] + (edge_cut_[k] >= 0 ? 0 : static_cast<size_t>(steiner_count(edges_[k], spacing)));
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
    for (size_t k = 0; k < edges_.size(); ++k)
      if (edge_cut_[k] >= 0) open_.emplace(pair_key(edges_[k].first, edges_[k].second), edge_cut_[k]);
    mark_domains();
    if (!open_.empty()) open_ends();
    cut_end_.assign(pts_.size(), false);
    for (size_t k = 0; k < edges_.size(); ++k) {
      if (edge_cut_[k] < 0) continue;
      if (!open_.count(pair_key(edges_[k].first, edges_[k].second))) {
        edge_cut_[k] = -1;
        continue;
      }
      cut_end_[edges_[k].first] = cut_end_[edges_[k].second] = true;
    }
    return true;
  }

  // An edge between kinds stays open only where this face ends at it: its
  // triangle has one more constrained edge (not an opened cut), a side of
  // the face at one of its ends (the water under a bridge); else (a 1-
  // triangle: the face runs along it, the road over the bridge) it is
  // closed again.
  void open_ends() {
    std::vector<uint64_t> close;
    for (size_t k = 0; k < edges_.size(); ++k) {
      const int32_t c = edge_cut_[k];
      if (c < 0 || !cuts_.cuts[c].end_only) continue;
      TFace fh;
      int i;
      if (!cdt_.is_edge(handles_[edges_[k].first], handles_[edges_[k].second], fh, i)) {
        close.push_back(pair_key(edges_[k].first, edges_[k].second));
        continue;
      }
      if (!fh->info().inside()) {
        TFace n = fh->neighbor(i);
        i = n->index(fh);
        fh = n;
      }
      int others = 0;
      for (int j = 1; j < 3; ++j) {
        const int e = (i + j) % 3;
        if (fh->is_constrained(e) && cut_of(fh, e) < 0) ++others;
      }
      if (!fh->info().inside() || others != 1) close.push_back(pair_key(edges_[k].first, edges_[k].second));
    }
    for (uint64_t key : close) open_.erase(key);
  }

  static uint64_t pair_key(int32_t a, int32_t b) {
    if (a > b) std::swap(a, b);
    return (static_cast<uint64_t>(static_cast<uint32_t>(a)) << 32) | static_cast<uint32_t>(b);
  }

  // The opened cut that edge i of t lies on (the whole cut edge is that
  // triangle edge), or -1.
  int32_t cut_of(TFace t, int i) const {
    if (open_.empty() || !t->is_constrained(i)) return -1;
    const int32_t a = t->vertex((i + 1) % 3)->info().v, b = t->vertex((i + 2) % 3)->info().v;
    if (a < 0 || b < 0) return -1;
    auto it = open_.find(pair_key(a, b));
    return it == open_.end() ? -1 : it->second;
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
    if (t->is_constrained(i)) return cut_of(t, i) < 0;  // an opened cut is open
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
      for (int i = 0; i < 3; ++i) c += t->is_constrained(i) && cut_of(t, i) < 0 ? 1 : 0;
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
  // The midpoint of edge i as a segment end: on an opened cut, the cut's point.
  End mend(TFace t, int i) const {
    const int32_t c = cut_of(t, i);
    if (c >= 0) return End{cuts_.cuts[c].p, -1, c};
    return End{m(t, i)};
  }

  void add(TFace t, End a, End b, int8_t kind = 1) {
    if (a.p.x == b.p.x && a.p.y == b.p.y) return;
    seg_of_tri_[t->info().tri].push_back(static_cast<int32_t>(segs_.size()));
    segs_.push_back(Seg{a, b, kind, t->info().type, {}});
  }

  // The far end of the neighbour's skeleton segment that arrives at the
  // midpoint of edge i of t: gives the direction the skeleton comes from.
  P2 far_end(TFace t, int i) const {
    if (cut_of(t, i) >= 0) {
      // across a cut the skeleton goes on in the next face: take it as
      // crossing the cut at right angles
      const P2 a = pt(t, (i + 1) % 3), b = pt(t, (i + 2) % 3), c = pt(t, i), mm = mid(a, b);
      P2 n{-(b.y - a.y), b.x - a.x};
      if (n.x * (c.x - mm.x) + n.y * (c.y - mm.y) > 0) n = {-n.x, -n.y};
      return {mm.x + n.x / 2, mm.y + n.y / 2};
    }
    TFace n = t->neighbor(i);
    int j = n->index(t);
    if (n->info().type == 2) return pt(n, j);
    if (n->info().type != 1) return centroid(pt(n, 0), pt(n, 1), pt(n, 2));
    // Along the arm's chain of 1-triangles until the skeleton is about one
    // edge length (the road's width) away: a rounded corner's fan or a
    // sliver next to the junction does not decide the arm's direction then.
    const P2 start = m(t, i), a = pt(t, (i + 1) % 3), b = pt(t, (i + 2) % 3);
    const double reach2 = (a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y);
    P2 far = start;
    for (int step = 0; step < kArmSteps; ++step) {
      int k = -1;
      for (int kk = 0; kk < 3; ++kk)
        if (kk != j && !blocked(n, kk)) k = kk;
      if (k < 0) break;
      far = m(n, k);
      if ((far.x - start.x) * (far.x - start.x) + (far.y - start.y) * (far.y - start.y) >= reach2) break;
      if (cut_of(n, k) >= 0) break;
      TFace nx = n->neighbor(k);
      if (!nx->info().inside()) break;
      j = nx->index(n);
      n = nx;
      if (n->info().type == 2) return pt(n, j);
      if (n->info().type != 1) break;
    }
    return far;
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
    // The third arm meets the line of the other two where its direction
    // hits it (Jones: at the middle), kept inside the segment between them.
    double u = 0.5;
    {
      const P2 e{mm[best_b].x - mm[best_a].x, mm[best_b].y - mm[best_a].y}, dc = d[c];
      const double den = e.x * dc.y - e.y * dc.x;
      if (std::hypot(dc.x, dc.y) > 0 && std::fabs(den) > 1e-12 * std::hypot(e.x, e.y) * std::hypot(dc.x, dc.y)) {
        const P2 w{mm[c].x - mm[best_a].x, mm[c].y - mm[best_a].y};
        const double s = (w.x * dc.y - w.y * dc.x) / den;  // along e
        const double r = (w.x * e.y - w.y * e.x) / den;    // along dc, from mm[c]: must be ahead
        if (std::isfinite(s) && r > 0) u = std::clamp(s, kJunctionMin, 1 - kJunctionMin);
      }
    }
    P2 q{mm[best_a].x + u * (mm[best_b].x - mm[best_a].x), mm[best_a].y + u * (mm[best_b].y - mm[best_a].y)};
    if (!(u > 0 && u < 1) || (q.x == mm[best_a].x && q.y == mm[best_a].y) || (q.x == mm[best_b].x && q.y == mm[best_b].y))
      q = mid(mm[best_a], mm[best_b]);
    add(t, mend(t, best_a), End{q});
    add(t, End{q}, mend(t, best_b));
    add(t, mend(t, c), End{q});
  }

  // Rounded crossings: an unpaired 0-triangle t whose edge i leads through
  // at most kSliverChainMax 1-triangles to another unpaired 0-triangle n,
  // along a skeleton path of at most kSliverChainRatio times the shorter
  // of the chain's two end edges: t and n are joined as if adjacent, each
  // joining its two other edges at the midpoint of its edge to the chain
  // (the chain keeps its 1-triangle segments). Every segment stays in its
  // triangle. The shortest chain wins; t in triangle order.
  void pair_across_slivers(const std::vector<TFace>& zeros, std::set<TFace>& paired) {
    for (TFace t : zeros) {
      tick();
      if (paired.count(t)) continue;
      TFace best_n;
      int best_i = -1, best_j = -1;
      double best_len = 0;
      for (int i = 0; i < 3; ++i) {
        if (blocked(t, i) || cut_of(t, i) >= 0) continue;
        TFace cur = t->neighbor(i);
        int in = cur->index(t);
        P2 last = m(t, i);
        double len = 0;
        const double e0 = std::hypot(pt(t, (i + 1) % 3).x - pt(t, (i + 2) % 3).x,
                                     pt(t, (i + 1) % 3).y - pt(t, (i + 2) % 3).y);
        for (int step = 0; step < kSliverChainMax; ++step) {
          if (!cur->info().inside() || cur->info().type != 1) break;
          int k = -1;
          for (int kk = 0; kk < 3; ++kk)
            if (kk != in && !blocked(cur, kk)) k = kk;
          if (k < 0 || cut_of(cur, k) >= 0) break;
          const P2 e = m(cur, k);
          len += std::hypot(e.x - last.x, e.y - last.y);
          last = e;
          TFace nx = cur->neighbor(k);
          const int j = nx->index(cur);
          if (nx->info().inside() && nx->info().type == 0) {
            const double e1 = std::hypot(pt(nx, (j + 1) % 3).x - pt(nx, (j + 2) % 3).x,
                                         pt(nx, (j + 1) % 3).y - pt(nx, (j + 2) % 3).y);
            if (nx != t && !paired.count(nx) && len <= kSliverChainRatio * std::min(e0, e1) &&
                (best_i < 0 || len < best_len))
              best_n = nx, best_i = i, best_j = j, best_len = len;
            break;
          }
          in = j;
          cur = nx;
        }
      }
      if (best_i < 0) continue;
      ++sliver_pairs;
      paired.insert(t);
      paired.insert(best_n);
      const End st{m(t, best_i)}, sn{m(best_n, best_j)};
      for (int k = 0; k < 3; ++k) {
        if (k != best_i) add(t, mend(t, k), st);
        if (k != best_j) add(best_n, mend(best_n, k), sn);
      }
    }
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
              if (apex.vertex >= 0) add(t, apex, mend(t, k));
            }
          break;
        }
        case 1: {
          int c = 0;
          while (c < 3 && !blocked(t, c)) ++c;
          add(t, mend(t, (c + 1) % 3), mend(t, (c + 2) % 3));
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
          if (k != best) add(t, mend(t, k), End{s});
          if (k != j) add(n, mend(n, k), End{s});
        }
      }
      if (opt_.pair_across_slivers) pair_across_slivers(zeros, paired);
    }
    for (TFace t : zeros) {
      tick();
      if (paired.count(t)) continue;
      if (opt_.junctions == Junctions::Jones) {
        junction_jones(t);
      } else {
        const P2 g = centroid(pt(t, 0), pt(t, 1), pt(t, 2));
        for (int i = 0; i < 3; ++i) add(t, mend(t, i), End{g});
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
      // (an end of an opened cut: the cut itself bounds the part there)
      if (reached[v] || cut_end_[v] || !needs_branch(v)) continue;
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
  const CutTable& cuts_;
  std::vector<int32_t> edge_cut_;                // per edges_ entry: the opened cut it is, or -1
  std::unordered_map<uint64_t, int32_t> open_;   // opened cut edges by pair_key of their vertices
  std::vector<bool> cut_end_;                    // per vertex: an end of an opened cut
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

  CutTable cuts;
  if (opt.join_cuts) cuts = find_cuts(m, infra);

  std::vector<Seg> segs;
  std::vector<Arrangement::Face_handle> segs_fh;
  std::vector<Arrangement::Vertex_handle> verts;
  size_t triangles = 0, branches = 0, false2 = 0, skipped = 0, sliver_pairs = 0;
  size_t counts[4] = {0, 0, 0, 0};
  for (size_t k = 0; k < infra.size(); ++k) {
    m.poll();
    int32_t fi = infra[k]->data().info;
    size_t first = segs.size();
    FaceSkeleton fs(m, opt, infra[k], res, cuts);
    if (!fs.run(segs, verts)) {
      ++skipped;
      continue;
    }
    triangles += fs.triangles();
    branches += fs.branches;
    false2 += fs.false2;
    sliver_pairs += fs.sliver_pairs;
    for (int i = 0; i < 4; ++i) counts[i] += fs.counts[i];
    segs_fh.resize(segs.size(), infra[k]);
    for (size_t i = first; i < segs.size(); ++i) {
      if ((i & 4095) == 0) m.poll();
      const Seg& s = segs[i];
      res.segments.push_back(SkeletonSegment{fi, s.kind, s.type, s.a.p.x, s.a.p.y, s.b.p.x, s.b.p.y});
    }
  }
  // The opened cuts that skeletons end on become arrangement vertices (the
  // cut edge split at its midpoint, an exact point of the edge), so that
  // S2.5 finds the segments ending at vertices. split_edge leaves the new
  // halfedges' data at its default: copied from the old edge.
  size_t joined = 0;
  for (const Seg& g : segs)
    for (const End* e : {&g.a, &g.b})
      if (e->cut >= 0) cuts.cuts[e->cut].used = true;
  for (Cut& c : cuts.cuts) {
    if (!c.used) continue;
    m.poll();
    Arrangement::Halfedge_handle he = c.he;
    const HalfedgeData d = he->data(), dt = he->twin()->data();
    const Point a = he->source()->point(), b = he->target()->point(), p(c.p.x, c.p.y);
    Arrangement::Halfedge_handle h1 = m.arr.split_edge(he, Kernel::Segment_2(a, p), Kernel::Segment_2(p, b));
    Arrangement::Halfedge_handle h2 = h1->next();
    h1->set_data(d), h2->set_data(d), h1->twin()->set_data(dt), h2->twin()->set_data(dt);
    c.v = h1->target();
    ++joined;
  }
  for (Seg& g : segs)
    for (End* e : {&g.a, &g.b})
      if (e->cut >= 0) {
        e->vertex = static_cast<int32_t>(verts.size());
        verts.push_back(cuts.cuts[e->cut].v);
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
  m.stat("cuts_joined", double(joined));
  m.stat("zero_pairs_across_slivers", double(sliver_pairs));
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
