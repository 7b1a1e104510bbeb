#include "output.h"

#include <algorithm>
#include <numeric>
#include <tuple>

#include "merge.h"
#include "stitch.h"
#include "wkb.h"

namespace ppc {

WkbRef WkbStore::add(const std::vector<uint8_t>& wkb) {
  const size_t n = wkb.size();
  if (n == 0) return {};
  uint8_t* at;
  if (n > kChunk) {
    // a chunk of its own, kept before the current one (which stays the last)
    std::unique_ptr<uint8_t[]> own(new uint8_t[n]);
    at = own.get();
    chunks_.insert(chunks_.end() - (cap_ > 0 ? 1 : 0), std::move(own));
  } else {
    if (cap_ - used_ < n) {
      chunks_.emplace_back(new uint8_t[kChunk]);
      used_ = 0;
      cap_ = kChunk;
    }
    at = chunks_.back().get() + used_;
    used_ += n;
  }
  std::memcpy(at, wkb.data(), n);
  return {at, n};
}

std::vector<int32_t> parcel_ranks(const Model& m) {
  // Ranks instead of the ids themselves: comparing strings through
  // pointers made the sort 20 % of everything between M1 and M4 at 1M
  // parcels (a cache miss per comparison). L2 leaves the parcels sorted by
  // id, so the rank is the index; otherwise (a caller that did not load)
  // the ranks are sorted out here.
  std::vector<int32_t> rank(m.parcels.size());
  std::iota(rank.begin(), rank.end(), 0);
  const auto by_id = [&](int32_t a, int32_t b) { return m.parcels[a].id < m.parcels[b].id; };
  if (!std::is_sorted(rank.begin(), rank.end(), by_id)) {
    std::vector<int32_t> order(rank);
    std::sort(order.begin(), order.end(), by_id);
    for (size_t i = 0; i < order.size(); ++i) rank[order[i]] = static_cast<int32_t>(i);
  }
  return rank;
}

FaceKey face_key(const Model& m, Arrangement::Face_const_handle f, const std::vector<int32_t>& rank) {
  const FaceInfo& info = m.faces[f->data().info];
  FaceKey k;
  k.no_parcel = info.parcel < 0;
  k.parcel = info.parcel >= 0 ? rank[info.parcel] : 0;
  bool first = true;
  if (f->has_outer_ccb()) {
    auto c = f->outer_ccb(), e = c;
    do {
      const XY a = approx_xy(c->source()->point()), b = approx_xy(c->target()->point());
      if (first || std::tie(a.x, a.y, b.x, b.y) < std::tie(k.minx, k.miny, k.nx, k.ny))
        k.minx = a.x, k.miny = a.y, k.nx = b.x, k.ny = b.y, first = false;
    } while (++c != e);
  }
  k.area = m.face_area(f);
  k.info = f->data().info;
  return k;
}

void assign_face_ids(Model& m) {
  const std::vector<int32_t> rank = parcel_ranks(m);
  std::vector<FaceKey> keys;
  keys.reserve(m.faces.size());
  size_t seen = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if ((++seen & 1023) == 0) m.poll();
    if (f->data().info < 0) continue;
    keys.push_back(face_key(m, f, rank));
    m.faces[keys.back().info].area = keys.back().area;
  }
  std::sort(keys.begin(), keys.end());
  m.poll();
  for (size_t i = 0; i < keys.size(); ++i) m.faces[keys[i].info].id = static_cast<int32_t>(i + 1);
}

void freeze_source_ids(Model& m) {
  for (FaceInfo& f : m.faces) f.source_id = f.id;
}

FaceRows face_rows(const Model& m) {
  FaceRows set;
  std::vector<FaceRow>& rows = set.rows;
  rows.resize(m.faces.size());
  WkbWriter w(m.srid);
  std::vector<uint8_t> buf;
  size_t seen = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if ((++seen & 1023) == 0) m.poll();
    int32_t fi = f->data().info;
    if (fi < 0) continue;
    const FaceInfo& info = m.faces[fi];
    FaceRow& r = rows[info.id - 1];
    r.id = info.id;
    if (info.parcel >= 0) {
      const Parcel& p = m.parcels[info.parcel];
      r.parcel_id = p.id;
      r.culture = p.culture;
    }
    r.code = info.code;
    r.infrastructure = info.infrastructure;
    r.origin = info.origin;
    r.iteration = info.iteration;
    r.parent = info.parent >= 0 ? m.faces[info.parent].id : 0;
    r.source_id = info.source_id;
    r.area = info.area;  // assign_face_ids computed it
    r.q = face_quality(info);
    MultiPolygon mp = m.face_polygons(f);
    buf.clear();
    if (mp.size() == 1)
      w.polygon(mp[0], buf);
    else
      w.multipolygon(mp, buf);
    r.wkb = set.store.add(buf);
  }
  return set;
}

}  // namespace ppc

namespace ppc {

namespace {

// The CGAL arrangement as edge_chains' topology.
struct ArrangementChains {
  using H = Arrangement::Halfedge_const_handle;
  const Model& m;
  template <class F>
  void each_edge(F&& f) const {
    for (auto e = m.arr.edges_begin(); e != m.arr.edges_end(); ++e) f(H(e));
  }
  int32_t id(Arrangement::Face_const_handle f) const {
    return f->data().info >= 0 ? m.faces[static_cast<size_t>(f->data().info)].id : 0;
  }
  int32_t left(H h) const { return id(h->face()); }
  int32_t right(H h) const { return id(h->twin()->face()); }
  EdgeKind kind(H h, bool across) const { return across ? h->twin()->data().kind : h->data().kind; }
  H next(H h) const { return h->next(); }
  H prev(H h) const { return h->prev(); }
  XY source(H h) const { return approx_xy(h->source()->point()); }
  XY target(H h) const { return approx_xy(h->target()->point()); }
  bool passes(H h) const { return h->target()->degree() == 2 && h->next()->data().kind == h->data().kind; }
  void mark(H h) const { h->data().mark = h->twin()->data().mark = 1; }
  bool marked(H h) const { return h->data().mark != 0; }
};

bool xy_less(const XY& a, const XY& b) { return std::tie(a.x, a.y) < std::tie(b.x, b.y); }
bool xy_equal(const XY& a, const XY& b) { return a.x == b.x && a.y == b.y; }

// The stitched halfedges (stitch.h) as edge_chains' topology: a halfedge
// without twin has the outside (0) across; a vertex's degree counts the
// edges around it (a halfedge leaving it, or the only halfedge of an edge
// entering it).
class TableChains {
 public:
  using H = uint32_t;
  TableChains(const Model& m, const HalfedgeTable& t) : m_(m), t_(t), prev_(t.src.size()), mark_(t.src.size(), 0) {
    const size_t n = t.src.size();
    for (uint32_t h = 0; h < n; ++h) prev_[t.nxt[h]] = h;
    std::vector<XY> v(t.src);
    std::sort(v.begin(), v.end(), xy_less);
    v.erase(std::unique(v.begin(), v.end(), xy_equal), v.end());
    m.poll();
    vertex_.resize(n);
    for (uint32_t h = 0; h < n; ++h)
      vertex_[h] = static_cast<uint32_t>(std::lower_bound(v.begin(), v.end(), t.src[h], xy_less) - v.begin());
    degree_.assign(v.size(), 0);
    for (uint32_t h = 0; h < n; ++h) {
      ++degree_[vertex_[h]];
      if (t.tw[h] == HalfedgeTable::kNone) ++degree_[vertex_[t.nxt[h]]];
    }
    m.poll();
  }
  template <class F>
  void each_edge(F&& f) const {
    t_.each_edge(f);
  }
  int32_t left(H h) const { return m_.faces[static_cast<size_t>(t_.face_of[h])].id; }
  int32_t right(H h) const {
    return t_.tw[h] == HalfedgeTable::kNone ? 0 : m_.faces[static_cast<size_t>(t_.face_of[t_.tw[h]])].id;
  }
  EdgeKind kind(H h, bool) const { return static_cast<EdgeKind>(t_.kind[h]); }  // (twins agree: Stitch::match)
  H next(H h) const { return t_.nxt[h]; }
  H prev(H h) const { return prev_[h]; }
  XY source(H h) const { return t_.src[h]; }
  XY target(H h) const { return t_.src[t_.nxt[h]]; }
  bool passes(H h) const { return degree_[vertex_[t_.nxt[h]]] == 2 && t_.kind[t_.nxt[h]] == t_.kind[h]; }
  void mark(H h) const {
    mark_[h] = 1;
    if (t_.tw[h] != HalfedgeTable::kNone) mark_[t_.tw[h]] = 1;
  }
  bool marked(H h) const { return mark_[h] != 0; }

 private:
  const Model& m_;
  const HalfedgeTable& t_;
  std::vector<uint32_t> prev_, vertex_, degree_;
  mutable std::vector<uint8_t> mark_;
};

}  // namespace

template <class Topo>
EdgeRows edge_chains(const Model& m, const Topo& t) {
  // One row per chain: a maximal path of edges of one kind through
  // vertices of degree 2 (the faces on its two sides are then the same all
  // along), as PostGIS topology stores node-to-node edges. A ring of
  // degree-2 vertices (an island) is one closed chain.
  using H = typename Topo::H;
  EdgeRows set;
  std::vector<EdgeRow>& rows = set.rows;
  WkbWriter w(m.srid);
  std::vector<uint8_t> buf;
  std::vector<H> chain;
  size_t seen = 0;
  t.each_edge([&](H e) {
    if ((++seen & 4095) == 0) m.poll();
    if (t.marked(e)) return;
    // back to the start of the chain (or once around a ring)
    H first = e;
    bool ring = false;
    while (t.passes(t.prev(first))) {
      first = t.prev(first);
      if (first == e) {
        ring = true;
        break;
      }
    }
    chain.clear();
    H h = first;
    for (;;) {
      chain.push_back(h);
      t.mark(h);
      if (!t.passes(h) || t.next(h) == first) break;
      h = t.next(h);
    }
    if (ring) {
      // start at the lexicographically smallest vertex
      auto smallest = std::min_element(chain.begin(), chain.end(),
                                       [&](H a, H b) { return xy_less(t.source(a), t.source(b)); });
      std::rotate(chain.begin(), smallest, chain.end());
    }
    // Direction: from the smaller end (a closed chain: towards the smaller
    // neighbour of its start), so that the row does not depend on which
    // halfedge of an edge the walk met first. A chain is closed when it is a
    // ring of degree-2 vertices or when it leaves a node and comes back to
    // it (a face that touches the rest at one vertex): both ends are then
    // the same point.
    const bool closed = ring || xy_equal(t.source(chain.front()), t.target(chain.back()));
    const XY a = t.source(chain.front());
    const XY b = closed ? t.target(chain.front()) : t.target(chain.back());
    const XY c = closed ? t.source(chain.back()) : a;
    const bool flip = closed ? xy_less(c, b) : xy_less(b, a);
    LineString line;
    line.reserve(chain.size() + 1);
    if (!flip) {
      for (H g : chain) line.push_back(m.to_global(t.source(g).x, t.source(g).y));
      line.push_back(m.to_global(t.target(chain.back()).x, t.target(chain.back()).y));
    } else if (closed) {
      // the same ring from the same start, the other way round
      line.push_back(m.to_global(a.x, a.y));
      for (auto g = chain.rbegin(); g != chain.rend(); ++g) line.push_back(m.to_global(t.source(*g).x, t.source(*g).y));
    } else {
      line.push_back(m.to_global(t.target(chain.back()).x, t.target(chain.back()).y));
      for (auto g = chain.rbegin(); g != chain.rend(); ++g) line.push_back(m.to_global(t.source(*g).x, t.source(*g).y));
    }
    EdgeRow r;
    r.left = flip ? t.right(chain.front()) : t.left(chain.front());
    r.right = flip ? t.left(chain.front()) : t.right(chain.front());
    const EdgeKind k = t.kind(chain.front(), flip);
    r.kind = k == EdgeKind::Branch ? EdgeKind::Skeleton : k;
    buf.clear();
    w.linestring(line, buf);
    r.wkb = set.store.add(buf);
    rows.push_back(r);
  });
  m.poll();
  std::sort(rows.begin(), rows.end(), [](const EdgeRow& x, const EdgeRow& y) {
    return std::tie(x.left, x.right, x.wkb) < std::tie(y.left, y.right, y.wkb);
  });
  m.poll();
  return set;
}

EdgeRows edge_rows(const Model& m) {
  // HalfedgeData::mark: the edge was walked
  for (auto h = m.arr.halfedges_begin(); h != m.arr.halfedges_end(); ++h) h->data().mark = 0;
  return edge_chains(m, ArrangementChains{m});
}

EdgeRows edge_rows(const Model& m, const HalfedgeTable& t) { return edge_chains(m, TableChains(m, t)); }

}  // namespace ppc
