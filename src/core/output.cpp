#include "output.h"

#include <algorithm>
#include <tuple>

#include "merge.h"
#include "wkb.h"

namespace ppc {

void assign_face_ids(Model& m) {
  struct Key {
    bool no_parcel;
    const std::string* parcel;
    double minx, miny, area;
    int32_t info;
  };
  static const std::string none;
  std::vector<Key> keys;
  keys.reserve(m.faces.size());
  size_t seen = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if ((++seen & 1023) == 0) m.poll();
    int32_t fi = f->data().info;
    if (fi < 0) continue;
    const FaceInfo& info = m.faces[fi];
    double minx = 0, miny = 0;
    bool first = true;
    if (f->has_outer_ccb()) {
      auto c = f->outer_ccb(), e = c;
      do {
        double x = CGAL::to_double(c->source()->point().x()), y = CGAL::to_double(c->source()->point().y());
        if (first || x < minx || (x == minx && y < miny)) minx = x, miny = y, first = false;
      } while (++c != e);
    }
    const std::string* pid = info.parcel >= 0 ? &m.parcels[info.parcel].id : &none;
    keys.push_back({info.parcel < 0, pid, minx, miny, m.face_area(f), fi});
  }
  std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
    return std::tie(a.no_parcel, *a.parcel, a.minx, a.miny, a.area, a.info) <
           std::tie(b.no_parcel, *b.parcel, b.minx, b.miny, b.area, b.info);
  });
  for (size_t i = 0; i < keys.size(); ++i) m.faces[keys[i].info].id = static_cast<int32_t>(i + 1);
}

void freeze_source_ids(Model& m) {
  for (FaceInfo& f : m.faces) f.source_id = f.id;
}

std::vector<FaceRow> face_rows(const Model& m) {
  std::vector<FaceRow> rows(m.faces.size());
  WkbWriter w(m.srid);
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
    if (info.code >= 0) r.postcodes = m.codes[info.code];
    r.infrastructure = info.infrastructure;
    r.origin = info.origin;
    r.iteration = info.iteration;
    r.parent = info.parent >= 0 ? m.faces[info.parent].id : 0;
    r.source_id = info.source_id;
    r.area = m.face_area(f);
    r.q = face_quality(info);
    MultiPolygon mp = m.face_polygons(f);
    r.wkb = mp.size() == 1 ? w.polygon(mp[0]) : w.multipolygon(mp);
  }
  return rows;
}

}  // namespace ppc

namespace ppc {

std::vector<EdgeRow> edge_rows(const Model& m) {
  std::vector<EdgeRow> rows;
  rows.reserve(m.arr.number_of_edges());
  WkbWriter w(m.srid);
  auto id = [&](Arrangement::Face_const_handle f) { return f->data().info >= 0 ? m.faces[f->data().info].id : 0; };
  for (auto e = m.arr.edges_begin(); e != m.arr.edges_end(); ++e) {
    if ((rows.size() & 4095) == 0) m.poll();
    EdgeRow r;
    Arrangement::Halfedge_const_handle h = e;
    // Direction: from the lexicographically smaller end, so that the
    // result does not depend on CGAL's choice of halfedge.
    if (CGAL::compare_xy(h->source()->point(), h->target()->point()) == CGAL::LARGER) h = h->twin();
    r.left = id(h->face());
    r.right = id(h->twin()->face());
    r.skeleton = h->data().kind != EdgeKind::Boundary;
    r.wkb = w.linestring({m.to_global(h->source()->point()), m.to_global(h->target()->point())});
    rows.push_back(std::move(r));
  }
  std::sort(rows.begin(), rows.end(), [](const EdgeRow& a, const EdgeRow& b) {
    return std::tie(a.left, a.right, a.wkb) < std::tie(b.left, b.right, b.wkb);
  });
  return rows;
}

}  // namespace ppc
