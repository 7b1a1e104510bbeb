#include "load.h"
#include "sweep.h"
#include "polygon_edges.h"

#include <CGAL/Arr_batched_point_location.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <climits>
#include <map>

namespace ppc {

namespace {

std::string fmt_count(size_t n) { return std::to_string(n); }

int64_t floor_block(int64_t v) { return grid_origin(v); }

}  // namespace

int64_t grid_origin(int64_t v) {
  const int64_t block = 1000000;
  return (v >= 0 ? v / block : -((-v + block - 1) / block)) * block;
}

int64_t snap_to_grid(double v, double snap) {
  double q = v / snap;
  // Grid units must stay far inside the doubles' exact integer range.
  if (!(std::fabs(q) < 4.0e15)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "coordinate %g is out of range for snap %g", v, snap);
    throw InputError(buf, "ppc needs projected coordinates in metres with |x|, |y| below 4e15 times snap.");
  }
  return std::llround(q);
}

int64_t Loader::grid(double v) const { return snap_to_grid(v, m_.snap); }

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

__int128 ring_twice_area(const std::vector<std::pair<int64_t, int64_t>>& r) {
  __int128 a = 0;
  if (r.empty()) return a;
  const int64_t x0 = r[0].first, y0 = r[0].second;
  for (size_t i = 1; i + 1 < r.size(); ++i) {
    const __int128 ax = r[i].first - x0, ay = r[i].second - y0;
    const __int128 bx = r[i + 1].first - x0, by = r[i + 1].second - y0;
    a += ax * by - ay * bx;
  }
  return a;
}

void Loader::add_edge(const uint8_t* wkb, size_t len, const std::string& rowref) {
  WkbGeometry g = read_wkb_row(wkb, len, [&] { return "edge at " + rowref; });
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
  WkbGeometry g = read_wkb_row(wkb, len, [&] { return "parcel " + p.id + " location"; });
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

  // (a partition: the whole input's origin; only its dangling edges, or
  // the frame, can reach below it, docs/partitioned.md)
  if (m.origin_fixed) return;
  int64_t minx = segs[0][0], miny = segs[0][1];
  for (const auto& s : segs) minx = std::min({minx, s[0], s[2]}), miny = std::min({miny, s[1], s[3]});
  m.ox = floor_block(minx);
  m.oy = floor_block(miny);
}

// L1: one aggregated sweep (exact predicates on doubles). Input that
// crosses between end points is snap-rounded first (snap_round_input):
// the sweep flags a proper crossing and stops (Traits, model.h). Returns
// the input end points, in global grid units.
Loader::EndPoints Loader::insert_segments() {
  Model& m = m_;
  EndPoints endpoints;
  endpoints.reserve(in_.segments.size() * 2);
  for (size_t i = 0; i < in_.segments.size(); ++i) {
    if ((i & 4095) == 0) m.poll();
    const auto& s = in_.segments[i];
    endpoints.insert({s[0], s[1]});
    endpoints.insert({s[2], s[3]});
  }
  auto sweep = [&] {
    const auto& segs = in_.segments;
    std::vector<Segment> curves;
    curves.reserve(segs.size());
    curves.reserve(segs.size() + in_.fine.size());
    for (const auto& s : segs) {
      if ((curves.size() & 4095) == 0) m.poll();
      curves.emplace_back(Point(double(s[0] - m.ox), double(s[1] - m.oy)), Point(double(s[2] - m.ox), double(s[3] - m.oy)));
    }
    // (exact: an integer shift of a double with few fraction bits)
    const double fx = double(in_.fine_ox - m.ox), fy = double(in_.fine_oy - m.oy);
    for (const auto& s : in_.fine) curves.emplace_back(Point(s[0] + fx, s[1] + fy), Point(s[2] + fx, s[3] + fy));
    m.poll();
    m.insert_polled(m.arr, curves.begin(), curves.end());
  };
  try {
    sweep();
  } catch (const ConstructedCrossing&) {
    m.arr.clear();
    snap_round_input();
    try {
      sweep();
    } catch (const ConstructedCrossing&) {
      m.arr.clear();
      throw InputError("the edges cross between grid points in a way snap rounding did not resolve",
                       "Node the edges first: ppc_edges_from_polygons() from the parcel polygons, or "
                       "ST_Node(ST_Collect(geom)) of the edges.");
    }
  }
  m.poll();
  for (auto e = m.arr.halfedges_begin(); e != m.arr.halfedges_end(); ++e) e->data().kind = EdgeKind::Boundary;
  return endpoints;
}

// The segments snap-rounded so that none crosses another between end
// points (snap_round_segments): a crossing moves to the centre of its grid
// cell (at most half a grid unit in x and y) and the segments through that
// cell bend there; the extent's segments stay where they are, and a segment
// crossing one bends at a point exactly on it (in_.fine). Sorted and
// deduplicated again.
void Loader::snap_round_input() {
  Model& m = m_;
  Stopwatch sw;
  auto& segs = in_.segments;
  std::vector<char> rigid(segs.size(), 0);
  for (const auto& e : in_.extent) {
    std::array<int64_t, 4> key = e;
    if (std::make_pair(key[2], key[3]) < std::make_pair(key[0], key[1])) key = {e[2], e[3], e[0], e[1]};
    auto it = std::lower_bound(segs.begin(), segs.end(), key);
    if (it == segs.end() || *it != key) throw std::logic_error("snap rounding: an extent segment is no input segment");
    rigid[static_cast<size_t>(it - segs.begin())] = 1;
  }
  SnappedSegments r = snap_round_segments(m, segs, rigid, m.ox, m.oy);
  m.poll();
  // an extent segment that moved after all (coordinates too large for
  // points on it): the extent follows its pieces, in its own direction
  bool extent_moved = false;
  for (size_t k = 0; k < r.of.size() && !extent_moved; ++k) {
    const auto& q = r.pieces[k];
    const auto& o = segs[r.of[k]];
    extent_moved = rigid[r.of[k]] && (q[0] + m.ox != o[0] || q[1] + m.oy != o[1] || q[2] + m.ox != o[2] || q[3] + m.oy != o[3]);
  }
  if (extent_moved) {
    std::vector<size_t> first(segs.size() + 1, r.pieces.size());
    for (size_t k = r.of.size(); k-- > 0;) first[r.of[k]] = k;
    for (size_t i = segs.size(); i-- > 0;) first[i] = std::min(first[i], first[i + 1]);
    std::vector<std::array<int64_t, 4>> extent;
    extent.reserve(in_.extent.size());
    for (const auto& e : in_.extent) {
      std::array<int64_t, 4> key = e;
      const bool reversed = std::make_pair(key[2], key[3]) < std::make_pair(key[0], key[1]);
      if (reversed) key = {e[2], e[3], e[0], e[1]};
      const size_t i = static_cast<size_t>(std::lower_bound(segs.begin(), segs.end(), key) - segs.begin());
      const size_t a = first[i], b = first[i + 1];
      auto global = [&](const std::array<int64_t, 4>& q, bool rev) {
        return rev ? std::array<int64_t, 4>{q[2] + m.ox, q[3] + m.oy, q[0] + m.ox, q[1] + m.oy}
                   : std::array<int64_t, 4>{q[0] + m.ox, q[1] + m.oy, q[2] + m.ox, q[3] + m.oy};
      };
      if (!reversed) {
        for (size_t k = a; k < b; ++k) extent.push_back(global(r.pieces[k], false));
      } else {
        for (size_t k = b; k-- > a;) extent.push_back(global(r.pieces[k], true));
      }
    }
    in_.extent = std::move(extent);
  }
  // the pieces of each segment, for the removal of dangling segments
  in_.originals = segs;
  in_.rounded_first.assign(segs.size() + 1, 0);
  for (int32_t o : r.of) ++in_.rounded_first[static_cast<size_t>(o) + 1];
  for (int32_t o : r.fine_of) ++in_.rounded_first[static_cast<size_t>(o) + 1];
  for (size_t i = 0; i < segs.size(); ++i) in_.rounded_first[i + 1] += in_.rounded_first[i];
  in_.rounded_pieces.assign(r.of.size() + r.fine_of.size(), {0, 0, 0, 0});
  {
    std::vector<size_t> next(in_.rounded_first.begin(), in_.rounded_first.end() - 1);
    for (size_t k = 0; k < r.of.size(); ++k) {
      std::array<int64_t, 4> g{r.pieces[k][0] + m.ox, r.pieces[k][1] + m.oy, r.pieces[k][2] + m.ox, r.pieces[k][3] + m.oy};
      if (std::make_pair(g[2], g[3]) < std::make_pair(g[0], g[1])) g = {g[2], g[3], g[0], g[1]};
      in_.rounded_pieces[next[r.of[k]]++] = g;
    }
    for (size_t k = 0; k < r.fine_of.size(); ++k) next[r.fine_of[k]]++;  // stays {0,0,0,0}
  }
  segs.clear();
  segs.reserve(r.pieces.size());
  for (const auto& q : r.pieces) {
    std::array<int64_t, 4> g{q[0] + m.ox, q[1] + m.oy, q[2] + m.ox, q[3] + m.oy};
    if (std::make_pair(g[2], g[3]) < std::make_pair(g[0], g[1])) g = {g[2], g[3], g[0], g[1]};
    segs.push_back(g);
  }
  std::sort(segs.begin(), segs.end());
  segs.erase(std::unique(segs.begin(), segs.end()), segs.end());
  in_.fine.clear();
  for (auto q : r.fine) {
    if (std::make_pair(q[2], q[3]) < std::make_pair(q[0], q[1])) q = {q[2], q[3], q[0], q[1]};
    in_.fine.push_back(q);
  }
  std::sort(in_.fine.begin(), in_.fine.end());
  in_.fine.erase(std::unique(in_.fine.begin(), in_.fine.end()), in_.fine.end());
  in_.fine_ox = m.ox, in_.fine_oy = m.oy;
  m.poll();
  // the input's counts (a second rounding, without dangling segments,
  // keeps them); the seconds of both
  const double before = m.stat_or("seconds_snap_rounding", 0);
  if (before == 0) {
    m.set_stat("crossings_snap_rounded", double(r.crossings_off_grid));
    m.set_stat("crossings_on_the_extent", double(r.rigid_crossings));
    m.set_stat("segments_snap_rounded", double(r.moved));
    m.set_stat("segments_split_at_grid_crossings", double(r.split));
  }
  m.set_stat("seconds_snap_rounding", before + std::max(sw.seconds(), 1e-9));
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
    bool is_input = endpoints.count(key) && x == std::round(x) && y == std::round(y);
    if (!is_input) {
      ++crossings;
      m.add_anomaly("crossing_noded", {}, -1, w.point(m.to_global(p)), "edges crossed without a shared vertex");
      m.anomalies.back().has_at = true;
      m.anomalies.back().at = a;
    }
  }
  return crossings;
}

// Edges with the same face on both sides separate nothing: dangling edges,
// unclosed rings, bridges. They are removed (their end points in
// `removed`), reported when `report`.
size_t Loader::remove_dangling(const WkbWriter& w, std::vector<std::pair<Point, Point>>& removed, bool report) {
  Model& m = m_;
  std::vector<Arrangement::Halfedge_handle> dangling;
  for (auto e = m.arr.edges_begin(); e != m.arr.edges_end(); ++e)
    if (e->face() == e->twin()->face()) dangling.push_back(e);
  removed.reserve(removed.size() + dangling.size());
  for (auto e : dangling) {
    if (report)
      m.add_anomaly("dangling_edge", {}, -1,
                    w.linestring({m.to_global(e->source()->point()), m.to_global(e->target()->point())}),
                    "the edge has the same face on both sides and was removed");
    if (report) {
      const XY a = approx_xy(e->source()->point()), b = approx_xy(e->target()->point());
      m.anomalies.back().has_at = true;
      m.anomalies.back().at = {a.x + (b.x - a.x) / 2, a.y + (b.y - a.y) / 2};
    }
    removed.emplace_back(e->source()->point(), e->target()->point());
    m.arr.remove_edge(e);
  }
  m.poll();
  return dangling.size();
}

namespace {
using KeyXY = std::pair<double, double>;
KeyXY key_of(const Point& p) {
  const XY a = approx_xy(p);
  return {a.x, a.y};
}
// the removed edges by their end points
std::multimap<KeyXY, size_t> ends_of(const std::vector<std::pair<Point, Point>>& removed) {
  std::multimap<KeyXY, size_t> at;
  for (size_t i = 0; i < removed.size(); ++i) {
    at.emplace(key_of(removed[i].first), i);
    at.emplace(key_of(removed[i].second), i);
  }
  return at;
}
}  // namespace

// For every input segment: whether the removed edges cover it from end to
// end (walking from its start along removed edges on its line to its end).
std::vector<char> Loader::gone_segments(const std::vector<std::pair<Point, Point>>& removed) const {
  const Model& m = m_;
  const auto at = ends_of(removed);
  auto gone = [&](const Point& a, const Point& b) {
    Point cur = a;
    for (size_t steps = 0; steps <= removed.size(); ++steps) {
      bool moved = false;
      auto [lo, hi] = at.equal_range(key_of(cur));
      for (auto it = lo; it != hi && !moved; ++it) {
        const auto& [p, q] = removed[it->second];
        const Point* other = p == cur ? &q : q == cur ? &p : nullptr;
        if (other == nullptr) continue;
        if (*other == b) return true;
        if (CGAL::collinear(a, b, *other) && CGAL::collinear_are_strictly_ordered_along_line(cur, *other, b)) {
          cur = *other;
          moved = true;
        }
      }
      if (!moved) return false;
    }
    return false;
  };
  std::vector<char> out(in_.segments.size(), 0);
  for (size_t i = 0; i < in_.segments.size(); ++i) {
    if ((i & 4095) == 0) m.poll();
    const auto& s = in_.segments[i];
    const KeyXY ka{double(s[0] - m.ox), double(s[1] - m.oy)}, kb{double(s[2] - m.ox), double(s[3] - m.oy)};
    if (at.count(ka) && at.count(kb)) out[i] = gone(Point(ka.first, ka.second), Point(kb.first, kb.second));
  }
  return out;
}

// Removing dangling edges leaves no trace of them. The arrangement is
// built relative to an origin below the smallest coordinate: when only
// dangling segments reached below the origin of the others, it is built
// again without them (the constructions of M2 depend on the origin in
// their last bits). Then the vertices the removed edges made on other
// edges (a crossing, an end on an edge's interior) are merged away.
size_t Loader::remove_dangling_without_trace(const WkbWriter& w) {
  Model& m = m_;
  std::vector<std::pair<Point, Point>> removed;
  const size_t n = remove_dangling(w, removed, true);
  if (n == 0) return 0;
  std::vector<char> gone = gone_segments(removed);
  // builds the arrangement again from in_.segments; what still dangles then
  // (a part of a segment) is removed unreported
  auto rebuild = [&] {
    m.arr.clear();
    LoadCounts again;
    prepare_segments(again);
    (void)insert_segments();
    removed.clear();
    remove_dangling(w, removed, false);
    gone = gone_segments(removed);
  };
  if (!in_.originals.empty()) {
    // Snap-rounded: a removed segment's crossings bent the others. The
    // input segments whose pieces all went (none on the extent) are left
    // out and the rest rounded again, as if they had never been there.
    std::vector<std::array<int64_t, 4>> kept;
    kept.reserve(in_.originals.size());
    bool any = false;
    for (size_t i = 0; i < in_.originals.size(); ++i) {
      if ((i & 4095) == 0) m.poll();
      bool all = in_.rounded_first[i] < in_.rounded_first[i + 1];
      for (size_t k = in_.rounded_first[i]; all && k < in_.rounded_first[i + 1]; ++k) {
        const auto& q = in_.rounded_pieces[k];
        if (q == std::array<int64_t, 4>{0, 0, 0, 0}) {
          all = false;
          break;
        }
        auto it = std::lower_bound(in_.segments.begin(), in_.segments.end(), q);
        all = it != in_.segments.end() && *it == q && gone[static_cast<size_t>(it - in_.segments.begin())];
      }
      if (all)
        any = true;
      else
        kept.push_back(in_.originals[i]);
    }
    if (any) {
      in_.segments = std::move(kept);
      in_.fine.clear();
      in_.originals.clear(), in_.rounded_first.clear(), in_.rounded_pieces.clear();
      rebuild();
    }
  }
  int64_t minx = INT64_MAX, miny = INT64_MAX;
  for (size_t i = 0; i < gone.size(); ++i)
    if (!gone[i]) {
      const auto& s = in_.segments[i];
      minx = std::min({minx, s[0], s[2]}), miny = std::min({miny, s[1], s[3]});
    }
  if (!m.origin_fixed && minx != INT64_MAX && (floor_block(minx) != m.ox || floor_block(miny) != m.oy)) {
    size_t k = 0;
    for (size_t i = 0; i < gone.size(); ++i)
      if (!gone[i]) in_.segments[k++] = in_.segments[i];
    in_.segments.resize(k);
    rebuild();
  }
  merge_traces(removed, gone);
  return n;
}

// The vertices at the ends of the removed edges that are left with two
// edges on one line, and that no remaining input segment ends at, were made
// by the removed edges: the two edges are merged into one again.
void Loader::merge_traces(const std::vector<std::pair<Point, Point>>& removed, const std::vector<char>& gone) {
  Model& m = m_;
  const auto at = ends_of(removed);
  std::map<KeyXY, Arrangement::Vertex_handle> traces;
  for (auto v = m.arr.vertices_begin(); v != m.arr.vertices_end(); ++v)
    if (v->degree() == 2 && at.count(key_of(v->point()))) traces.emplace(key_of(v->point()), v);
  if (traces.empty()) return;
  // keep those that a remaining input segment ends at
  for (size_t i = 0; i < in_.segments.size(); ++i) {
    if ((i & 4095) == 0) m.poll();
    if (gone[i]) continue;
    const auto& s = in_.segments[i];
    const KeyXY ka{double(s[0] - m.ox), double(s[1] - m.oy)}, kb{double(s[2] - m.ox), double(s[3] - m.oy)};
    for (const KeyXY& k : {ka, kb}) {
      auto it = traces.find(k);
      if (it != traces.end() && it->second->point() == Point(k.first, k.second)) traces.erase(it);
    }
  }
  for (auto& [k, v] : traces) {
    auto h1 = v->incident_halfedges(), h2 = std::next(h1);
    const Point &p = h1->source()->point(), &q = h2->source()->point();
    // (collinear_are_strictly_ordered_along_line presumes collinear points)
    if (!CGAL::collinear(p, v->point(), q) || !CGAL::collinear_are_strictly_ordered_along_line(p, v->point(), q))
      continue;
    // h1 runs p -> v: merge it with the edge v -> q
    const uint8_t extent = h1->data().extent && h2->data().extent;
    auto e = m.arr.merge_edge(h1, h2->twin(), Segment(p, q));
    e->data().kind = e->twin()->data().kind = EdgeKind::Boundary;
    e->data().extent = e->twin()->data().extent = extent;
  }
  m.poll();
}

// Every bounded face (with an extent: every face inside it) gets its
// FaceInfo slot.
void Loader::number_faces() {
  Model& m = m_;
  m.faces.clear();
  const bool extent = !in_.extent.empty();
  // a partition's frame: a face with a vertex on an open side is the outside
  const Model::Frame& fr = m.frame;
  const double fx0 = double(fr.x0 - m.ox), fy0 = double(fr.y0 - m.oy), fx1 = double(fr.x1 - m.ox),
               fy1 = double(fr.y1 - m.oy);
  auto on_open_side = [&](Arrangement::Face_handle f) {
    if (!fr.on || !fr.open || !f->has_outer_ccb()) return false;
    auto c = f->outer_ccb(), e = c;
    do {
      const XY p = approx_xy(c->source()->point());
      if (((fr.open & 1) && p.x == fx0) || ((fr.open & 2) && p.y == fy0) || ((fr.open & 4) && p.x == fx1) ||
          ((fr.open & 8) && p.y == fy1))
        return true;
    } while (++c != e);
    return false;
  };
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if (f->is_unbounded() || (extent && f->data().info != 1) || on_open_side(f)) {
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
// The parcels in id order (face ids and the steps after M1 rely on it);
// an id twice is an error.
void Loader::sort_parcels() {
  Model& m = m_;
  std::sort(m.parcels.begin(), m.parcels.end(), [](const Parcel& a, const Parcel& b) { return a.id < b.id; });
  for (size_t i = 1; i < m.parcels.size(); ++i)
    if (m.parcels[i].id == m.parcels[i - 1].id)
      throw InputError("parcel_id " + m.parcels[i].id + " occurs more than once (" + m.parcels[i - 1].rowref +
                           ", " + m.parcels[i].rowref + ")",
                       "Parcel ids must be unique: one row per parcel, with several postcodes as a text[].");
}

void Loader::locate_parcels(LoadCounts& c, const WkbWriter& w) {
  Model& m = m_;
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
      m.add_anomaly("parcel_outside", p.id, -1, w.point(g),
                    in_.extent.empty() ? "the location point lies outside every face"
                                       : "the location point lies outside every face of the extent");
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
// postcodes are the union over all parcels located in the face. A face an
// infrastructure parcel's point lies in is infrastructure: the points of
// other parcels there (a sliver of an addressed parcel whose location point
// fell into the road) are ignored for it unless keep_stray_points. A face
// without parcel of at least gap_area m² is split like infrastructure.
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
      const double area = m.gap_area > 0 ? m.face_area(f) : 0;
      const bool gap = m.gap_area > 0 && area >= m.gap_area;
      if (gap) face.infrastructure = true, ++c.gaps;
      m.add_anomaly("face_without_parcel", {}, fi, polys.empty() ? std::vector<uint8_t>{} : w.multipolygon(polys),
                    gap ? "no parcel location point lies in this face; it is split like infrastructure (" +
                              std::to_string(static_cast<long long>(std::llround(area))) + " m2)"
                        : "no parcel location point lies in this face");
      continue;
    }
    if (!m.keep_stray_points && !face.extra.empty()) drop_stray_points(face, fi, c, w);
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

// In a face with an infrastructure parcel's point, the points of the other
// parcels do not count: the face's parcel becomes the infrastructure parcel
// with the lowest id, the others are reported.
void Loader::drop_stray_points(FaceInfo& face, int32_t fi, LoadCounts& c, const WkbWriter& w) {
  Model& m = m_;
  std::vector<int32_t> all{face.parcel};
  all.insert(all.end(), face.extra.begin(), face.extra.end());
  std::vector<int32_t> infra, stray;
  for (int32_t i : all) (m.parcels[i].infrastructure ? infra : stray).push_back(i);
  if (infra.empty() || stray.empty()) return;
  face.parcel = infra.front();
  face.extra.assign(infra.begin() + 1, infra.end());
  for (int32_t i : stray) {
    const Parcel& p = m.parcels[i];
    ++c.stray;
    m.add_anomaly("point_in_infrastructure", p.id, fi,
                  w.point(m.to_global(p.gx - double(m.ox), p.gy - double(m.oy))),
                  "the location point lies in the face of infrastructure parcel " + m.parcels[face.parcel].id +
                      "; it is ignored for that face (keep_stray_points keeps it)");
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
  m.stat("faces_without_parcel_split", double(c.gaps));
  m.stat("points_in_infrastructure_ignored", double(c.stray));
  if (!in_.extent.empty()) {
    m.stat("extent_rings", double(in_.extent_rings));
    m.stat("edges_outside_extent_removed", double(c.outside_edges));
    m.stat("faces_outside_extent_removed", double(c.outside_faces));
    m.stat("faces_clipped_by_extent", double(c.clipped));
  }
  m.stat("seconds_L1", t_l1);
  m.stat("seconds_L2", t_all - t_l1);
  m.note("M1 load: " + count_of(c.segments, "segment", "segments") + " (" +
         count_of(c.duplicates, "duplicate", "duplicates") + ", " +
         count_of(c.crossings, "crossing", "crossings") + " noded, " +
         count_of(c.dangling, "dangling edge", "dangling edges") + " removed) -> " +
         count_of(m.faces.size(), "face", "faces") + m.secs(t_l1) + "; " +
         (!m.locate_parcels
              ? count_of(m.parcels.size(), "parcel", "parcels") + " not located (each face takes its nearest site)"
              : fmt_count(c.located) + " of " + count_of(m.parcels.size(), "parcel", "parcels") + " located (" +
                    fmt_count(c.outside) + " outside, " + fmt_count(c.on_boundary) + " on a boundary, " +
                    fmt_count(c.shared) + " sharing a face; " + count_of(c.no_parcel, "face", "faces") +
                    " without parcel" +
                    (c.gaps ? ", " + fmt_count(c.gaps) + " of them split like infrastructure" : std::string()) +
                    (c.stray ? "; " + count_of(c.stray, "point", "points") + " in infrastructure ignored"
                             : std::string()) +
                    ")" + m.secs(t_all - t_l1)));
  if (!in_.extent.empty())
    m.note("M1 extent: " + count_of(in_.extent_rings, "ring", "rings") + "; " +
           count_of(c.outside_edges, "edge", "edges") + " outside it removed, " +
           count_of(c.clipped, "face", "faces") + " clipped by it");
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
  c.dangling = remove_dangling_without_trace(w);
  classify_extent(c);
  // the segments are in the arrangement now (32 bytes each, 3.4 per parcel)
  std::vector<std::array<int64_t, 4>>().swap(in_.segments);
  std::vector<std::array<double, 4>>().swap(in_.fine);
  std::vector<std::array<int64_t, 4>>().swap(in_.originals);
  std::vector<size_t>().swap(in_.rounded_first);
  std::vector<std::array<int64_t, 4>>().swap(in_.rounded_pieces);
  const double t_l1 = sw.seconds();
  number_faces();
  sort_parcels();
  if (m_.locate_parcels) {
    locate_parcels(c, w);
    attach_attributes(c, w);
  } else {
    c.no_parcel = m_.faces.size();
  }
  report_clipped(c);
  report(c, t_l1, sw.seconds());
}

}  // namespace ppc
