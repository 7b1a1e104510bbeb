#include "output.h"

#include <algorithm>
#include <numeric>
#include <tuple>

#include "merge.h"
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

EdgeRows edge_rows(const Model& m) {
  // One row per chain: a maximal path of arrangement edges of one kind
  // through vertices of degree 2 (the faces on its two sides are then the
  // same all along), as PostGIS topology stores node-to-node edges. A ring
  // of degree-2 vertices (an island) is one closed chain.
  using H = Arrangement::Halfedge_const_handle;
  EdgeRows set;
  std::vector<EdgeRow>& rows = set.rows;
  WkbWriter w(m.srid);
  std::vector<uint8_t> buf;
  auto id = [&](Arrangement::Face_const_handle f) { return f->data().info >= 0 ? m.faces[f->data().info].id : 0; };
  auto passes = [](H h) { return h->target()->degree() == 2 && h->next()->data().kind == h->data().kind; };
  // HalfedgeData::mark: the edge was walked
  for (auto h = m.arr.halfedges_begin(); h != m.arr.halfedges_end(); ++h) h->data().mark = 0;
  std::vector<H> chain;
  size_t seen = 0;
  for (auto e = m.arr.edges_begin(); e != m.arr.edges_end(); ++e) {
    if ((++seen & 4095) == 0) m.poll();
    if (e->data().mark) continue;
    // back to the start of the chain (or once around a ring)
    H first = e;
    bool ring = false;
    while (passes(first->prev())) {
      first = first->prev();
      if (first == H(e)) {
        ring = true;
        break;
      }
    }
    chain.clear();
    H h = first;
    for (;;) {
      chain.push_back(h);
      h->data().mark = 1;
      h->twin()->data().mark = 1;
      if (!passes(h) || h->next() == first) break;
      h = h->next();
    }
    if (ring) {
      // start at the lexicographically smallest vertex
      auto smallest = std::min_element(chain.begin(), chain.end(), [](H a, H b) {
        return CGAL::compare_xy(a->source()->point(), b->source()->point()) == CGAL::SMALLER;
      });
      std::rotate(chain.begin(), smallest, chain.end());
    }
    // Direction: from the smaller end (a closed chain: towards the smaller
    // neighbour of its start), so that the row does not depend on CGAL's
    // choice of halfedge. A chain is closed when it is a ring of degree-2
    // vertices or when it leaves a node and comes back to it (a face that
    // touches the rest at one vertex): both ends are then the same point.
    const bool closed = ring || chain.front()->source() == chain.back()->target();
    const Point& a = chain.front()->source()->point();
    const Point& b = closed ? chain.front()->target()->point() : chain.back()->target()->point();
    const Point& c = closed ? chain.back()->source()->point() : a;
    bool flip = closed ? CGAL::compare_xy(b, c) == CGAL::LARGER : CGAL::compare_xy(a, b) == CGAL::LARGER;
    LineString line;
    line.reserve(chain.size() + 1);
    if (!flip) {
      for (H g : chain) line.push_back(m.to_global(g->source()->point()));
      line.push_back(m.to_global(chain.back()->target()->point()));
    } else if (closed) {
      // the same ring from the same start, the other way round
      line.push_back(m.to_global(chain.front()->source()->point()));
      for (auto g = chain.rbegin(); g != chain.rend(); ++g) line.push_back(m.to_global((*g)->source()->point()));
    } else {
      line.push_back(m.to_global(chain.back()->target()->point()));
      for (auto g = chain.rbegin(); g != chain.rend(); ++g) line.push_back(m.to_global((*g)->source()->point()));
    }
    EdgeRow r;
    H along = flip ? chain.front()->twin() : chain.front();
    r.left = id(along->face());
    r.right = id(along->twin()->face());
    r.kind = along->data().kind == EdgeKind::Branch ? EdgeKind::Skeleton : along->data().kind;
    buf.clear();
    w.linestring(line, buf);
    r.wkb = set.store.add(buf);
    rows.push_back(r);
  }
  m.poll();
  std::sort(rows.begin(), rows.end(), [](const EdgeRow& a, const EdgeRow& b) {
    return std::tie(a.left, a.right, a.wkb) < std::tie(b.left, b.right, b.wkb);
  });
  m.poll();
  return set;
}

}  // namespace ppc
