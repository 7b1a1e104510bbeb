// ppc core, step S2.5 of the paper (section 2.2): split faces by new
// segments (the skeletons of M2, and the cuts of recommendation 3): by one
// sweep that rebuilds the arrangement, or in place, face by face, where the
// segments are cleanly noded (see Model::split_faces_in_place).
#include "model.h"
#include "segtable.h"
#include "sweep.h"

#include <CGAL/Arr_accessor.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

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

// ---- S2.5 by a sweep ----

namespace ppc {

namespace {

// Curves in sweep order (by their xy-smaller end, then the other end): the
// sweep makes its events and subcurves in input order, so sorted input
// keeps both near each other in memory (the input was in face order).
void sort_for_sweep(std::vector<Segment>& curves) {
  struct Key {
    double x0, y0, x1, y1;
    uint32_t i;
  };
  std::vector<Key> keys;
  keys.reserve(curves.size());
  for (size_t i = 0; i < curves.size(); ++i) {
    XY a = approx_xy(curves[i].source()), b = approx_xy(curves[i].target());
    if (b.x < a.x || (b.x == a.x && b.y < a.y)) std::swap(a, b);
    keys.push_back({a.x, a.y, b.x, b.y, static_cast<uint32_t>(i)});
  }
  std::sort(keys.begin(), keys.end(), [](const Key& p, const Key& q) {
    return std::tie(p.x0, p.y0, p.x1, p.y1, p.i) < std::tie(q.x0, q.y0, q.x1, q.y1, q.i);
  });
  std::vector<Segment> sorted;
  sorted.reserve(curves.size());
  for (const Key& k : keys) sorted.push_back(curves[k.i]);
  curves.swap(sorted);
}

}  // namespace

Model::SplitOutcome Model::split_faces(const std::vector<NewSegment>& segs) {
  SplitOutcome out;
  // The old directed halfedges: old face and kind, so that the old
  // arrangement can be cleared before the sweep (the new one is built in
  // its place; the two never exist at once).
  struct OldHalf {
    int32_t face;
    EdgeKind kind;
  };
  SegmentTable<OldHalf> old_half;
  std::vector<Segment> curves;
  curves.reserve(arr.number_of_edges() + segs.size());
  old_half.reserve(2 * arr.number_of_edges());
  for (auto e = arr.edges_begin(); e != arr.edges_end(); ++e) {
    if ((curves.size() & 4095) == 0) poll();
    const Point &a = e->source()->point(), &b = e->target()->point();
    curves.emplace_back(a, b);
    old_half.add(a, b, OldHalf{e->face()->data().info, e->data().kind});
    old_half.add(b, a, OldHalf{e->twin()->face()->data().info, e->data().kind});
  }
  poll();
  old_half.build();
  // new segments (both directions) -> their face and kind
  SegmentTable<std::pair<int32_t, EdgeKind>> new_face;
  new_face.reserve(2 * segs.size());
  for (size_t i = 0; i < segs.size(); ++i) {
    if ((i & 4095) == 0) poll();
    const NewSegment& s = segs[i];
    if (s.a == s.b) continue;
    curves.emplace_back(s.a, s.b);
    new_face.add(s.a, s.b, {s.face, s.kind});
    new_face.add(s.b, s.a, {s.face, s.kind});
  }
  poll();
  new_face.build();
  poll();
  sort_for_sweep(curves);
  poll();
  arr.clear();
  poll();
  insert_polled(arr, curves.begin(), curves.end());
  std::vector<Segment>().swap(curves);
  poll();

  auto old_of = [&](Arrangement::Halfedge_handle h) {
    return old_half.find(h->source()->point(), h->target()->point());
  };
  auto new_of = [&](Arrangement::Halfedge_handle h) {
    return new_face.find(h->source()->point(), h->target()->point());
  };
  size_t seen = 0;
  for (auto e = arr.edges_begin(); e != arr.edges_end(); ++e) {
    if ((++seen & 4095) == 0) poll();
    EdgeKind kind = EdgeKind::Boundary;
    if (const OldHalf* o = old_of(e)) {
      kind = o->kind;
    } else {
      if (const auto* nf = new_of(e))
        kind = nf->second;
      else
        ++out.boundary_pieces;  // a piece of an old edge that a new segment ended on
    }
    e->data().kind = e->twin()->data().kind = kind;
  }
  out.part_of.resize(faces.size());
  std::iota(out.part_of.begin(), out.part_of.end(), 0);
  std::vector<bool> reused(faces.size(), false);
  for (auto f = arr.faces_begin(); f != arr.faces_end(); ++f) {
    if ((++seen & 1023) == 0) poll();
    if (f->is_unbounded()) {
      f->data().info = -1;
      continue;
    }
    int32_t src = -1;
    bool outside = false;
    auto look = [&](Arrangement::Ccb_halfedge_circulator first) {
      auto c = first;
      do {
        Arrangement::Halfedge_handle h = c;
        if (const OldHalf* o = old_of(h)) {
          if (o->face >= 0) {
            src = o->face;
            return;
          }
          outside = true;  // a bounded face outside the map (a hole of the extent)
          return;
        } else {
          if (const auto* nf = new_of(h)) {
            src = nf->first;
            return;
          }
        }
      } while (++c != first);
    };
    if (f->has_outer_ccb()) look(f->outer_ccb());
    for (auto h = f->inner_ccbs_begin(); src < 0 && !outside && h != f->inner_ccbs_end(); ++h) look(*h);
    if (outside) {
      f->data().info = -1;
      continue;
    }
    if (src < 0) {
      ++out.lost;
      f->data().info = static_cast<int32_t>(faces.size());
      faces.emplace_back();
      out.part_of.push_back(static_cast<int32_t>(faces.size() - 1));
      continue;
    }
    if (!reused[src]) {
      reused[src] = true;
      f->data().info = src;
    } else {
      f->data().info = static_cast<int32_t>(faces.size());
      faces.push_back(faces[src]);
      out.part_of.push_back(src);
    }
  }
  poll();
  // New pieces that split nothing (stubs) are removed.
  for (;;) {
    poll();
    std::vector<Arrangement::Halfedge_handle> dangling;
    for (auto e = arr.edges_begin(); e != arr.edges_end(); ++e)
      if (e->data().kind != EdgeKind::Boundary && e->face() == e->twin()->face()) dangling.push_back(e);
    if (dangling.empty()) break;
    for (auto e : dangling) arr.remove_edge(e);
    out.stubs += dangling.size();
  }
  return out;
}

}  // namespace ppc

// ---- S2.5 in place ----

namespace ppc {

namespace {

using EK = CGAL::Exact_predicates_inexact_constructions_kernel;

// Open-addressing tables reused from face to face (no node allocations).
class FlatU64Set {
 public:
  void reset(size_t n) {
    size_t cap = 16;
    while (cap < 2 * n) cap <<= 1;
    slots_.assign(cap, 0);
  }
  bool insert(uint64_t k) {  // k != 0
    const size_t mask = slots_.size() - 1;
    for (size_t i = mix(k) & mask;; i = (i + 1) & mask) {
      if (slots_[i] == k) return false;
      if (slots_[i] == 0) return slots_[i] = k, true;
    }
  }
  static uint64_t mix(uint64_t a) {
    a ^= a >> 31;
    a *= 0xbf58476d1ce4e5b9ULL;
    return a ^ (a >> 29);
  }

 private:
  std::vector<uint64_t> slots_;
};

// Compressed adjacency (one allocation, not one per node).
struct Csr {
  std::vector<uint32_t> start;
  std::vector<std::pair<int32_t, int32_t>> to;  // (neighbour, edge)
  Csr(size_t n_nodes, const std::vector<std::array<int32_t, 2>>& edges, const std::vector<bool>* skip = nullptr)
      : start(n_nodes + 1, 0) {
    for (size_t e = 0; e < edges.size(); ++e)
      if (!skip || !(*skip)[e]) ++start[edges[e][0] + 1], ++start[edges[e][1] + 1];
    for (size_t v = 0; v < n_nodes; ++v) start[v + 1] += start[v];
    to.resize(start[n_nodes]);
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t e = 0; e < edges.size(); ++e) {
      if (skip && (*skip)[e]) continue;
      const int32_t a = edges[e][0], b = edges[e][1];
      to[fill[a]++] = {b, static_cast<int32_t>(e)};
      to[fill[b]++] = {a, static_cast<int32_t>(e)};
    }
  }
  size_t begin(int32_t v) const { return start[v]; }
  size_t end(int32_t v) const { return start[v + 1]; }
  bool empty(int32_t v) const { return start[v] == start[v + 1]; }
};

struct XYHash {
  size_t operator()(const std::pair<double, double>& k) const {
    uint64_t a, b;
    std::memcpy(&a, &k.first, 8);
    std::memcpy(&b, &k.second, 8);
    a ^= b + 0x9e3779b97f4a7c15ULL + (a << 6) + (a >> 2);
    a ^= a >> 31;
    a *= 0xbf58476d1ce4e5b9ULL;
    return static_cast<size_t>(a ^ (a >> 29));
  }
};

// One face's split: its nodes (boundary vertices and new points) and the
// segments to insert, in insertion order.
}  // namespace

struct FacePlan {
  struct Node {
    XY p;
    Arrangement::Vertex_handle v;  // null: a new point
    int32_t ccb = -1;              // the boundary cycle (0 outer, 1.. inner); -1 new point
  };
  struct Edge {
    int32_t u, w;
    EdgeKind kind;
  };
  Arrangement::Face_handle f;
  std::vector<Node> nodes;
  std::vector<Edge> edges;
  size_t stubs = 0;
};

namespace {

// True when no segment of `segs` (indices >= first_new are new, the others
// boundary) meets another one except at a common end node, and no two
// overlap. Exact predicates on the doubles; a uniform grid finds the pairs.
// Polls the model now and then (a face's check can take a second).
const char* not_noded(const Model& m, const std::vector<std::array<int32_t, 2>>& segs, size_t first_new,
                      const std::vector<FacePlan::Node>& nodes) {
  const size_t n = segs.size();
  if (n - first_new == 0) return nullptr;
  double minx = nodes[segs[0][0]].p.x, maxx = minx, miny = nodes[segs[0][0]].p.y, maxy = miny;
  for (const auto& s : segs)
    for (int32_t e : s) {
      const XY& p = nodes[e].p;
      minx = std::min(minx, p.x), maxx = std::max(maxx, p.x), miny = std::min(miny, p.y), maxy = std::max(maxy, p.y);
    }
  const int g = static_cast<int>(std::clamp(std::ceil(std::sqrt(double(n)) / 2), 1.0, 512.0));
  const double cw = std::max((maxx - minx) / g, 1e-300), ch = std::max((maxy - miny) / g, 1e-300);
  auto cell = [&](double v, double lo, double w) { return std::clamp(static_cast<int>((v - lo) / w), 0, g - 1); };
  struct Box {
    int x0, y0, x1, y1;
  };
  std::vector<Box> box(n);
  const size_t n_cells = static_cast<size_t>(g) * g;
  // The cells the boxes cover, counted in 64 bits before anything is made:
  // long diagonal segments can cover most of the grid each. Past the limit
  // the in-place check is refused (the sweep splits the faces instead).
  constexpr uint64_t kMaxItems = uint64_t(1) << 26;
  uint64_t items = 0;
  for (size_t i = 0; i < n; ++i) {
    const XY &a = nodes[segs[i][0]].p, &b = nodes[segs[i][1]].p;
    Box& bx = box[i];
    bx.x0 = cell(std::min(a.x, b.x), minx, cw), bx.x1 = cell(std::max(a.x, b.x), minx, cw);
    bx.y0 = cell(std::min(a.y, b.y), miny, ch), bx.y1 = cell(std::max(a.y, b.y), miny, ch);
    items += uint64_t(bx.x1 - bx.x0 + 1) * uint64_t(bx.y1 - bx.y0 + 1);
    if (items > kMaxItems) return "its segments cover too many cells of the noding check's grid";
  }
  m.poll();
  std::vector<uint32_t> cell_start(n_cells + 1, 0);
  for (size_t i = 0; i < n; ++i)
    for (int y = box[i].y0; y <= box[i].y1; ++y)
      for (int x = box[i].x0; x <= box[i].x1; ++x) ++cell_start[static_cast<size_t>(y) * g + x + 1];
  for (size_t c = 0; c < n_cells; ++c) cell_start[c + 1] += cell_start[c];
  std::vector<uint32_t> in_cell(cell_start[n_cells]);
  {
    std::vector<uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
    for (size_t i = 0; i < n; ++i)
      for (int y = box[i].y0; y <= box[i].y1; ++y)
        for (int x = box[i].x0; x <= box[i].x1; ++x)
          in_cell[fill[static_cast<size_t>(y) * g + x]++] = static_cast<uint32_t>(i);
  }
  m.poll();
  auto pt = [&](int32_t k) { return EK::Point_2(nodes[k].p.x, nodes[k].p.y); };
  uint64_t pairs = 0;
  for (size_t c = 0; c < n_cells; ++c) {
    const uint32_t* in = in_cell.data() + cell_start[c];
    const size_t n_in = cell_start[c + 1] - cell_start[c];
    const int cx = static_cast<int>(c % g), cy = static_cast<int>(c / g);
    if ((c & 1023) == 0) m.poll();
    for (size_t a = 0; a < n_in; ++a)
      for (size_t b = a + 1; b < n_in; ++b) {
        if ((++pairs & 65535) == 0) m.poll();
        const uint32_t i = in[a], j = in[b];
        if (i < first_new && j < first_new) continue;  // two boundary edges: the arrangement's
        // test each pair once: in the first cell both boxes cover
        if (std::max(box[i].x0, box[j].x0) != cx || std::max(box[i].y0, box[j].y0) != cy) continue;
        const auto &s = segs[i], &t = segs[j];
        int shared = 0, si = -1, ti = -1;
        for (int x = 0; x < 2; ++x)
          for (int y = 0; y < 2; ++y)
            if (s[x] == t[y]) ++shared, si = x, ti = y;
        if (shared == 2) return "two segments join the same two points";
        if (shared == 0) {
          if (CGAL::do_intersect(EK::Segment_2(pt(s[0]), pt(s[1])), EK::Segment_2(pt(t[0]), pt(t[1]))))
            return j < first_new || i < first_new ? "a new segment meets the boundary away from a vertex"
                                                  : "two new segments cross";
          continue;
        }
        // one common end p: they meet elsewhere only when collinear and on the same side of p
        const EK::Point_2 p = pt(s[si]), q = pt(s[1 - si]), r = pt(t[1 - ti]);
        if (CGAL::orientation(p, q, r) == CGAL::COLLINEAR && !CGAL::collinear_are_ordered_along_line(q, p, r))
          return "two segments overlap";
      }
  }
  return nullptr;
}

// Bridges of a multigraph (iterative Tarjan); edges as node pairs.
std::vector<bool> bridges(size_t n_nodes, const std::vector<std::array<int32_t, 2>>& edges) {
  const Csr adj(n_nodes, edges);
  std::vector<bool> bridge(edges.size(), false);
  std::vector<int32_t> disc(n_nodes, -1), low(n_nodes, 0);
  struct Frame {
    int32_t v, via;  // node, the edge it was reached by
    size_t next;
  };
  std::vector<Frame> stack;
  int32_t t = 0;
  for (size_t root = 0; root < n_nodes; ++root) {
    if (disc[root] >= 0) continue;
    disc[root] = low[root] = t++;
    stack.push_back({static_cast<int32_t>(root), -1, adj.begin(static_cast<int32_t>(root))});
    while (!stack.empty()) {
      Frame& fr = stack.back();
      if (fr.next < adj.end(fr.v)) {
        auto [w, e] = adj.to[fr.next++];
        if (e == fr.via) continue;
        if (disc[w] < 0) {
          disc[w] = low[w] = t++;
          stack.push_back({w, e, adj.begin(w)});
        } else {
          low[fr.v] = std::min(low[fr.v], disc[w]);
        }
      } else {
        const Frame done = fr;
        stack.pop_back();
        if (!stack.empty()) {
          Frame& up = stack.back();
          low[up.v] = std::min(low[up.v], low[done.v]);
          if (low[done.v] > disc[up.v]) bridge[done.via] = true;
        }
      }
    }
  }
  return bridge;
}

}  // namespace

namespace {

// The open-addressing index of a face's nodes by their doubles.
class NodeIndex {
 public:
  explicit NodeIndex(FacePlan& plan) : plan_(plan) {}
  int32_t node_of(XY p, Arrangement::Vertex_handle v, int32_t ccb_of, bool& fresh) {
    if (2 * (plan_.nodes.size() + 1) > cap_ || slots_.empty()) {
      while (2 * (plan_.nodes.size() + 1) > cap_) cap_ <<= 1;
      slots_.assign(cap_, -1);
      for (size_t k = 0; k < plan_.nodes.size(); ++k) {
        size_t h = XYHash()({plan_.nodes[k].p.x, plan_.nodes[k].p.y}) & (cap_ - 1);
        while (slots_[h] >= 0) h = (h + 1) & (cap_ - 1);
        slots_[h] = static_cast<int32_t>(k);
      }
    }
    size_t h = XYHash()({p.x, p.y}) & (cap_ - 1);
    for (;; h = (h + 1) & (cap_ - 1)) {
      const int32_t k = slots_[h];
      if (k < 0) break;
      if (plan_.nodes[k].p.x == p.x && plan_.nodes[k].p.y == p.y) return fresh = false, k;
    }
    fresh = true;
    slots_[h] = static_cast<int32_t>(plan_.nodes.size());
    plan_.nodes.push_back({p, v, ccb_of});
    return slots_[h];
  }

 private:
  FacePlan& plan_;
  std::vector<int32_t> slots_;
  size_t cap_ = 16;
};

// Plans the in-place split of one face (the segments segs[i, j), all in
// face segs[i].fh), step by step; each step returns false with the reason
// in `why` when the face must go by the sweep.
class FacePlanner {
 public:
  FacePlanner(const Model& m, const std::vector<Model::NewSegment>& segs, size_t i, size_t j, FlatU64Set& pairs)
      : m_(m), segs_(segs), i_(i), j_(j), pairs_(pairs), index_(plan) {
    plan.f = segs[i].fh;
  }

  bool run(double& cost) {
    if (!walk_boundary()) return false;
    if (!add_new_segments()) return false;
    m_.poll();
    if (const char* w = not_noded(m_, check_, first_new_, plan.nodes)) return why = w, false;
    m_.poll();
    find_bridges();
    order_insertions();
    return joins_then_closes(cost);
  }

  FacePlan plan;
  std::string why;

 private:
  // The boundary cycles as nodes, and their edges as the first entries of
  // check_ (the noding check's segments).
  bool walk_boundary() {
    auto walk = [&](Arrangement::Ccb_halfedge_circulator first, int32_t ccb) {
      cycles_.emplace_back();
      auto c = first;
      do {
        const XY a = approx_xy(c->source()->point());
        bool fresh;
        cycles_.back().push_back(index_.node_of(a, c->source(), ccb, fresh));
      } while (++c != first);
      const auto& cy = cycles_.back();
      for (size_t k = 0; k < cy.size(); ++k) check_.push_back({cy[k], cy[(k + 1) % cy.size()]});
      return true;
    };
    const Arrangement::Face_handle f = plan.f;
    int32_t ccb = 0;
    if (f->has_outer_ccb() && !walk(f->outer_ccb(), ccb++)) return why = "a boundary vertex is no double", false;
    if (!f->has_outer_ccb()) ++ccb;
    for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h)
      if (!walk(*h, ccb++)) return why = "a boundary vertex is no double", false;
    first_new_ = check_.size();
    return true;
  }

  // The new segments, after the node pairs already joined: the boundary
  // edges (a new segment along one is that edge, as the sweep would make
  // it), then the new segments (one given twice counts once).
  bool add_new_segments() {
    auto pair_key = [](int32_t a, int32_t b) {
      return (uint64_t(uint32_t(std::min(a, b))) << 32) | uint32_t(std::max(a, b));
    };
    pairs_.reset(check_.size() + (j_ - i_));
    for (const auto& e : check_) pairs_.insert(pair_key(e[0], e[1]));
    for (size_t k = i_; k < j_; ++k) {
      if (((k - i_) & 4095) == 4095) m_.poll();
      const Model::NewSegment& s = segs_[k];
      int32_t end[2];
      for (int e = 0; e < 2; ++e) {
        const Arrangement::Vertex_handle v = e == 0 ? s.va : s.vb;
        const XY p = approx_xy(v != Arrangement::Vertex_handle() ? v->point() : (e == 0 ? s.a : s.b));
        bool fresh;
        end[e] = index_.node_of(p, Arrangement::Vertex_handle(), -1, fresh);
        if (fresh && v != Arrangement::Vertex_handle())
          return why = "a segment ends at a vertex off the face's boundary", false;
      }
      if (end[0] == end[1]) continue;
      if (!pairs_.insert(pair_key(end[0], end[1]))) continue;  // a boundary edge, or a segment twice
      check_.push_back({end[0], end[1]});
      kinds_.push_back(s.kind);
    }
    return true;
  }

  // Bridges split nothing: found among the new segments with each boundary
  // cycle reduced to a cycle through the nodes new segments touch.
  void find_bridges() {
    graph_.assign(check_.begin() + static_cast<std::ptrdiff_t>(first_new_), check_.end());
    n_new_ = graph_.size();
    std::vector<bool> touched(plan.nodes.size(), false);
    for (const auto& e : graph_) touched[e[0]] = touched[e[1]] = true;
    for (const auto& cy : cycles_) {
      std::vector<int32_t> on;
      for (int32_t v : cy)
        if (touched[v] && (on.empty() || on.back() != v)) on.push_back(v);
      if (on.size() >= 2 && on.front() == on.back()) on.pop_back();
      for (size_t k = 0; on.size() >= 2 && k < on.size(); ++k) graph_.push_back({on[k], on[(k + 1) % on.size()]});
    }
    bridge_ = bridges(plan.nodes.size(), graph_);
    m_.poll();
  }

  // Insertion order: first the components that touch no boundary (while
  // the face is still whole: they go in as holes of it), then outwards
  // from the outer boundary, then from the inner ones.
  void order_insertions() {
    graph_.resize(n_new_);  // the new segments only; bridges left out
    std::vector<bool> skip(bridge_.begin(), bridge_.begin() + static_cast<std::ptrdiff_t>(n_new_));
    for (size_t e = 0; e < n_new_; ++e) plan.stubs += bridge_[e] ? 1 : 0;
    const Csr adj(plan.nodes.size(), graph_, &skip);
    std::vector<bool> reached(plan.nodes.size(), false), used(n_new_, false);
    auto bfs = [&](std::vector<int32_t> queue) {
      for (size_t q = 0; q < queue.size(); ++q) {
        if ((q & 4095) == 4095) m_.poll();
        for (size_t k = adj.begin(queue[q]); k < adj.end(queue[q]); ++k) {
          const auto [w, e] = adj.to[k];
          if (used[e]) continue;
          used[e] = true;
          plan.edges.push_back({queue[q], w, kinds_[e]});
          if (!reached[w]) reached[w] = true, queue.push_back(w);
        }
      }
    };
    std::vector<int32_t> comp(plan.nodes.size(), -1);
    {
      // components of the kept segments; those without a boundary node
      std::vector<int32_t> stack;
      int32_t nc = 0;
      for (size_t v = 0; v < plan.nodes.size(); ++v) {
        if ((v & 4095) == 4095) m_.poll();
        if (comp[v] >= 0 || adj.empty(static_cast<int32_t>(v))) continue;
        bool touches = false;
        std::vector<int32_t> members;
        stack.assign(1, static_cast<int32_t>(v));
        comp[v] = nc;
        while (!stack.empty()) {
          int32_t x = stack.back();
          stack.pop_back();
          members.push_back(x);
          touches |= plan.nodes[x].ccb >= 0;
          for (size_t k = adj.begin(x); k < adj.end(x); ++k)
            if (comp[adj.to[k].first] < 0) comp[adj.to[k].first] = nc, stack.push_back(adj.to[k].first);
        }
        ++nc;
        if (touches) continue;
        // the first segment goes into the face interior, then outwards from its ends
        const int32_t a = members.front();
        const auto [b, e] = adj.to[adj.begin(a)];
        used[e] = true;
        plan.edges.push_back({a, b, kinds_[e]});
        reached[a] = reached[b] = true;
        bfs({a, b});
      }
    }
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<int32_t> start;
      for (const auto& cy : cycles_)
        for (int32_t v : cy)
          if ((pass == 0) == (plan.nodes[v].ccb == 0) && !reached[v] && !adj.empty(v))
            reached[v] = true, start.push_back(v);
      bfs(std::move(start));
    }
    for (size_t e = 0; e < n_new_; ++e)
      if (!bridge_[e] && !used[e]) throw std::logic_error("S2.5 in place: a segment was not ordered");
  }

  // First the segments that join two pieces (a new point, or another
  // boundary cycle: a hole becomes part of the outer boundary), then the
  // ones that close a cycle and split the face. The holes no segment
  // touches stay with the face until its last split and then go to their
  // parts in one pass (relocate_after_splits): CGAL's own insert_at_vertices
  // tests every hole against the new part at each split, which on a road
  // face with thousands of blocks as holes made splitting quadratic.
  bool joins_then_closes(double& cost) {
    // splits times edges of a face above which the sweep is used: a bound
    // on the boundary walks of the splits (Cambridge's largest road face:
    // 3.1e8, in place 0.29 s where the sweep takes 0.79 s; before the holes
    // moved once, 4.2 s; the generated towns' faces at most 3e6)
    constexpr double kMaxSplitCost = 1e10;
    std::vector<int32_t> uf(plan.nodes.size());
    std::iota(uf.begin(), uf.end(), 0);
    auto find = [&](int32_t x) {
      while (uf[x] != x) x = uf[x] = uf[uf[x]];
      return x;
    };
    for (const auto& cy : cycles_)
      for (int32_t v : cy) uf[find(v)] = find(cy.front());
    std::vector<FacePlan::Edge> joins, closes;
    for (const FacePlan::Edge& e : plan.edges) {
      const int32_t a = find(e.u), b = find(e.w);
      if (a != b)
        uf[a] = b, joins.push_back(e);
      else
        closes.push_back(e);
    }
    // Each split walks the boundary of one of its two parts (CGAL picks it
    // by direction, not by size): in the scattered order below the parts
    // shrink fast, but a face far beyond Cambridge's goes to the sweep.
    cost = double(closes.size()) * double(check_.size());
    if (cost > kMaxSplitCost)
      return why = std::to_string(closes.size()) + " splits of a face of " + std::to_string(check_.size()) + " edges",
             false;
    // The closing segments in an order that does not follow the boundary:
    // CGAL walks the whole boundary of the face a segment splits, so
    // chipping the parts off one after another along the boundary costs
    // the face's length per split, while in a scattered order the faces
    // being split shrink fast (as quicksort's partitions do). The order is
    // a hash of the segment's ends: the same input, the same order.
    std::vector<std::pair<uint64_t, size_t>> order(closes.size());
    for (size_t k = 0; k < closes.size(); ++k) {
      const XY &p = plan.nodes[closes[k].u].p, &q = plan.nodes[closes[k].w].p;
      uint64_t h = 0x9e3779b97f4a7c15ull;
      for (double d : {std::min(p.x, q.x), std::max(p.x, q.x), std::min(p.y, q.y), std::max(p.y, q.y)}) {
        uint64_t u;
        std::memcpy(&u, &d, sizeof u);
        h = FlatU64Set::mix(h ^ (u + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2)));
      }
      order[k] = {h, k};
    }
    std::sort(order.begin(), order.end());
    plan.edges = std::move(joins);
    for (const auto& o : order) plan.edges.push_back(closes[o.second]);
    return true;
  }

  const Model& m_;
  const std::vector<Model::NewSegment>& segs_;
  const size_t i_, j_;
  FlatU64Set& pairs_;
  NodeIndex index_;
  std::vector<std::array<int32_t, 2>> check_;  // boundary edges, then the new segments
  size_t first_new_ = 0;
  std::vector<std::vector<int32_t>> cycles_;  // the nodes of each boundary cycle, in order
  std::vector<EdgeKind> kinds_;               // of the new segments in check_
  std::vector<std::array<int32_t, 2>> graph_;
  size_t n_new_ = 0;
  std::vector<bool> bridge_;
};

// The holes (inner boundaries) and isolated vertices that the face `f`
// held before its split and that lie in another of its parts `parts` (f
// among them) are moved there. CGAL's insert_at_vertices does this at
// every split, testing every hole against the new part's boundary: on a
// road face with thousands of untouched blocks that was most of S2.5 in
// place. Here it is done once per face: each hole's lowest-leftmost vertex
// is tested against the parts whose bounding box holds it, by the parity
// of the boundary edges a ray to its left crosses (exact predicates on the
// doubles every vertex here is). No other edge meets that vertex, and the
// ray leaves the hole at once.
void relocate_after_splits(Model& m, Arrangement::Face_handle f, const std::vector<Arrangement::Face_handle>& parts) {
  using EK = CGAL::Exact_predicates_inexact_constructions_kernel;
  if (parts.size() < 2 || (f->number_of_inner_ccbs() == 0 && f->number_of_isolated_vertices() == 0)) return;
  struct Box {
    double x0, y0, x1, y1;
  };
  std::vector<Box> boxes(parts.size());
  for (size_t k = 0; k < parts.size(); ++k) {
    if ((k & 255) == 0) m.poll();
    Box b{HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    auto c = parts[k]->outer_ccb(), e = c;
    do {
      const XY p = approx_xy(c->target()->point());
      b.x0 = std::min(b.x0, p.x), b.y0 = std::min(b.y0, p.y), b.x1 = std::max(b.x1, p.x), b.y1 = std::max(b.y1, p.y);
    } while (++c != e);
    boxes[k] = b;
  }
  // the parity of the crossings of the ray from q to the left with the
  // boundary of part k (each halfedge once: an edge with the part on both
  // sides counts twice), but for the boundary `skip`
  auto inside = [&](size_t k, const XY& q, const void* skip) {
    const EK::Point_2 pq(q.x, q.y);
    bool in = false;
    auto count = [&](Arrangement::Ccb_halfedge_circulator c) {
      auto e = c;
      do {
        const XY a = approx_xy(c->source()->point()), b = approx_xy(c->target()->point());
        const XY &lo = a.y < b.y ? a : b, &hi = a.y < b.y ? b : a;
        if (lo.y <= q.y && q.y < hi.y &&
            CGAL::orientation(EK::Point_2(lo.x, lo.y), EK::Point_2(hi.x, hi.y), pq) == CGAL::RIGHT_TURN)
          in = !in;
      } while (++c != e);
    };
    const Arrangement::Face_handle p = parts[k];
    count(p->outer_ccb());
    for (auto h = p->inner_ccbs_begin(); h != p->inner_ccbs_end(); ++h)
      if (&**h != skip) count(*h);
    return in;
  };
  auto part_of = [&](const XY& q, const void* skip) -> size_t {
    for (size_t k = 0; k < parts.size(); ++k) {
      const Box& b = boxes[k];
      if (q.x < b.x0 || q.x > b.x1 || q.y < b.y0 || q.y > b.y1) continue;
      if (inside(k, q, skip)) return k;
    }
    throw std::logic_error("S2.5 in place: a hole of a split face lies in none of its parts");
  };
  std::vector<Arrangement::Ccb_halfedge_circulator> holes(f->inner_ccbs_begin(), f->inner_ccbs_end());
  std::vector<Arrangement::Vertex_handle> isolated;
  for (auto v = f->isolated_vertices_begin(); v != f->isolated_vertices_end(); ++v) isolated.push_back(v);
  CGAL::Arr_accessor<Arrangement> acc(m.arr);
  size_t k = 0;
  for (const auto& h : holes) {
    if ((++k & 63) == 0) m.poll();
    XY q = approx_xy(h->source()->point());
    auto c = h;
    do {
      const XY p = approx_xy(c->source()->point());
      if (p.x < q.x || (p.x == q.x && p.y < q.y)) q = p;
    } while (++c != h);
    const size_t in = part_of(q, &*h);
    if (parts[in] != f) acc.move_inner_ccb(f, parts[in], h);
  }
  for (const auto& v : isolated) {
    const size_t in = part_of(approx_xy(v->point()), nullptr);
    if (parts[in] != f) acc.move_isolated_vertex(f, parts[in], v);
  }
}

}  // namespace

// Inserts one planned face's segments at their vertices; a segment that
// closes a cycle splits the face, and the new part gets a copy of the
// FaceInfo of the face it is part of. The holes go to their parts once, at
// the end (relocate_after_splits).
void Model::insert_plan(FacePlan& plan, SplitOutcome& out, size_t& done) {
  std::vector<Point> points(plan.nodes.size());
  std::vector<bool> made(plan.nodes.size(), false);
  for (size_t k = 0; k < plan.nodes.size(); ++k) {
    if (plan.nodes[k].v != Arrangement::Vertex_handle()) {
      points[k] = plan.nodes[k].v->point();
      made[k] = true;
    } else {
      points[k] = Point(plan.nodes[k].p.x, plan.nodes[k].p.y);
    }
  }
  auto left_of = [&](int32_t a, int32_t b) {
    const XY &p = plan.nodes[a].p, &q = plan.nodes[b].p;
    return p.x < q.x || (p.x == q.x && p.y < q.y);
  };
  CGAL::Arr_accessor<Arrangement> acc(arr);
  std::vector<Arrangement::Face_handle> parts{plan.f};
  for (const FacePlan::Edge& e : plan.edges) {
    if ((++done & 1023) == 0) poll();
    const Segment seg(points[e.u], points[e.w]);
    Arrangement::Halfedge_handle h;
    if (!made[e.u] && !made[e.w]) {
      h = arr.insert_in_face_interior(seg, plan.f);  // directed left to right
      const bool u_left = left_of(e.u, e.w);
      plan.nodes[e.u].v = u_left ? h->source() : h->target();
      plan.nodes[e.w].v = u_left ? h->target() : h->source();
      made[e.u] = made[e.w] = true;
    } else if (made[e.u] != made[e.w]) {
      const int32_t from = made[e.u] ? e.u : e.w, to = made[e.u] ? e.w : e.u;
      h = left_of(from, to) ? arr.insert_from_left_vertex(seg, plan.nodes[from].v)
                            : arr.insert_from_right_vertex(seg, plan.nodes[from].v);
      plan.nodes[to].v = h->target();
      made[to] = true;
    } else {
      // arr.insert_at_vertices without its relocation of holes
      const Arrangement::Vertex_handle vu = plan.nodes[e.u].v, vw = plan.nodes[e.w].v;
      const Arrangement::Halfedge_handle pu = acc.locate_around_vertex(vu, seg), pw = acc.locate_around_vertex(vw, seg);
      bool new_face = false, swapped = false;
      h = acc.insert_at_vertices_ex(pu, seg, left_of(e.u, e.w) ? CGAL::ARR_LEFT_TO_RIGHT : CGAL::ARR_RIGHT_TO_LEFT,
                                    pw->next(), new_face, swapped);
      const Arrangement::Face_handle fa = h->face(), fb = h->twin()->face();
      if (new_face != (fa != fb)) throw std::logic_error("S2.5 in place: a split made no new face");
      if (fa != fb) {
        const bool a_new = fa->data().info < 0, b_new = fb->data().info < 0;
        if (a_new == b_new) throw std::logic_error("S2.5 in place: cannot tell the new face of a split");
        const Arrangement::Face_handle nf = a_new ? fa : fb, of = a_new ? fb : fa;
        const int32_t src = out.part_of[of->data().info];
        nf->data().info = static_cast<int32_t>(faces.size());
        faces.push_back(faces[src]);
        out.part_of.push_back(src);
        parts.push_back(nf);
      }
    }
    h->data().kind = h->twin()->data().kind = e.kind;
  }
  relocate_after_splits(*this, plan.f, parts);
  out.stubs += plan.stubs;
}

bool Model::split_faces_in_place(const std::vector<NewSegment>& segs, SplitOutcome& out) {
  out = SplitOutcome{};
  Stopwatch sw;
  // (The arrangement's points are doubles, model.h: the nodes of a face's
  // plan are keyed by them exactly.)
  // Every face is planned before anything changes: a refusal leaves the
  // arrangement untouched.
  std::vector<FacePlan> plans;
  std::unordered_set<const void*> seen_faces;
  FlatU64Set pairs;
  double max_cost = 0;
  for (size_t i = 0; i < segs.size();) {
    poll();
    const Arrangement::Face_handle f = segs[i].fh;
    auto refuse = [&](const std::string& why) {
      out.refused = "face " + std::to_string(segs[i].face) + ": " + why;
      return false;
    };
    if (f == Arrangement::Face_handle() || f->is_unbounded()) return refuse("no face given");
    if (!seen_faces.insert(&*f).second) return refuse("segments not grouped by face");
    size_t j = i;
    while (j < segs.size() && segs[j].fh == f) ++j;
    FacePlanner planner(*this, segs, i, j, pairs);
    double cost = 0;
    const bool ok = planner.run(cost);
    max_cost = std::max(max_cost, cost);
    if (!ok) return refuse(planner.why);
    plans.push_back(std::move(planner.plan));
    i = j;
  }

  // All faces passed: split them.
  const double t_plan = sw.seconds();
  out.part_of.resize(faces.size());
  std::iota(out.part_of.begin(), out.part_of.end(), 0);
  size_t done = 0;
  for (FacePlan& plan : plans) {
    poll();
    insert_plan(plan, out, done);
  }
  stat("S25_max_split_cost", max_cost);
  stat("seconds_S25_check", t_plan);
  stat("seconds_S25_insert", sw.seconds() - t_plan);
  return true;
}

}  // namespace ppc
