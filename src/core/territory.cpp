// ppc core, M1 with a territory (issue 16): the map must tile a given area
// (a municipality, a country), not only the union of the parcel faces.
// The extent's rings are inserted with the cadastral edges; afterwards the
// faces inside it are found by walking its rings through the arrangement
// and flooding from their inner side, and everything outside is removed.
// Land inside the extent that no parcel covers (gaps, slivers, water and
// land outside the cadastre) is then an ordinary face without parcel.
#include "load.h"

#include <algorithm>
#include <map>
#include <set>
#include <unordered_map>

namespace ppc {

namespace {

using GridPoint = std::pair<int64_t, int64_t>;

}  // namespace

void Loader::add_extent(const uint8_t* wkb, size_t len, const std::string& rowref) {
  WkbGeometry g = read_wkb_row(wkb, len, [&] { return "the extent (" + rowref + ")"; });
  const std::string hint =
      "Give the territory as one valid POLYGON or MULTIPOLYGON in the SRID of the edges, e.g. "
      "(SELECT ST_Union(geom) FROM municipalities).";
  if (g.type != static_cast<uint32_t>(WkbType::Polygon) && g.type != static_cast<uint32_t>(WkbType::MultiPolygon))
    throw InputError(std::string("the extent is a ") + wkb_type_name(g.type) + ", not a POLYGON or MULTIPOLYGON", hint);
  if (g.srid == 0 || (m_.srid_set && g.srid != m_.srid))
    throw InputError("the extent has SRID " + std::to_string(g.srid) + ", the edges have " + std::to_string(m_.srid),
                     "Give the extent in the SRID of the edges: ST_Transform(extent, " + std::to_string(m_.srid) + ").");
  if (!m_.srid_set) check_srid(g.srid, "the extent", rowref);
  if (g.polygons.empty()) throw InputError("the extent is empty", hint);
  auto ring = [&](const Ring& in, bool shell) {
    std::vector<GridPoint> r;
    r.reserve(in.size() + 1);
    for (const XY& p : in) {
      GridPoint q{grid(p.x), grid(p.y)};
      if (r.empty() || r.back() != q) r.push_back(q);
    }
    if (r.size() > 1 && r.front() == r.back()) r.pop_back();
    if (r.size() < 3) return;  // collapsed at this snap
    r.push_back(r.front());
    const __int128 a = ring_twice_area(r);
    if (a == 0) return;
    // the territory on the left: shells counter-clockwise, holes clockwise
    if ((a > 0) != shell) std::reverse(r.begin(), r.end());
    for (size_t i = 0; i + 1 < r.size(); ++i) {
      int64_t x0 = r[i].first, y0 = r[i].second, x1 = r[i + 1].first, y1 = r[i + 1].second;
      in_.extent.push_back({x0, y0, x1, y1});
      if (std::make_pair(x1, y1) < std::make_pair(x0, y0)) std::swap(x0, x1), std::swap(y0, y1);
      in_.segments.push_back({x0, y0, x1, y1});
    }
    ++in_.extent_rings;
  };
  for (const Polygon& p : g.polygons) {
    ring(p.shell, true);
    for (const Ring& h : p.holes) ring(h, false);
  }
  if (in_.extent.empty())
    throw InputError("the extent has no area at snap " + std::to_string(m_.snap) + " m", hint);
}

// The arrangement's halfedges along the extent's segments, each directed
// with the territory on its left (its face() is inside); both halves of
// every such edge get the extent flag.
std::vector<Arrangement::Halfedge_handle> Loader::follow_extent() {
  Model& m = m_;
  std::unordered_map<GridPoint, Arrangement::Vertex_handle, PairHash> at;
  {
    std::unordered_map<GridPoint, int, PairHash> wanted;
    wanted.reserve(in_.extent.size());
    for (const auto& s : in_.extent) wanted.emplace(GridPoint{s[0] - m.ox, s[1] - m.oy}, 0);
    size_t seen = 0;
    for (auto v = m.arr.vertices_begin(); v != m.arr.vertices_end(); ++v) {
      if ((++seen & 4095) == 0) m.poll();
      const double x = v->point().x(), y = v->point().y();
      if (x != std::floor(x) || y != std::floor(y)) continue;
      const GridPoint k{static_cast<int64_t>(x), static_cast<int64_t>(y)};
      if (wanted.count(k)) at.emplace(k, v);
    }
  }
  const std::string hint =
      "Repair the extent with ST_MakeValid(), or merge overlapping territory polygons with ST_Union().";
  std::vector<Arrangement::Halfedge_handle> out;
  out.reserve(in_.extent.size());
  size_t seen = 0;
  for (const auto& s : in_.extent) {
    if ((++seen & 1023) == 0) m.poll();
    auto va = at.find({s[0] - m.ox, s[1] - m.oy}), vb = at.find({s[2] - m.ox, s[3] - m.oy});
    if (va == at.end() || vb == at.end())
      throw InputError("the extent's boundary could not be followed through the edges", hint);
    const Point a = va->second->point(), b = vb->second->point();
    Arrangement::Vertex_handle cur = va->second;
    while (cur != vb->second) {
      Arrangement::Halfedge_handle next;
      bool found = false;
      auto c = cur->incident_halfedges(), e = c;
      do {
        Arrangement::Halfedge_handle h = c->twin();  // leaves cur
        const Point& t = h->target()->point();
        if (h->target() == vb->second ||
            (CGAL::collinear(a, b, t) && CGAL::collinear_are_strictly_ordered_along_line(cur->point(), t, b))) {
          next = h;
          found = true;
          break;
        }
      } while (++c != e);
      if (!found) throw InputError("the extent's boundary could not be followed through the edges", hint);
      next->data().extent = next->twin()->data().extent = 1;
      out.push_back(next);
      cur = next->target();
    }
  }
  return out;
}

// Walks the extent's rings (setting the edges' extent flags) and floods
// from their inner side: faces inside get info 1, the others 0. Returns the
// halfedges along the rings, the territory on their left.
std::vector<Arrangement::Halfedge_handle> Loader::flood_extent() {
  Model& m = m_;
  std::vector<Arrangement::Halfedge_handle> along = follow_extent();
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) f->data().info = 0;
  const std::string hint =
      "The extent must be one valid (multi)polygon: repair it with ST_MakeValid(), merge the territory's "
      "polygons with ST_Union().";
  // flood from the inner side of the extent's rings, never across them
  std::vector<Arrangement::Face_handle> todo;
  for (auto h : along) {
    auto f = h->face();
    if (f->is_unbounded()) throw InputError("the extent's rings are not closed or cross each other", hint);
    if (f->data().info == 0) f->data().info = 1, todo.push_back(f);
  }
  size_t seen = 0;
  auto visit = [&](Arrangement::Ccb_halfedge_circulator first) {
    auto e = first;
    do {
      if ((++seen & 4095) == 0) m.poll();
      if (e->data().extent) continue;
      auto g = e->twin()->face();
      if (g->data().info != 0) continue;
      if (g->is_unbounded()) throw InputError("the extent's rings are not closed or cross each other", hint);
      g->data().info = 1;
      todo.push_back(g);
    } while (++e != first);
  };
  while (!todo.empty()) {
    auto f = todo.back();
    todo.pop_back();
    if (f->has_outer_ccb()) visit(f->outer_ccb());
    for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) visit(*h);
  }
  return along;
}

void Loader::classify_extent(LoadCounts& c) {
  Model& m = m_;
  if (in_.extent.empty()) return;
  std::vector<Arrangement::Halfedge_handle> along = flood_extent();
  // Inside faces the extent cut off cadastral land from: across an extent
  // edge lies an outside face with edges that are not the extent's (found
  // before those edges go; the ring's halfedges stay).
  std::map<const void*, bool> cadastral;  // outside face -> has a non-extent edge
  auto has_cadastre = [&](Arrangement::Face_handle g) {
    auto [it, fresh] = cadastral.emplace(&*g, false);
    if (!fresh) return it->second;
    auto look = [&](Arrangement::Ccb_halfedge_circulator first) {
      auto e = first;
      do {
        if (!e->data().extent) return true;
      } while (++e != first);
      return false;
    };
    bool any = g->has_outer_ccb() && look(g->outer_ccb());
    for (auto h = g->inner_ccbs_begin(); !any && h != g->inner_ccbs_end(); ++h) any = look(*h);
    return it->second = any;
  };
  using Piece = std::pair<std::pair<double, double>, std::pair<double, double>>;
  auto piece = [](Arrangement::Halfedge_handle h) {
    const XY a = approx_xy(h->source()->point()), b = approx_xy(h->target()->point());
    return Piece{{a.x, a.y}, {b.x, b.y}};
  };
  std::set<Piece> clipped;
  for (auto h : along) {
    auto g = h->twin()->face();
    if (g->data().info == 0 && !g->is_unbounded() && has_cadastre(g)) clipped.insert(piece(h));
  }
  // everything with no inside face on either side goes
  std::vector<Arrangement::Halfedge_handle> outside;
  for (auto e = m.arr.edges_begin(); e != m.arr.edges_end(); ++e)
    if (e->face()->data().info == 0 && e->twin()->face()->data().info == 0) outside.push_back(e);
  size_t faces_before = m.arr.number_of_faces();
  std::vector<std::pair<Point, Point>> removed;
  removed.reserve(outside.size());
  for (size_t i = 0; i < outside.size(); ++i) {
    if ((i & 4095) == 0) m.poll();
    removed.emplace_back(outside[i]->source()->point(), outside[i]->target()->point());
    m.arr.remove_edge(outside[i]);
  }
  c.outside_edges = outside.size();
  c.outside_faces = faces_before - m.arr.number_of_faces();
  for (auto h : along)
    if (clipped.count(piece(h))) clipped_.push_back(h->face());
  merge_traces(removed, gone_segments(removed));
}

void Loader::report_clipped(LoadCounts& c) {
  Model& m = m_;
  std::vector<int32_t> fis;
  for (auto f : clipped_)
    if (f->data().info >= 0) fis.push_back(f->data().info);
  std::vector<Arrangement::Face_handle>().swap(clipped_);
  std::sort(fis.begin(), fis.end());
  fis.erase(std::unique(fis.begin(), fis.end()), fis.end());
  for (int32_t fi : fis) {
    const FaceInfo& face = m.faces[fi];
    m.add_anomaly("clipped_by_extent", face.parcel >= 0 ? m.parcels[face.parcel].id : std::string(), fi, {},
                  "the face reached out of the extent; the part outside was cut off");
  }
  c.clipped = fis.size();
}

}  // namespace ppc
