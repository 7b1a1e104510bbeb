#include "buildings.h"

#include <CGAL/box_intersection_d.h>

#include <algorithm>
#include <cstdio>
#include <map>

#include "load.h"
#include "output.h"
#include "union_find.h"
#include "wkb.h"

namespace ppc {

void add_footprint(Model& m, const std::string& id, const uint8_t* wkb, size_t len, const std::string& rowref) {
  WkbGeometry g = read_wkb_row(wkb, len, [&] { return "building " + id + " (" + rowref + ")"; });
  if (g.type != static_cast<uint32_t>(WkbType::Polygon) && g.type != static_cast<uint32_t>(WkbType::MultiPolygon) &&
      !(g.type == static_cast<uint32_t>(WkbType::GeometryCollection) && g.lines.empty() && g.points.empty()))
    throw InputError("building " + id + " (" + rowref + ") is a " + wkb_type_name(g.type) +
                         ", not a POLYGON or MULTIPOLYGON",
                     "Pass footprints only, e.g. a view with WHERE ST_Dimension(geom) = 2.");
  if (m.srid_set && g.srid != m.srid)
    throw InputError("building " + id + " (" + rowref + ") has SRID " + std::to_string(g.srid) + ", the edges have " +
                         std::to_string(m.srid),
                     "Give the footprints the SRID of the edges: ST_Transform(geom, " + std::to_string(m.srid) + ").");
  Model::Footprint fp;
  fp.id = id;
  fp.rowref = rowref;
  for (const Polygon& p : g.polygons) {
    auto ring = [&](const Ring& in) {
      std::vector<std::pair<int64_t, int64_t>> r;
      r.reserve(in.size() + 1);
      for (const XY& q : in) {
        std::pair<int64_t, int64_t> c{snap_to_grid(q.x, m.snap), snap_to_grid(q.y, m.snap)};
        if (r.empty() || r.back() != c) r.push_back(c);
      }
      if (r.size() > 1 && r.front() == r.back()) r.pop_back();
      if (r.size() < 3) return;  // collapsed on the grid
      r.push_back(r.front());
      if (ring_twice_area(r) == 0) return;
      fp.rings.push_back(std::move(r));
    };
    ring(p.shell);
    for (const Ring& h : p.holes) ring(h);
  }
  if (!fp.rings.empty()) m.footprints.push_back(std::move(fp));
}

namespace {

enum class Side { Outside, Boundary, Inside };

// Where p lies against the cycles (parity of crossings of a ray to +x;
// exact: comparisons and orientations of the points as given).
Side classify(const Point& p, const std::vector<std::vector<Point>>& cycles) {
  bool in = false;
  for (const auto& c : cycles)
    for (size_t i = 0; i + 1 < c.size(); ++i) {
      const Point& a = c[i];
      const Point& b = c[i + 1];
      const CGAL::Orientation o = CGAL::orientation(a, b, p);
      if (o == CGAL::COLLINEAR && std::min(a.x(), b.x()) <= p.x() && p.x() <= std::max(a.x(), b.x()) &&
          std::min(a.y(), b.y()) <= p.y() && p.y() <= std::max(a.y(), b.y()))
        return Side::Boundary;
      if (a.y() <= p.y() && p.y() < b.y() && o == CGAL::LEFT_TURN) in = !in;
      if (b.y() <= p.y() && p.y() < a.y() && o == CGAL::RIGHT_TURN) in = !in;
    }
  return in ? Side::Inside : Side::Outside;
}

struct Box {
  double x0, y0, x1, y1;
  bool meets(const Box& o) const { return x0 <= o.x1 && o.x0 <= x1 && y0 <= o.y1 && o.y0 <= y1; }
};

Box box_of(const std::vector<std::vector<Point>>& cycles) {
  Box b{cycles[0][0].x(), cycles[0][0].y(), cycles[0][0].x(), cycles[0][0].y()};
  for (const auto& c : cycles)
    for (const Point& p : c)
      b.x0 = std::min(b.x0, p.x()), b.y0 = std::min(b.y0, p.y()), b.x1 = std::max(b.x1, p.x()),
      b.y1 = std::max(b.y1, p.y());
  return b;
}

Box segment_box(const Point& a, const Point& b) {
  return {std::min(a.x(), b.x()), std::min(a.y(), b.y()), std::max(a.x(), b.x()), std::max(a.y(), b.y())};
}

}  // namespace

bool overlaps(const std::vector<std::vector<Point>>& a, const std::vector<std::vector<Point>>& b) {
  if (a.empty() || b.empty()) return false;
  const Box ba = box_of(a), bb = box_of(b);
  if (!ba.meets(bb)) return false;
  bool touch = false;
  // a vertex of one strictly inside the other
  auto vertices_in = [&](const std::vector<std::vector<Point>>& x, const std::vector<std::vector<Point>>& y,
                         const Box& ybox) {
    for (const auto& c : x)
      for (const Point& p : c) {
        if (p.x() < ybox.x0 || p.x() > ybox.x1 || p.y() < ybox.y0 || p.y() > ybox.y1) continue;
        const Side s = classify(p, y);
        if (s == Side::Inside) return true;
        if (s == Side::Boundary) touch = true;
      }
    return false;
  };
  if (vertices_in(b, a, ba) || vertices_in(a, b, bb)) return true;
  // a proper crossing of two edges
  for (const auto& c : a)
    for (size_t i = 0; i + 1 < c.size(); ++i) {
      const Box e = segment_box(c[i], c[i + 1]);
      if (!e.meets(bb)) continue;
      for (const auto& d : b)
        for (size_t j = 0; j + 1 < d.size(); ++j) {
          if (!e.meets(segment_box(d[j], d[j + 1]))) continue;
          const int o1 = CGAL::orientation(c[i], c[i + 1], d[j]), o2 = CGAL::orientation(c[i], c[i + 1], d[j + 1]);
          const int o3 = CGAL::orientation(d[j], d[j + 1], c[i]), o4 = CGAL::orientation(d[j], d[j + 1], c[i + 1]);
          if (o1 * o2 < 0 && o3 * o4 < 0) return true;
        }
    }
  // No crossing and no vertex inside: apart, unless they touch (a vertex
  // of one on the other's boundary; overlapping edges are such too). Then
  // points along the edges decide.
  if (!touch) return false;
  auto along_in = [&](const std::vector<std::vector<Point>>& x, const std::vector<std::vector<Point>>& y,
                      const Box& ybox) {
    for (const auto& c : x)
      for (size_t i = 0; i + 1 < c.size(); ++i) {
        if (!segment_box(c[i], c[i + 1]).meets(ybox)) continue;
        for (double t : {0.25, 0.5, 0.75}) {
          const Point p(c[i].x() + t * (c[i + 1].x() - c[i].x()), c[i].y() + t * (c[i + 1].y() - c[i].y()));
          if (classify(p, y) == Side::Inside) return true;
        }
      }
    return false;
  };
  return along_in(b, a, ba) || along_in(a, b, bb);
}

BuildingStats glue_buildings(Model& m) {
  Stopwatch sw;
  BuildingStats st;
  const size_t n = m.faces.size();
  m.unit.assign(n, -1);
  m.unit_code.assign(n, -1);
  st.footprints = m.footprints.size();
  // the faces' handles and boxes (local grid units)
  std::vector<Arrangement::Face_const_handle> handle(n);
  std::vector<Box> face_box(n);
  std::vector<char> has(n, 0);
  size_t seen = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    const int32_t i = f->data().info;
    if (i < 0) continue;
    if ((++seen & 1023) == 0) m.poll();
    handle[i] = f;
    auto look = [&](Arrangement::Ccb_halfedge_const_circulator first) {
      auto e = first;
      do {
        const Point& p = e->source()->point();
        if (!has[i]) face_box[i] = {p.x(), p.y(), p.x(), p.y()}, has[i] = 1;
        Box& b = face_box[i];
        b.x0 = std::min(b.x0, p.x()), b.y0 = std::min(b.y0, p.y()), b.x1 = std::max(b.x1, p.x()),
        b.y1 = std::max(b.y1, p.y());
      } while (++e != first);
    };
    if (f->has_outer_ccb()) look(f->outer_ccb());
    for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) look(*h);
  }
  // the footprints in local grid units
  std::vector<std::vector<std::vector<Point>>> fps(m.footprints.size());
  for (size_t k = 0; k < m.footprints.size(); ++k)
    for (const auto& r : m.footprints[k].rings) {
      std::vector<Point> c;
      c.reserve(r.size());
      for (const auto& [x, y] : r) c.emplace_back(double(x - m.ox), double(y - m.oy));
      fps[k].push_back(std::move(c));
    }
  // pairs whose boxes meet
  using CBox = CGAL::Box_intersection_d::Box_with_info_d<double, 2, int32_t>;
  std::vector<CBox> fboxes, pboxes;
  for (size_t i = 0; i < n; ++i) {
    if (!has[i]) continue;
    double lo[2] = {face_box[i].x0, face_box[i].y0}, hi[2] = {face_box[i].x1, face_box[i].y1};
    fboxes.emplace_back(lo, hi, static_cast<int32_t>(i));
  }
  for (size_t k = 0; k < fps.size(); ++k) {
    const Box b = box_of(fps[k]);
    double lo[2] = {b.x0, b.y0}, hi[2] = {b.x1, b.y1};
    pboxes.emplace_back(lo, hi, static_cast<int32_t>(k));
  }
  std::vector<std::pair<int32_t, int32_t>> pairs;  // (face, footprint)
  m.poll();
  CGAL::box_intersection_d(fboxes.begin(), fboxes.end(), pboxes.begin(), pboxes.end(),
                           [&](const CBox& f, const CBox& p) { pairs.emplace_back(f.info(), p.info()); });
  std::sort(pairs.begin(), pairs.end());
  st.pairs = pairs.size();
  // the exact test, one face's boundary at a time
  std::vector<std::vector<int32_t>> faces_of(fps.size());
  std::vector<std::vector<Point>> cycles;
  for (size_t i = 0; i < pairs.size();) {
    const int32_t f = pairs[i].first;
    cycles.clear();
    auto take = [&](Arrangement::Ccb_halfedge_const_circulator first) {
      std::vector<Point> c;
      auto e = first;
      do c.push_back(e->source()->point());
      while (++e != first);
      c.push_back(c.front());
      cycles.push_back(std::move(c));
    };
    const auto fh = handle[f];
    if (fh->has_outer_ccb()) take(fh->outer_ccb());
    for (auto h = fh->inner_ccbs_begin(); h != fh->inner_ccbs_end(); ++h) take(*h);
    for (; i < pairs.size() && pairs[i].first == f; ++i) {
      if ((i & 255) == 0) m.poll();
      if (overlaps(cycles, fps[pairs[i].second])) faces_of[pairs[i].second].push_back(f);
    }
  }
  // groups: the faces of a footprint together (union-find, the smallest
  // face index at the root: independent of the order of the footprints)
  UnionFind uf(n);
  auto find = [&](int32_t x) { return uf.find(x); };
  for (const auto& fs : faces_of) {
    if (fs.size() < 2) continue;
    ++st.reaching;
    for (size_t j = 1; j < fs.size(); ++j) uf.join(fs[0], fs[j]);
  }
  std::vector<int32_t> size(n, 0);
  for (size_t i = 0; i < n; ++i) ++size[find(static_cast<int32_t>(i))];
  std::map<int32_t, std::vector<int32_t>> members;  // root -> faces, in index order (the root first)
  for (size_t i = 0; i < n; ++i) {
    const int32_t r = find(static_cast<int32_t>(i));
    if (size[r] >= 2) members[r].push_back(static_cast<int32_t>(i));
  }
  // the footprints of each group, for the messages
  std::map<int32_t, std::vector<int32_t>> group_fps;
  for (size_t k = 0; k < faces_of.size(); ++k)
    if (faces_of[k].size() >= 2) group_fps[find(faces_of[k][0])].push_back(static_cast<int32_t>(k));
  WkbWriter w(m.srid);
  for (const auto& [r, fs] : members) {
    m.poll();
    ++st.groups;
    st.glued += fs.size();
    std::vector<int32_t> codes;
    for (int32_t f : fs)
      if (m.faces[f].code >= 0) codes.push_back(m.faces[f].code);
    std::sort(codes.begin(), codes.end());
    codes.erase(std::unique(codes.begin(), codes.end()), codes.end());
    if (codes.size() >= 2) {
      ++st.conflicts;
      // the footprint first in id order, and the postcode sets by name
      std::vector<int32_t> ks = group_fps[r];
      std::sort(ks.begin(), ks.end(), [&](int32_t x, int32_t y) {
        return std::tie(m.footprints[x].id, m.footprints[x].rowref) < std::tie(m.footprints[y].id, m.footprints[y].rowref);
      });
      std::vector<std::string> names;
      for (int32_t c : codes) {
        std::string s;
        for (const std::string& pc : m.codes[c]) s += (s.empty() ? "" : ",") + pc;
        names.push_back("{" + s + "}");
      }
      std::sort(names.begin(), names.end());
      std::string list, ids;
      for (const std::string& s : names) list += (list.empty() ? "" : ", ") + s;
      for (size_t j = 0; j < ks.size() && j < 5; ++j) ids += (ids.empty() ? "" : ", ") + m.footprints[ks[j]].id;
      if (ks.size() > 5) ids += " and " + std::to_string(ks.size() - 5) + " more";
      const Model::Footprint& fp = m.footprints[ks[0]];
      Polygon poly;
      for (const auto& [x, y] : fp.rings[0]) poly.shell.push_back({double(x) * m.snap, double(y) * m.snap});
      m.add_anomaly("building_cut_unavoidable", std::string(), r, w.polygon(poly),
                    (ks.size() == 1 ? "building " + ids + " reaches" : "buildings " + ids + " reach") + " into addressed faces of " +
                        std::to_string(codes.size()) + " postcode sets (" + list +
                        "): a region boundary must cut " + (ks.size() == 1 ? "it" : "them") +
                        "; the faces without postcode among them are assigned on their own");
      continue;
    }
    int32_t rep = -1;
    for (int32_t f : fs)
      if (m.faces[f].code < 0) {
        rep = f;
        break;
      }
    if (rep < 0) continue;  // every face has the one postcode set already
    for (int32_t f : fs)
      if (m.faces[f].code < 0) m.unit[f] = rep;
    if (codes.size() == 1) {
      m.unit_code[rep] = codes[0];
      ++st.fixed;
    } else {
      ++st.grown;
    }
  }
  const double t = sw.seconds();
  m.stat("buildings", double(st.footprints));
  m.stat("buildings_reaching_faces", double(st.reaching));
  m.stat("building_groups", double(st.groups));
  m.stat("faces_glued_by_buildings", double(st.glued));
  m.stat("buildings_cut_unavoidable", double(st.conflicts));
  m.stat("seconds_buildings", t);
  m.note("buildings: " + count_of(st.footprints, "footprint", "footprints") + ", " + std::to_string(st.reaching) +
         " reaching into two faces or more: " + count_of(st.groups, "group", "groups") + " of " +
         count_of(st.glued, "face", "faces") + " held together (" + std::to_string(st.fixed) + " by an address, " +
         std::to_string(st.grown) + " grown as one, " + std::to_string(st.conflicts) +
         " with addresses of different postcodes: reported as building_cut_unavoidable)" + m.secs(t));
  return st;
}

}  // namespace ppc
