#include "load.h"
#include "sweep.h"

#include <CGAL/Arr_batched_point_location.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <unordered_set>

namespace ppc {

namespace {

std::string fmt_count(size_t n) { return std::to_string(n); }

}  // namespace

int64_t Loader::grid(double v) const {
  double q = v / m_.snap;
  // Grid units must stay far inside the doubles' exact integer range.
  if (!(std::fabs(q) < 4.0e15))
  {
    char buf[160];
    std::snprintf(buf, sizeof buf, "coordinate %g is out of range for snap %g", v, m_.snap);
    throw InputError(buf, "ppc needs projected coordinates in metres with |x|, |y| below 4e15 times snap.");
  }
  return std::llround(q);
}

void Loader::check_srid(int32_t srid, const std::string& what, const std::string& rowref) {
  if (srid == 0)
    throw InputError(what + " at " + rowref + " has no SRID",
                     "Set one with ST_SetSRID(geom, srid); ppc needs a projected SRID in metres.");
  if (!m_.srid_set) {
    m_.srid = srid;
    m_.srid_set = true;
  } else if (srid != m_.srid) {
    throw InputError(what + " at " + rowref + " has SRID " + std::to_string(srid) + ", other rows have " +
                         std::to_string(m_.srid),
                     "All edges and parcel locations must share one SRID: ST_Transform them first.");
  }
}

namespace {
// what() names the row in the message; it is called only on an error (this
// runs for every input row).
template <class What>
WkbGeometry read_row(const uint8_t* wkb, size_t len, What what) {
  try {
    return read_wkb(wkb, len);
  } catch (const InputError& e) {
    throw InputError(what() + ": " + e.what(), e.hint());
  }
}
}  // namespace

void Loader::add_edge(const uint8_t* wkb, size_t len, const std::string& rowref) {
  WkbGeometry g = read_row(wkb, len, [&] { return "edge at " + rowref; });
  if (g.type != static_cast<uint32_t>(WkbType::LineString) &&
      g.type != static_cast<uint32_t>(WkbType::MultiLineString))
    throw InputError(std::string("edge at ") + rowref + " is a " + wkb_type_name(g.type) +
                         ", not a LINESTRING or MULTILINESTRING",
                     g.type == static_cast<uint32_t>(WkbType::Polygon) ||
                             g.type == static_cast<uint32_t>(WkbType::MultiPolygon)
                         ? "For polygon parcels derive the edges first with ppc_edges_from_polygons()."
                         : "Edges are boundary polylines; extract the lines with ST_CollectionExtract(geom, 2).");
  if (!srid_known(g.srid)) check_srid(g.srid, "edge", rowref);
  if (g.empty())
    throw InputError("edge at " + rowref + " is empty", "Filter empty edges out: WHERE NOT ST_IsEmpty(geom).");
  if (g.has_z || g.has_m) ++in_.three_d;
  ++in_.edge_rows;
  for (const LineString& l : g.lines) {
    for (size_t i = 0; i + 1 < l.size(); ++i) {
      int64_t x0 = grid(l[i].x), y0 = grid(l[i].y), x1 = grid(l[i + 1].x), y1 = grid(l[i + 1].y);
      if (x0 == x1 && y0 == y1) {
        ++in_.zero_length;
        continue;
      }
      if (std::make_pair(x1, y1) < std::make_pair(x0, y0)) std::swap(x0, x1), std::swap(y0, y1);
      in_.segments.push_back({x0, y0, x1, y1});
    }
  }
}

void Loader::add_parcel(Parcel p, const uint8_t* wkb, size_t len) {
  WkbGeometry g = read_row(wkb, len, [&] { return "parcel " + p.id + " location"; });
  if (g.type != static_cast<uint32_t>(WkbType::Point))
    throw InputError(std::string("parcel ") + p.id + " location is a " + wkb_type_name(g.type) + ", not a POINT",
                     "The location must be one point inside the parcel, e.g. ST_PointOnSurface(polygon).");
  if (!srid_known(g.srid)) check_srid(g.srid, "parcel " + p.id + " location", p.rowref);
  if (g.points.empty())
    throw InputError("parcel " + p.id + " location is an empty point",
                     "Give every parcel a location point inside it, e.g. ST_PointOnSurface(polygon).");
  p.gx = static_cast<double>(grid(g.points[0].x));
  p.gy = static_cast<double>(grid(g.points[0].y));
  // A postcode is compared as given (the caller trims it); it must not
  // contain ',' (the separator of joined sets: 'A,B' would be the set {A, B})
  // nor control characters, and is at most 32 bytes.
  for (const std::string& pc : p.postcodes) {
    bool bad = pc.empty() || pc.size() > 32;
    for (unsigned char c : pc) bad = bad || c == ',' || c < 0x20 || c == 0x7f;
    if (bad)
      throw InputError("parcel " + p.id + " has a malformed postcode \"" + (pc.size() > 40 ? pc.substr(0, 40) + "..." : pc) +
                           "\" (empty, longer than 32 bytes, or with a comma or control character)",
                       "Give several postcodes as a text[] (ARRAY['2628BX', '2628BY']), not joined in one text; "
                       "clean the postcode column first.");
  }
  std::sort(p.postcodes.begin(), p.postcodes.end());
  p.postcodes.erase(std::unique(p.postcodes.begin(), p.postcodes.end()), p.postcodes.end());
  m_.parcels.push_back(std::move(p));
}

// L1, first part: sorted, deduplicated segments relative to a local origin
// (a multiple of 1,000,000 grid units below the smallest coordinate).
void Loader::prepare_segments(LoadCounts& c) {
  Model& m = m_;
  auto& segs = in_.segments;
  m.reset_poll_clock();  // the rows were read with the database's own interrupt checks
  m.poll();
  // Determinism: the same input rows in any order give the same sequence of
  // segments, so CGAL builds the same arrangement.
  std::sort(segs.begin(), segs.end());
  m.poll();
  c.segments = segs.size();
  segs.erase(std::unique(segs.begin(), segs.end()), segs.end());
  c.duplicates = c.segments - segs.size();

  int64_t minx = segs[0][0], miny = segs[0][1];
  for (const auto& s : segs) minx = std::min({minx, s[0], s[2]}), miny = std::min({miny, s[1], s[3]});
  const int64_t block = 1000000;
  auto floor_block = [&](int64_t v) { return (v >= 0 ? v / block : -((-v + block - 1) / block)) * block; };
  m.ox = floor_block(minx);
  m.oy = floor_block(miny);
}

// L1: one aggregated sweep (exact predicates; crossings constructed
// exactly). Returns the input end points, in global grid units.
Loader::EndPoints Loader::insert_segments() {
  Model& m = m_;
  const auto& segs = in_.segments;
  std::vector<Segment> curves;
  curves.reserve(segs.size());
  EndPoints endpoints;
  endpoints.reserve(segs.size() * 2);
  for (const auto& s : segs) {
    if ((curves.size() & 4095) == 0) m.poll();
    curves.emplace_back(Point(double(s[0] - m.ox), double(s[1] - m.oy)), Point(double(s[2] - m.ox), double(s[3] - m.oy)));
    endpoints.insert({s[0], s[1]});
    endpoints.insert({s[2], s[3]});
  }
  m.poll();
  m.insert_polled(m.arr, curves.begin(), curves.end());
  std::vector<Segment>().swap(curves);
  m.poll();
  for (auto e = m.arr.halfedges_begin(); e != m.arr.halfedges_end(); ++e) e->data().kind = EdgeKind::Boundary;
  return endpoints;
}

// Crossings that the input did not node: vertices that are no input end point.
size_t Loader::report_crossings(const EndPoints& endpoints, const WkbWriter& w) {
  Model& m = m_;
  size_t crossings = 0, seen = 0;
  for (auto v = m.arr.vertices_begin(); v != m.arr.vertices_end(); ++v) {
    if ((++seen & 4095) == 0) m.poll();
    const Point& p = v->point();
    const XY a = approx_xy(p);
    const double x = a.x, y = a.y;
    std::pair<int64_t, int64_t> key{std::llround(x) + m.ox, std::llround(y) + m.oy};
    // an input end point is a point interval on the grid; anything else is
    // decided exactly
    const auto& ap = p.approx();
    bool is_input = endpoints.count(key) &&
                    (ap.x().is_point() && ap.y().is_point()
                         ? ap.x().inf() == std::round(x) && ap.y().inf() == std::round(y)
                         : p.x() == std::round(x) && p.y() == std::round(y));
    if (!is_input) {
      ++crossings;
      m.add_anomaly("crossing_noded", {}, -1, w.point(m.to_global(p)), "edges crossed without a shared vertex");
    }
  }
  return crossings;
}

// Edges with the same face on both sides separate nothing: dangling edges,
// unclosed rings, bridges. They are removed.
size_t Loader::remove_dangling(const WkbWriter& w) {
  Model& m = m_;
  std::vector<Arrangement::Halfedge_handle> dangling;
  for (auto e = m.arr.edges_begin(); e != m.arr.edges_end(); ++e)
    if (e->face() == e->twin()->face()) dangling.push_back(e);
  for (auto e : dangling) {
    m.add_anomaly("dangling_edge", {}, -1,
                  w.linestring({m.to_global(e->source()->point()), m.to_global(e->target()->point())}),
                  "the edge has the same face on both sides and was removed");
    m.arr.remove_edge(e);
  }
  m.poll();
  return dangling.size();
}

// Every bounded face gets its FaceInfo slot.
void Loader::number_faces() {
  Model& m = m_;
  m.faces.clear();
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if (f->is_unbounded()) {
      f->data().info = -1;
      continue;
    }
    f->data().info = static_cast<int32_t>(m.faces.size());
    m.faces.emplace_back();
    m.faces.back().source = f->data().info;
  }
}

// L2: locates every parcel's point, in parcel id order (deterministic), and
// attaches the parcel to its face.
void Loader::locate_parcels(LoadCounts& c, const WkbWriter& w) {
  Model& m = m_;
  std::sort(m.parcels.begin(), m.parcels.end(), [](const Parcel& a, const Parcel& b) { return a.id < b.id; });
  for (size_t i = 1; i < m.parcels.size(); ++i)
    if (m.parcels[i].id == m.parcels[i - 1].id)
      throw InputError("parcel_id " + m.parcels[i].id + " occurs more than once (" + m.parcels[i - 1].rowref +
                           ", " + m.parcels[i].rowref + ")",
                       "Parcel ids must be unique: one row per parcel, with several postcodes as a text[].");
  // One batched sweep locates all points. (Not Arr_landmarks_point_location:
  // CGAL 5.5's landmark walk reads an uninitialized bool,
  // cv_is_contained_in_seg in _walk_from_face, when no edge of a face's
  // outer boundary is in the x-range of the walk; found by fuzzing.)
  // Parcel points are integer grid units, exact as doubles: they key the results.
  using Location = CGAL::Arr_point_location_result<Arrangement>::Type;
  // The distinct points in sweep order (the sweep makes its events in
  // input order: sorted input keeps them near each other in memory).
  using Key = std::pair<double, double>;
  std::vector<Key> keys;
  keys.reserve(m.parcels.size());
  for (const Parcel& p : m.parcels) keys.emplace_back(p.gx - double(m.ox), p.gy - double(m.oy));
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<Point> queries;
  queries.reserve(keys.size());
  for (const Key& k : keys) queries.emplace_back(k.first, k.second);
  std::vector<std::pair<Point, Location>> found;
  found.reserve(queries.size());
  m.locate_polled(m.arr, queries.begin(), queries.end(), std::back_inserter(found));
  std::vector<Point>().swap(queries);
  std::vector<std::pair<Key, Location>> location;
  location.reserve(found.size());
  for (const auto& [pt, res] : found) {
    const XY a = approx_xy(pt);
    location.emplace_back(Key{a.x, a.y}, res);
  }
  std::vector<std::pair<Point, Location>>().swap(found);
  std::sort(location.begin(), location.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  m.poll();
  for (size_t i = 0; i < m.parcels.size(); ++i) {
    if ((i & 1023) == 0) m.poll();
    Parcel& p = m.parcels[i];
    const Key k{p.gx - double(m.ox), p.gy - double(m.oy)};
    auto it = std::lower_bound(location.begin(), location.end(), k,
                               [](const auto& a, const Key& b) { return a.first < b; });
    if (it == location.end() || it->first != k) throw std::logic_error("batched point location lost a parcel point");
    const Location& res = it->second;
    const Arrangement::Face_const_handle* fh = boost::get<Arrangement::Face_const_handle>(&res);
    XY g = m.to_global(k.first, k.second);
    if (fh == nullptr) {
      ++c.on_boundary;
      m.add_anomaly("parcel_on_boundary", p.id, -1, w.point(g),
                    "the location point lies on a boundary; the parcel was not attached to a face");
      continue;
    }
    int32_t fi = (*fh)->data().info;
    if (fi < 0) {
      ++c.outside;
      m.add_anomaly("parcel_outside", p.id, -1, w.point(g), "the location point lies outside every face");
      continue;
    }
    FaceInfo& face = m.faces[fi];
    if (face.parcel < 0) {
      face.parcel = static_cast<int32_t>(i);
      ++c.located;
    } else {
      face.extra.push_back(static_cast<int32_t>(i));
      ++c.shared;
      m.add_anomaly("several_parcels_in_face", p.id, fi, w.point(g),
                    "shares its face with parcel " + m.parcels[face.parcel].id);
    }
  }
}

// Face attributes: the lowest parcel id gives culture and infrastructure;
// postcodes are the union over all parcels located in the face.
void Loader::attach_attributes(LoadCounts& c, const WkbWriter& w) {
  Model& m = m_;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    int32_t fi = f->data().info;
    if (fi < 0) continue;
    FaceInfo& face = m.faces[fi];
    if (face.parcel < 0) {
      ++c.no_parcel;
      face.origin = FaceOrigin::NoParcel;
      auto polys = m.face_polygons(f);
      m.add_anomaly("face_without_parcel", {}, fi, polys.empty() ? std::vector<uint8_t>{} : w.multipolygon(polys),
                    "no parcel location point lies in this face");
      continue;
    }
    const Parcel& p = m.parcels[face.parcel];
    std::vector<std::string> pcs = p.postcodes;
    for (int32_t e : face.extra)
      pcs.insert(pcs.end(), m.parcels[e].postcodes.begin(), m.parcels[e].postcodes.end());
    std::sort(pcs.begin(), pcs.end());
    pcs.erase(std::unique(pcs.begin(), pcs.end()), pcs.end());
    face.infrastructure = p.infrastructure;
    face.code = m.intern_codes(pcs);
    if (p.infrastructure)
      face.origin = FaceOrigin::Infrastructure;
    else
      face.origin = face.code >= 0 ? FaceOrigin::Addressed : FaceOrigin::Unaddressed;
    face.iteration = face.code >= 0 ? 0 : -1;
  }
}

void Loader::report(const LoadCounts& c, double t_l1, double t_all) {
  Model& m = m_;
  m.stat("edge_rows", double(in_.edge_rows));
  m.stat("segments", double(c.segments));
  m.stat("duplicate_segments", double(c.duplicates));
  m.stat("zero_length_segments", double(in_.zero_length));
  m.stat("rows_with_z_or_m", double(in_.three_d));
  m.stat("crossings_noded", double(c.crossings));
  m.stat("dangling_edges_removed", double(c.dangling));
  m.stat("vertices", double(m.arr.number_of_vertices()));
  m.stat("edges", double(m.arr.number_of_edges()));
  m.stat("faces", double(m.faces.size()));
  m.stat("parcels", double(m.parcels.size()));
  m.stat("parcels_located", double(c.located));
  m.stat("parcels_outside", double(c.outside));
  m.stat("parcels_on_boundary", double(c.on_boundary));
  m.stat("parcels_sharing_a_face", double(c.shared));
  m.stat("faces_without_parcel", double(c.no_parcel));
  m.stat("seconds_L1", t_l1);
  m.stat("seconds_L2", t_all - t_l1);
  m.note("M1 load: " + count_of(c.segments, "segment", "segments") + " (" +
         count_of(c.duplicates, "duplicate", "duplicates") + ", " +
         count_of(c.crossings, "crossing", "crossings") + " noded, " +
         count_of(c.dangling, "dangling edge", "dangling edges") + " removed) -> " +
         count_of(m.faces.size(), "face", "faces") + m.secs(t_l1) + "; " + fmt_count(c.located) + " of " +
         count_of(m.parcels.size(), "parcel", "parcels") + " located (" + fmt_count(c.outside) + " outside, " +
         fmt_count(c.on_boundary) + " on a boundary, " + fmt_count(c.shared) + " sharing a face; " +
         count_of(c.no_parcel, "face", "faces") + " without parcel)" + m.secs(t_all - t_l1));
}

void Loader::build() {
  Stopwatch sw;
  if (in_.segments.empty())
    throw InputError("the edges table has no usable segments",
                     "Pass a table with the boundary polylines of the parcels.");
  if (m_.parcels.empty())
    throw InputError("the parcels table has no rows", "Pass a table with one row per parcel.");
  LoadCounts c;
  WkbWriter w(m_.srid);
  prepare_segments(c);
  {
    const EndPoints endpoints = insert_segments();
    c.crossings = report_crossings(endpoints, w);
  }
  c.dangling = remove_dangling(w);
  const double t_l1 = sw.seconds();
  number_faces();
  locate_parcels(c, w);
  attach_attributes(c, w);
  report(c, t_l1, sw.seconds());
}

}  // namespace ppc
