// ppc fuzzing: how fuzz bytes become inputs, and the properties checked on
// the results. Header-only; included by the libFuzzer targets
// (test/fuzz/fuzz_*.cpp) and by the regression test that replays the stored
// inputs (test/unit/fuzz_regress_test.cpp), so both run exactly the same code.
//
// check_wkb(bytes) and check_pipeline(bytes) return "" when every property
// held, otherwise a description of the first violation. An input error
// (PPC_EINPUT) is a correct answer; PPC_EINTERNAL (a C++ or CGAL exception
// that escaped a step), PPC_ENOMEM and any broken invariant are bugs.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include "ppc_core.h"
#include "wkb.h"

namespace ppc_fuzz {

// ---------------------------------------------------------------------------
// A little-endian EWKB encoder for what ppc::WkbWriter does not write
// (multi geometries, collections, Z, headers of the other types).
class Ewkb {
 public:
  std::vector<uint8_t> bytes;
  void u8(uint8_t v) { bytes.push_back(v); }
  void u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) bytes.push_back(static_cast<uint8_t>(v >> (8 * i)));
  }
  void f64(double v) {
    uint8_t b[8];
    std::memcpy(b, &v, 8);
    bytes.insert(bytes.end(), b, b + 8);
  }
  // type: base type; srid written when with_srid; z: EWKB Z flag
  void header(uint32_t type, int32_t srid, bool with_srid, bool z = false) {
    u8(1);
    u32(type | (with_srid ? 0x20000000u : 0u) | (z ? 0x80000000u : 0u));
    if (with_srid) u32(static_cast<uint32_t>(srid));
  }
  void points(const std::vector<ppc::XY>& pts, bool z = false) {
    u32(static_cast<uint32_t>(pts.size()));
    for (const ppc::XY& p : pts) {
      f64(p.x);
      f64(p.y);
      if (z) f64(1.5);
    }
  }
};

inline bool same_double(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

inline bool same_points(const std::vector<ppc::XY>& a, const std::vector<ppc::XY>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!same_double(a[i].x, b[i].x) || !same_double(a[i].y, b[i].y)) return false;
  return true;
}

// Writes a parsed geometry back: the core's writer where it has one, Ewkb
// otherwise. Z/M are not written (the reader drops them).
inline std::vector<uint8_t> write_back(const ppc::WkbGeometry& g) {
  ppc::WkbWriter w(g.srid);
  switch (g.type) {
    case 1:
      return w.point(g.points.empty() ? ppc::XY{std::nan(""), std::nan("")} : g.points[0]);
    case 2:
      return w.linestring(g.lines.empty() ? ppc::LineString{} : g.lines[0]);
    case 3:
      if (!g.polygons.empty()) return w.polygon(g.polygons[0]);
      break;  // POLYGON EMPTY: no rings (below)
    case 6:
      return w.multipolygon(g.polygons);
    default:
      break;
  }
  Ewkb e;
  e.header(g.type, g.srid, true);
  if (g.type == 4) {
    e.u32(static_cast<uint32_t>(g.points.size()));
    for (const ppc::XY& p : g.points) {
      e.header(1, 0, false);
      e.f64(p.x);
      e.f64(p.y);
    }
  } else if (g.type == 3) {
    e.u32(0);
  } else if (g.type == 5 || g.type == 7) {
    e.u32(static_cast<uint32_t>(g.points.size() + g.lines.size() + g.polygons.size()));
    for (const ppc::XY& p : g.points) {
      e.header(1, 0, false);
      e.f64(p.x);
      e.f64(p.y);
    }
    for (const ppc::LineString& l : g.lines) {
      e.header(2, 0, false);
      e.points(l);
    }
    for (const ppc::Polygon& p : g.polygons) {
      e.header(3, 0, false);
      e.u32(static_cast<uint32_t>(1 + p.holes.size()));
      e.points(p.shell);
      for (const auto& h : p.holes) e.points(h);
    }
  } else if (g.type == 17) {
    e.u32(0);  // TRIANGLE: no rings
  }
  // other types: the header alone (the reader does not walk their bodies)
  return e.bytes;
}

// ---------------------------------------------------------------------------
// fuzz_wkb: the (E)WKB reader on arbitrary bytes.
inline std::string check_wkb(const uint8_t* data, size_t size) {
  // The loader's entry points see the same bytes: they may refuse them
  // (PPC_EINPUT) but nothing else.
  bool parsed = false;
  ppc::WkbGeometry g;
  try {
    g = ppc::read_wkb(data, size);
    parsed = true;
  } catch (const ppc::InputError&) {
  } catch (const std::exception& e) {
    return std::string("read_wkb threw a non-InputError: ") + e.what();
  }
  if (ppc_ctx* ctx = ppc_ctx_new(0.001, 0)) {
    int rc_edge = ppc_add_edge(ctx, data, size, "row (0,1)");
    const char* pcs[] = {"1000AA"};
    int rc_parcel = ppc_add_parcel(ctx, "p", data, size, "41", 1, pcs, 1, "row (0,1)");
    std::string err = ppc_ctx_error(ctx);
    ppc_ctx_free(ctx);
    for (int rc : {rc_edge, rc_parcel})
      if (rc != PPC_OK && rc != PPC_EINPUT) return "ppc_add_edge/ppc_add_parcel returned " + std::to_string(rc) + ": " + err;
    if (!parsed && (rc_edge != PPC_EINPUT || rc_parcel != PPC_EINPUT))
      return "read_wkb refused the bytes but the loader accepted them";
  }
  if (!parsed) return {};

  // What parsed is well formed ...
  if (g.type < 1 || g.type > 17) return "parsed type out of range: " + std::to_string(g.type);
  size_t n_coords = g.points.size();
  for (const ppc::LineString& l : g.lines) {
    if (l.empty()) return "an empty linestring was kept";
    n_coords += l.size();
  }
  std::vector<const std::vector<ppc::XY>*> rings;
  for (const ppc::Polygon& p : g.polygons) {
    rings.push_back(&p.shell);
    for (const auto& h : p.holes) rings.push_back(&h);
  }
  for (const auto* r : rings) n_coords += r->size();
  // ... and took at least 16 bytes per coordinate: no count was trusted blindly.
  if (n_coords > size / 16) return "more coordinates than the bytes can hold";
  for (const auto* r : rings)
    for (const ppc::XY& p : *r)
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) return "non-finite ring coordinate accepted";
  for (const ppc::XY& p : g.points)
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return "non-finite point accepted";
  for (const ppc::LineString& l : g.lines)
    for (const ppc::XY& p : l)
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) return "non-finite line coordinate accepted";
  switch (g.type) {
    case 1:
      if (g.points.size() > 1 || !g.lines.empty()) return "POINT with more than one point";
      break;
    case 2:
      if (g.lines.size() > 1 || !g.points.empty()) return "LINESTRING with several lines";
      break;
    case 4:
      if (!g.lines.empty()) return "MULTIPOINT with lines";
      break;
    case 5:
      if (!g.points.empty() || !g.polygons.empty()) return "MULTILINESTRING with points or polygons";
      break;
    case 3:
      if (g.polygons.size() > 1 || !g.points.empty() || !g.lines.empty()) return "POLYGON with several parts";
      break;
    case 6:
      if (!g.points.empty() || !g.lines.empty()) return "MULTIPOLYGON with points or lines";
      break;
    case 7:
      break;
    default:
      if (!g.empty()) return "coordinates kept for type " + std::to_string(g.type);
  }

  // Round trip: write back, re-parse, same geometry; writing is canonical.
  std::vector<uint8_t> out = write_back(g);
  ppc::WkbGeometry h;
  try {
    h = ppc::read_wkb(out.data(), out.size());
  } catch (const std::exception& e) {
    return std::string("written WKB does not re-parse: ") + e.what();
  }
  if (h.type != g.type) return "round trip changed the type";
  if (h.srid != g.srid) return "round trip changed the SRID";
  if (h.has_z || h.has_m) return "round trip invented Z/M";
  if (!same_points(h.points, g.points)) return "round trip changed the points";
  if (h.lines.size() != g.lines.size()) return "round trip changed the number of lines";
  for (size_t i = 0; i < g.lines.size(); ++i)
    if (!same_points(h.lines[i], g.lines[i])) return "round trip changed line " + std::to_string(i);
  if (h.polygons.size() != g.polygons.size()) return "round trip changed the number of polygons";
  for (size_t i = 0; i < g.polygons.size(); ++i) {
    const ppc::Polygon &a = g.polygons[i], &b = h.polygons[i];
    if (!same_points(a.shell, b.shell) || a.holes.size() != b.holes.size()) return "round trip changed polygon " + std::to_string(i);
    for (size_t j = 0; j < a.holes.size(); ++j)
      if (!same_points(a.holes[j], b.holes[j])) return "round trip changed a hole of polygon " + std::to_string(i);
  }
  if (write_back(h) != out) return "writing is not canonical";
  return {};
}

// The region at (x, y) by brute force, as ppc_locate_many defines it: the
// lowest id of the regions whose rings the point lies on; else the lowest
// id of the regions it lies inside (crossing rule, exact orientation); else 0.
inline int32_t brute_region(const std::vector<std::pair<int32_t, ppc::MultiPolygon>>& regions, double x, double y) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  // INT32_MAX is a valid id: no sentinel
  bool any_touching = false, any_inside = false;
  int32_t touching = INT32_MAX, inside = INT32_MAX;
  for (const auto& [id, mp] : regions) {
    bool in = false, on = false;
    auto ring = [&](const std::vector<ppc::XY>& r) {
      for (size_t i = 0; i + 1 < r.size(); ++i) {
        const ppc::XY &a = r[i], &b = r[i + 1];
        auto o = CGAL::orientation(K::Point_2(a.x, a.y), K::Point_2(b.x, b.y), K::Point_2(x, y));
        if (o == CGAL::COLLINEAR && x >= std::min(a.x, b.x) && x <= std::max(a.x, b.x) && y >= std::min(a.y, b.y) &&
            y <= std::max(a.y, b.y))
          on = true;
        bool a_up = a.y > y, b_up = b.y > y;
        if (a_up != b_up && (b_up ? o == CGAL::LEFT_TURN : o == CGAL::RIGHT_TURN)) in = !in;
      }
    };
    for (const ppc::Polygon& p : mp) {
      ring(p.shell);
      for (const auto& h : p.holes) ring(h);
    }
    if (on) touching = std::min(touching, id), any_touching = true;
    else if (in) inside = std::min(inside, id), any_inside = true;
  }
  if (any_touching) return touching;
  return any_inside ? inside : 0;
}

// ---------------------------------------------------------------------------
// fuzz_pipeline: fuzz bytes -> a small cadastral input.
//
// Header (4 bytes; missing bytes read as 0; b3 bit 2 (without cancel): run
// again with a straight line from the lowest leftmost input point to far
// below and left of it added, which only dangles, and demand the same faces,
// edges and regions, byte for byte: issue 16, dangling edges leave no trace):
//   b0  bits 0-1 mode: 0 ppc_build_map, 1 ppc_build_map two_phase,
//                      2 ppc_skeletonize (M1, M2, faces),
//                      3 bit 6 clear: ppc_build_map skeletonize => false,
//                        bit 6 set:   ppc_faces (M1, faces)
//       bit 2 junctions (0 jones, 1 delucia-black)
//       bits 3-4 branches (0 closest, 1 shortest-edge, 2 none, 3 closest)
//       bit 5 branches_at_postcode_boundaries_only
//       bit 6 keep_triangles (mode 2)
//       bit 7 run again with every row and polyline reversed; compare outputs
//   b1  low nibble: steiner_spacing (kSteiner), high nibble: false2_max_area (kFalse2)
//   b2  bits 0-2 snap (kSnap), bits 3-5 coordinate offset (kOffset),
//       bits 6-7 == 3: cancel (the interrupt callback says stop at poll b3)
//   b3  with cancel: the poll that cancels; else bit 0: fine coordinates,
//       bit 1: split_multi (ppc_build_map modes: split faces with several postcodes)
//       bit 2: probe dangling (below), bit 3: an extent, the triangle of
//       the next three points (then the faces must cover it exactly),
//       bit 4: connect_parts (ppc_build_map modes: join region parts after M3)
//       bit 5: infrastructure by shape (bit 6 clear: 'shape', codes ignored;
//              set: 'both'); without bit 5, bit 6: buildings (a 2 x 2 m
//              footprint around each parcel's point; ppc_build_map modes
//              without two_phase)
// Then records until the bytes run out; op = first byte, op & 7:
//   0, 1  polyline of 2 + (op>>3 & 3) points (2 bytes each)
//   2     closed ring of 3 + (op>>3 & 3) points
//   3     rectangle x0 y0 x1 y1 (4 bytes)
//   4     MULTILINESTRING of two 2-point lines (8 bytes); op>>3 & 1: with Z
//   5, 6  parcel: point (2 bytes), attr, codes
//         attr bits 0-1 culture: 0 '11' other, 1 '41' road, 2 '89' water, 3 NULL
//         attr bits 2-3 number of postcodes, codes: 2 bits each into kCodes
//         op>>3 == 31: the id of the previous parcel (a duplicate id)
//   7     odd edge row, op>>3 & 7: 0 zero-length, 1 one point, 2 empty,
//         3 other SRID, 4 a POLYGON, else a polyline of 2 points
// A coordinate byte c is (c & 15) + kFrac[c >> 4] metres (plus the offset):
// a 16 x 16 grid, with a few off-grid values (1 mm, half, third) so that
// overlaps, T-junctions, points on edges and near-misses are frequent.
// With fine coordinates a coordinate is two bytes, a signed 16-bit number
// of 1/512 m (+-64 m): general positions, crossings with large denominators.
// At most kMaxSegments segments and kMaxParcels parcels are kept, and the
// Steiner spacing is raised so that there are at most kMaxSteiner Steiner
// points (the core allows 10,000 per edge; cost, not a bug).

constexpr double kSteiner[16] = {0, 0, 0, 0, 0.1, 0.25, 0.5, 1, 1.5, 2, 3, 5, 10, 15, 25, 0.3};
constexpr double kFalse2[16] = {0, 0, 0, 0, 0.01, 0.1, 0.5, 1, 2, 5, 10, 25, 50, 100, 0.25, 1000};
constexpr double kSnap[8] = {0.001, 0.001, 0.001, 0.01, 0.1, 0.5, 1, 2};
constexpr double kOffset[8] = {0, 0, 0, 0, 85000, -250000.5, 1e7, 123456.789};
constexpr double kFrac[16] = {0, 0, 0, 0, 0, 0, 0, 0, 0.5, 0.001, -0.001, 0.25, 1.0 / 3, 0.0005, 0.999, 0.1};
constexpr const char* kCodes[4] = {"1000AA", "1000AB", "2000AA", ""};
constexpr size_t kMaxSegments = 40;
constexpr size_t kMaxParcels = 12;
constexpr double kMaxSteiner = 5000;
constexpr int32_t kSrid = 28992;

struct EdgeIn {
  std::vector<std::vector<ppc::XY>> parts;  // one part: LINESTRING, else MULTILINESTRING
  bool multi = false, z = false;
  int32_t srid = kSrid;
  bool polygon = false;  // written as a POLYGON (refused)
};

struct ParcelIn {
  std::string id;
  ppc::XY at;
  int culture = 0;  // index into the culture table
  std::vector<std::string> postcodes;
};

struct Case {
  int mode = 0;
  bool two_phase = false, skeletonize = true, faces_only = false, check_order = false, split_multi = false;
  bool connect_parts = false;
  int infrastructure_mode = 0;  // ppc_set_infrastructure_mode
  bool buildings = false;
  ppc_skeleton_options opt{};
  double snap = 0.001;
  bool cancel = false;
  int cancel_at = 0;
  bool probe_dangling = false;  // b3 bit 2: run again with a dangling line added, demand the same map
  std::vector<ppc::XY> extent;  // b3 bit 3: a triangle (empty: no extent)
  std::vector<EdgeIn> edges;
  std::vector<ParcelIn> parcels;
};

class Bytes {
 public:
  Bytes(const uint8_t* d, size_t n) : d_(d), n_(n) {}
  bool more() const { return pos_ < n_; }
  uint8_t u8() { return pos_ < n_ ? d_[pos_++] : 0; }

 private:
  const uint8_t* d_;
  size_t n_, pos_ = 0;
};

inline Case decode(const uint8_t* data, size_t size) {
  Bytes in(data, size);
  Case c;
  uint8_t b0 = in.u8(), b1 = in.u8(), b2 = in.u8(), b3 = in.u8();
  c.mode = b0 & 3;
  c.two_phase = c.mode == 1;
  c.skeletonize = c.mode <= 2;
  c.faces_only = c.mode == 3 && (b0 & 0x40);
  c.check_order = (b0 & 0x80) != 0;
  c.opt.junctions = (b0 & 4) ? PPC_JUNCTIONS_DELUCIA_BLACK : PPC_JUNCTIONS_JONES;
  static const ppc_branches branches[4] = {PPC_BRANCHES_CLOSEST, PPC_BRANCHES_SHORTEST_EDGE, PPC_BRANCHES_NONE,
                                           PPC_BRANCHES_CLOSEST};
  c.opt.branches = branches[(b0 >> 3) & 3];
  // ppc_build_map(two_phase => true) branches at postcode boundaries only
  c.opt.branches_at_postcode_boundaries_only = ((b0 & 0x20) || c.two_phase) ? 1 : 0;
  c.opt.keep_triangles = (c.mode == 2 && (b0 & 0x40)) ? 1 : 0;
  c.opt.steiner_spacing = kSteiner[b1 & 15];
  c.opt.false2_max_area = kFalse2[b1 >> 4];
  c.snap = kSnap[b2 & 7];
  const double off = kOffset[(b2 >> 3) & 7];
  c.cancel = (b2 >> 6) == 3;
  c.cancel_at = b3;
  const bool fine = !c.cancel && (b3 & 1);
  c.split_multi = !c.cancel && (b3 & 2) && c.mode != 2 && !c.faces_only;
  c.connect_parts = !c.cancel && (b3 & 16) && c.mode != 2 && !c.faces_only;
  if (!c.cancel && (b3 & 32)) c.infrastructure_mode = (b3 & 64) ? 2 : 1;
  c.buildings = !c.cancel && !(b3 & 32) && (b3 & 64) && (c.mode == 0 || c.mode == 3) && !c.faces_only;
  // (not with an extent: a line dangling among the edges can cut the
  // extent's corner off)
  c.probe_dangling = !c.cancel && (b3 & 4) && !(b3 & 8);

  auto coord = [&]() {
    if (fine) {
      uint8_t lo = in.u8(), hi = in.u8();
      return off + static_cast<int16_t>(static_cast<uint16_t>(lo | hi << 8)) / 512.0;
    }
    uint8_t v = in.u8();
    return off + (v & 15) + kFrac[v >> 4];
  };
  auto point = [&]() {
    double x = coord();
    double y = coord();
    return ppc::XY{x, y};
  };
  if (!c.cancel && (b3 & 8))
    for (int i = 0; i < 3; ++i) c.extent.push_back(point());
  size_t segments = 0;
  auto keep = [&](EdgeIn e) {
    size_t n = 0;
    for (const auto& p : e.parts) n += p.empty() ? 0 : p.size() - 1;
    if (segments + n > kMaxSegments) return;
    segments += n;
    c.edges.push_back(std::move(e));
  };
  while (in.more()) {
    uint8_t op = in.u8();
    uint8_t arg = op >> 3;
    switch (op & 7) {
      case 0:
      case 1: {
        EdgeIn e;
        e.parts.emplace_back();
        for (int i = 0; i < 2 + (arg & 3); ++i) e.parts[0].push_back(point());
        keep(std::move(e));
        break;
      }
      case 2: {
        EdgeIn e;
        e.parts.emplace_back();
        for (int i = 0; i < 3 + (arg & 3); ++i) e.parts[0].push_back(point());
        e.parts[0].push_back(e.parts[0][0]);
        keep(std::move(e));
        break;
      }
      case 3: {
        ppc::XY a = point(), b = point();
        EdgeIn e;
        e.parts.push_back({a, {b.x, a.y}, b, {a.x, b.y}, a});
        keep(std::move(e));
        break;
      }
      case 4: {
        EdgeIn e;
        e.multi = true;
        e.z = (arg & 1) != 0;
        for (int k = 0; k < 2; ++k) {
          ppc::XY a = point(), b = point();
          e.parts.push_back({a, b});
        }
        keep(std::move(e));
        break;
      }
      case 5:
      case 6: {
        ParcelIn p;
        p.at = point();
        uint8_t attr = in.u8(), codes = in.u8();
        p.culture = attr & 3;
        for (int k = 0; k < ((attr >> 2) & 3); ++k) p.postcodes.push_back(kCodes[(codes >> (2 * k)) & 3]);
        if (arg == 31 && !c.parcels.empty())
          p.id = c.parcels.back().id;
        else
          p.id = "p" + std::to_string(c.parcels.size());
        if (c.parcels.size() < kMaxParcels) c.parcels.push_back(std::move(p));
        break;
      }
      default: {
        EdgeIn e;
        ppc::XY a = point();
        switch (arg & 7) {
          case 0: e.parts.push_back({a, a}); break;
          case 1: e.parts.push_back({a}); break;
          case 2: e.parts.emplace_back(); break;
          case 3: e.parts.push_back({a, point()}), e.srid = 4326; break;
          case 4: e.parts.push_back({a, point(), point(), a}), e.polygon = true; break;
          default: e.parts.push_back({a, point()}); break;
        }
        keep(std::move(e));
        break;
      }
    }
  }
  if (c.opt.steiner_spacing > 0) {
    double length = 0;
    for (const EdgeIn& e : c.edges)
      for (const auto& p : e.parts)
        for (size_t i = 0; i + 1 < p.size(); ++i) length += std::hypot(p[i + 1].x - p[i].x, p[i + 1].y - p[i].y);
    c.opt.steiner_spacing = std::max(c.opt.steiner_spacing, length / kMaxSteiner);
  }
  return c;
}

inline std::vector<uint8_t> edge_wkb(const EdgeIn& e) {
  Ewkb w;
  if (e.polygon) {
    w.header(3, e.srid, true);
    w.u32(1);
    w.points(e.parts[0]);
  } else if (!e.multi) {
    w.header(2, e.srid, true, e.z);
    w.points(e.parts[0], e.z);
  } else {
    w.header(5, e.srid, true, e.z);
    w.u32(static_cast<uint32_t>(e.parts.size()));
    for (const auto& p : e.parts) {
      w.header(2, 0, false, e.z);
      w.points(p, e.z);
    }
  }
  return w.bytes;
}

// ---- running a case through the C API, with the checks ----

struct Run {
  std::string violation;  // "" when all properties held
  bool complete = false;  // every step returned PPC_OK
  std::string dump;       // every output row, for the order check
  size_t rows_end = 0;    // dump.substr(0, rows_end): the faces, edges and regions (no anomalies, statistics)
  double dangling = 0;    // the statistic dangling_edges_removed
};

// PPC_FUZZ_VERBOSE=1 in the environment: print each step's result and the
// run's statistics to stderr (for reading what a stored input does).
inline bool verbose() {
  static const bool on = [] {
    const char* e = std::getenv("PPC_FUZZ_VERBOSE");
    return e != nullptr && e[0] != '\0' && e[0] != '0';
  }();
  return on;
}

struct CancelState {
  int left = 0;
};

inline int cancel_cb(void* arg) {
  CancelState* s = static_cast<CancelState*>(arg);
  return s->left-- <= 0 ? 1 : 0;
}
inline void progress_cb(void* arg, const char* line) {
  size_t* n = static_cast<size_t*>(arg);
  *n += std::strlen(line);
}

// WKB from the core must parse with the core's reader, with the map's SRID.
inline std::string parse_out(const uint8_t* wkb, size_t len, int32_t srid, ppc::WkbGeometry& g) {
  try {
    g = ppc::read_wkb(wkb, len);
  } catch (const std::exception& e) {
    return std::string("output WKB does not parse: ") + e.what();
  }
  if (g.srid != srid) return "output WKB has SRID " + std::to_string(g.srid);
  return {};
}

inline bool sorted_set(const char* const* s, int32_t n) {
  for (int32_t i = 0; i < n; ++i) {
    if (s[i] == nullptr || s[i][0] == '\0') return false;
    if (i > 0 && !(std::strcmp(s[i - 1], s[i]) < 0)) return false;
  }
  return true;
}

inline std::string join(const char* const* s, int32_t n) {
  std::string r;
  for (int32_t i = 0; i < n; ++i) r += std::string(i ? "," : "") + s[i];
  return r;
}

inline void put(std::string& d, const std::string& s) { d += s, d += '|'; }
inline void put(std::string& d, double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g|", v);
  d += buf;
}
inline void put(std::string& d, const uint8_t* b, size_t n) {
  d.append(reinterpret_cast<const char*>(b), n);
  d += '|';
}

inline Run run_case(const Case& c, bool reversed) {
  Run run;
  std::string& v = run.violation;
  if (verbose())
    std::fprintf(stderr, "case%s: mode %d, %zu edge rows, %zu parcels, snap %g, steiner %g, false2 %g, junctions %d, "
                 "branches %d%s%s%s\n",
                 reversed ? " (reversed rows)" : "", c.mode, c.edges.size(), c.parcels.size(), c.snap,
                 c.opt.steiner_spacing, c.opt.false2_max_area, c.opt.junctions, c.opt.branches,
                 c.opt.branches_at_postcode_boundaries_only ? ", at postcode boundaries" : "",
                 c.cancel ? ", cancel" : "", c.check_order ? ", order check" : "");
  ppc_ctx* ctx = ppc_ctx_new(c.snap, 0);
  if (!ctx) {
    v = "ppc_ctx_new returned NULL";
    return run;
  }
  CancelState cs{c.cancel_at};
  size_t progress_chars = 0;
  // The two callbacks share one argument: cancel runs without progress lines.
  if (c.cancel)
    ppc_ctx_set_callbacks(ctx, cancel_cb, nullptr, &cs);
  else
    ppc_ctx_set_callbacks(ctx, nullptr, progress_cb, &progress_chars);

  // Returns true to go on; sets the violation on a bug.
  auto ok = [&](int rc, const char* step) {
    if (verbose()) std::fprintf(stderr, "  %s -> %d %s\n", step, rc, ppc_ctx_error(ctx));
    if (rc == PPC_OK) return true;
    if (rc == PPC_EINPUT) {
      if (ppc_ctx_error(ctx)[0] == '\0') v = std::string(step) + ": PPC_EINPUT without a message";
      return false;
    }
    if (rc == PPC_ECANCEL && c.cancel) return false;
    v = std::string(step) + " returned " + std::to_string(rc) + ": " + ppc_ctx_error(ctx);
    return false;
  };
  auto finish = [&]() {
    ppc_ctx_free(ctx);
    return run;
  };

  // ---- input rows ----
  std::vector<EdgeIn> edges = c.edges;
  std::vector<ParcelIn> parcels = c.parcels;
  if (reversed) {
    std::reverse(edges.begin(), edges.end());
    std::reverse(parcels.begin(), parcels.end());
    for (EdgeIn& e : edges) {
      if (e.polygon) continue;
      std::reverse(e.parts.begin(), e.parts.end());
      for (auto& p : e.parts) std::reverse(p.begin(), p.end());
    }
  }
  static const char* const cultures[4] = {"11", "41", "89", nullptr};
  static const int infra[4] = {0, 1, 1, 0};
  if (!ok(ppc_set_infrastructure_mode(ctx, c.infrastructure_mode), "ppc_set_infrastructure_mode")) return finish();
  for (size_t i = 0; i < edges.size(); ++i) {
    std::vector<uint8_t> w = edge_wkb(edges[i]);
    std::string ref = "row (0," + std::to_string(i + 1) + ")";
    if (!ok(ppc_add_edge(ctx, w.data(), w.size(), ref.c_str()), "ppc_add_edge")) return finish();
  }
  for (size_t i = 0; i < parcels.size(); ++i) {
    const ParcelIn& p = parcels[i];
    std::vector<uint8_t> w = ppc::WkbWriter(kSrid).point(p.at);
    std::vector<const char*> pcs;
    for (const std::string& s : p.postcodes) pcs.push_back(s.c_str());
    std::string ref = "row (1," + std::to_string(i + 1) + ")";
    if (!ok(ppc_add_parcel(ctx, p.id.c_str(), w.data(), w.size(), cultures[p.culture], infra[p.culture], pcs.data(),
                           static_cast<int>(pcs.size()), ref.c_str()),
            "ppc_add_parcel"))
      return finish();
  }

  if (c.buildings && ppc_ctx_srid(ctx) == kSrid)
    for (size_t i = 0; i < parcels.size(); ++i) {
      const ppc::XY& a = parcels[i].at;
      ppc::Polygon sq;
      sq.shell = {{a.x - 1, a.y - 1}, {a.x + 1, a.y - 1}, {a.x + 1, a.y + 1}, {a.x - 1, a.y + 1}, {a.x - 1, a.y - 1}};
      std::vector<uint8_t> w = ppc::WkbWriter(kSrid).polygon(sq);
      std::string ref = "row (2," + std::to_string(i + 1) + ")";
      if (!ok(ppc_add_building(ctx, parcels[i].id.c_str(), w.data(), w.size(), ref.c_str()), "ppc_add_building"))
        return finish();
    }

  if (!c.extent.empty()) {
    ppc::Polygon tri;
    tri.shell = {c.extent[0], c.extent[1], c.extent[2], c.extent[0]};
    std::vector<uint8_t> w = ppc::WkbWriter(kSrid).polygon(tri);
    if (!ok(ppc_add_extent(ctx, w.data(), w.size(), "the extent"), "ppc_add_extent")) return finish();
  }

  // ---- the steps, as src/pg runs them (src/core/pipeline.cpp) ----
  ppc_pipeline pl;
  ppc_pipeline_init(&pl, c.faces_only ? PPC_UNTIL_FACES : c.mode == 2 ? PPC_UNTIL_SKELETON : PPC_UNTIL_MAP);
  pl.skeletonize = c.skeletonize;
  pl.two_phase = c.two_phase;
  pl.split_multi = c.split_multi;
  pl.connect_parts = c.connect_parts;
  pl.infrastructure_by_shape = c.infrastructure_mode != 0;
  pl.buildings = c.buildings;
  pl.skeleton = c.opt;
  const int32_t srid = ppc_ctx_srid(ctx);
  double m1_faces = -1;
  for (int more = 1; more;) {
    const char* step = nullptr;
    const int rc = ppc_pipeline_step(ctx, &pl, &more, &step);
    if (!ok(rc, step ? step : "ppc_pipeline_step")) return finish();
    if (step && std::strcmp(step, "M1 load") == 0) {
      for (size_t i = 0; i < ppc_stat_count(ctx); ++i) {
        const char* name;
        double val;
        ppc_stat_get(ctx, i, &name, &val);
        if (std::strcmp(name, "faces") == 0) m1_faces = val;
      }
      if (m1_faces < 0) {
        v = "M1 reported no face count";
        return finish();
      }
    }
  }
  const bool map = pl.until == PPC_UNTIL_MAP;
  run.complete = true;
  std::string& d = run.dump;
  ppc::WkbGeometry g;
  auto fail = [&](const std::string& what, size_t i) {
    v = what + " (row " + std::to_string(i) + ")";
    return finish();
  };

  // ---- skeleton rows ----
  if (c.skeletonize && !c.faces_only) {
    for (size_t i = 0; i < ppc_skeleton_count(ctx); ++i) {
      ppc_skeleton_row r;
      ppc_skeleton_get(ctx, i, &r);
      std::string kind = r.kind ? r.kind : "";
      if (!(v = parse_out(r.wkb, r.wkb_len, srid, g)).empty()) return fail("skeleton: " + v, i);
      if (r.source_face_id < 1 || r.source_face_id > m1_faces) return fail("skeleton row names no M1 face", i);
      if (kind == "skeleton" || kind == "branch") {
        if (g.type != 2 || g.lines.size() != 1 || g.lines[0].size() != 2) return fail("skeleton row is no segment", i);
        if (kind == "branch" ? r.triangle_type != -1 : (r.triangle_type < 0 || r.triangle_type > 2))
          return fail("skeleton row with triangle type " + std::to_string(r.triangle_type), i);
      } else if (kind == "triangle") {
        if (!c.opt.keep_triangles) return fail("triangle rows without keep_triangles", i);
        if (g.type != 3 || r.triangle_type < 0 || r.triangle_type > 4) return fail("bad triangle row", i);
      } else {
        return fail("skeleton row of kind '" + kind + "'", i);
      }
      put(d, kind), put(d, r.source_face_id), put(d, r.triangle_type), put(d, r.wkb, r.wkb_len);
    }
  }

  // ---- faces ----
  const size_t n_faces = ppc_face_count(ctx);
  std::map<std::string, std::pair<int32_t, double>> faces_of_set;  // postcode set -> faces, sum of q
  double face_area = 0, q_sum = 0;
  for (size_t i = 0; i < n_faces; ++i) {
    ppc_face_row r;
    ppc_face_get(ctx, i, &r);
    if (r.face_id != static_cast<int32_t>(i + 1)) return fail("face ids are not 1..n in order", i);
    if (!(v = parse_out(r.wkb, r.wkb_len, srid, g)).empty()) return fail("face: " + v, i);
    if (g.type != 3 && g.type != 6) return fail("face geometry is a " + std::string(ppc::wkb_type_name(g.type)), i);
    std::string origin = r.origin ? r.origin : "";
    if (origin != "addressed" && origin != "unaddressed" && origin != "infrastructure" && origin != "no_parcel")
      return fail("face origin '" + origin + "'", i);
    if ((origin == "no_parcel") != (r.parcel_id == nullptr)) return fail("face origin and parcel disagree", i);
    // infrastructure faces are infrastructure parcels' faces, and faces
    // without parcel of at least gap_area m² (split like them; their parts
    // may be smaller)
    if ((origin == "infrastructure") != (r.is_infrastructure != 0) && !(origin == "no_parcel" && r.is_infrastructure))
      return fail("face origin and infrastructure disagree", i);
    if (r.n_postcodes < 0 || (r.n_postcodes > 0 && !sorted_set(r.postcodes, r.n_postcodes)))
      return fail("face postcodes are not a sorted set", i);
    if ((r.n_postcodes > 0) != (r.iteration >= 0)) return fail("face postcode and iteration disagree", i);
    // M1 gives the postcodes of a face's parcels (round 0); M3 gives rounds >= 1
    if (origin == "addressed" && r.iteration != 0) return fail("addressed face not from round 0", i);
    if ((origin == "unaddressed" || origin == "no_parcel") && r.iteration == 0)
      return fail("face without parcel postcode in round 0", i);
    double q = r.n_postcodes > 0 ? 1 / std::sqrt(double(r.iteration) + 1) : 0;
    if (!(std::fabs(r.q - q) <= 1e-12)) return fail("face Q is not 1/sqrt(i+1)", i);
    if (!std::isfinite(r.area)) return fail("face area is not finite", i);
    if (r.source_face_id < 0 || r.source_face_id > m1_faces) return fail("face names no M1 face", i);
    std::string set = join(r.postcodes, r.n_postcodes);
    faces_of_set[set].first += 1;
    faces_of_set[set].second += r.q;
    face_area += r.area;
    q_sum += r.q;
    put(d, r.face_id), put(d, r.parcel_id ? r.parcel_id : "-"), put(d, r.culture ? r.culture : "-"), put(d, set);
    put(d, origin), put(d, r.iteration), put(d, r.parent), put(d, r.source_face_id), put(d, r.q), put(d, r.area);
    put(d, r.wkb, r.wkb_len);
    if (verbose() && !g.polygons.empty() && !g.polygons[0].shell.empty())
      std::fprintf(stderr, "  face %d %s %s iteration %d source %d area %.17g from (%g %g), %zu points\n", r.face_id,
                   r.parcel_id ? r.parcel_id : "-", set.c_str(), r.iteration, r.source_face_id, r.area,
                   g.polygons[0].shell[0].x, g.polygons[0].shell[0].y, g.polygons[0].shell.size());
  }
  if (n_faces != static_cast<size_t>(m1_faces) && !c.skeletonize && !c.split_multi)
    return fail("faces appeared without M2 or a split", n_faces);
  if (!c.extent.empty()) {
    // the faces cover the extent (snapped to the grid) exactly: it never
    // moves, whatever crosses it
    int64_t gx[3], gy[3];
    for (int i = 0; i < 3; ++i) gx[i] = std::llround(c.extent[i].x / c.snap), gy[i] = std::llround(c.extent[i].y / c.snap);
    const double twice = std::fabs(double((gx[1] - gx[0]) * (gy[2] - gy[0]) - (gx[2] - gx[0]) * (gy[1] - gy[0])));
    const double want = twice / 2 * c.snap * c.snap;
    // The faces' areas are doubles of shoelace sums in local coordinates
    // (below 10^6 units plus the span from the origin): where an edge meets
    // the extent between grid points its vertex has fraction bits, and each
    // product rounds. A moved extent would miss by about half a grid unit
    // times its length, far more.
    double span = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        span = std::max({span, std::fabs(c.extent[i].x - c.extent[j].x), std::fabs(c.extent[i].y - c.extent[j].y)});
    const double mag = 2e6 * c.snap + span;
    const double tol = 1e-9 * std::max(1.0, want) + 64.0 * double(n_faces + 1) * mag * mag * std::ldexp(1.0, -52);
    if (!(std::fabs(face_area - want) <= tol))
      return fail("the faces do not cover the extent: " + std::to_string(face_area) + " of " + std::to_string(want) + " m²", 0);
  }

  // ---- edges ----
  if (map) {
    int32_t prev_left = -1, prev_right = -1;
    for (size_t i = 0; i < ppc_edge_count(ctx); ++i) {
      ppc_edge_row r;
      ppc_edge_get(ctx, i, &r);
      if (!(v = parse_out(r.wkb, r.wkb_len, srid, g)).empty()) return fail("edge: " + v, i);
      if (verbose() && g.type == 2 && !g.lines.empty()) {
        std::fprintf(stderr, "  edge %d|%d %s:", r.left_face, r.right_face, r.kind ? r.kind : "-");
        for (const ppc::XY& q : g.lines[0]) std::fprintf(stderr, " (%g %g)", q.x, q.y);
        std::fprintf(stderr, "\n");
      }
      // a chain of segments: at least one, no repeated point in a row; a
      // closed chain (a ring) has at least three; an open one runs from
      // its lexicographically smaller end (by x, see below)
      if (g.type != 2 || g.lines.size() != 1 || g.lines[0].size() < 2) return fail("edge is no line", i);
      {
        const auto& l = g.lines[0];
        for (size_t k = 1; k < l.size(); ++k)
          if (l[k].x == l[k - 1].x && l[k].y == l[k - 1].y) return fail("edge repeats a point", i);
        const bool closed = l.front().x == l.back().x && l.front().y == l.back().y;
        if (closed && l.size() < 4) return fail("closed edge of fewer than three segments", i);
        // (the core orders the exact local points; in output coordinates two
        // x a few ulps apart may print equal, so only a clear reversal counts)
        const double tol = 1e-9 * (1 + std::fabs(l.front().x));
        if (!closed && l.front().x > l.back().x + tol) return fail("edge does not run from its smaller end", i);
      }
      if (r.left_face < 0 || r.right_face < 0 || r.left_face > int32_t(n_faces) || r.right_face > int32_t(n_faces))
        return fail("edge names no face", i);
      if (r.left_face == r.right_face) return fail("edge with the same face on both sides", i);
      if (std::make_pair(r.left_face, r.right_face) < std::make_pair(prev_left, prev_right))
        return fail("edges are not ordered by (left, right)", i);
      prev_left = r.left_face, prev_right = r.right_face;
      std::string kind = r.kind ? r.kind : "";
      if (kind != "boundary" && kind != "skeleton" && !(kind == "split" && c.split_multi))
        return fail("edge kind '" + kind + "'", i);
      put(d, r.left_face), put(d, r.right_face), put(d, kind), put(d, r.wkb, r.wkb_len);
    }
  }

  // ---- regions ----
  bool split_failed = false;
  for (size_t i = 0; i < ppc_anomaly_count(ctx); ++i) {
    ppc_anomaly_row a;
    ppc_anomaly_get(ctx, i, &a);
    if (std::strcmp(a.kind, "split_failed") == 0) split_failed = true;
  }
  if (map) {
    const size_t n_regions = ppc_region_count(ctx);
    if (n_faces > 0 && n_regions == 0) return fail("faces but no region", 0);
    int32_t sum_faces = 0;
    double region_area = 0;
    std::vector<std::pair<int32_t, ppc::MultiPolygon>> region_polys;
    for (size_t i = 0; i < n_regions; ++i) {
      ppc_region_row r;
      ppc_region_get(ctx, i, &r);
      if (r.region_id != static_cast<int32_t>(i + 1)) return fail("region ids are not 1..n", i);
      if (!(v = parse_out(r.wkb, r.wkb_len, srid, g)).empty()) return fail("region: " + v, i);
      region_polys.emplace_back(r.region_id, g.polygons);
      if (g.type != 6) return fail("region geometry is no MULTIPOLYGON", i);
      if (r.n_postcodes < 0 || (r.n_postcodes > 0 && !sorted_set(r.postcodes, r.n_postcodes)))
        return fail("region postcodes are not a sorted set", i);
      if (r.n_postcodes == 0 && i + 1 != n_regions) return fail("the region without postcode is not last", i);
      if (c.split_multi && r.n_postcodes > 1 && !split_failed) return fail("split_multi left a region of several postcodes", i);
      std::string set = join(r.postcodes, r.n_postcodes);
      auto it = faces_of_set.find(set);
      if (it == faces_of_set.end()) return fail("region of a postcode set no face has", i);
      if (r.n_faces != it->second.first) return fail("region face count differs from its faces", i);
      if (r.n_faces < 1 || r.n_parts < 1) return fail("region without faces or parts", i);
      if (r.n_addressed < 0 || r.n_assigned < 0 || r.n_addressed + r.n_assigned != (r.n_postcodes > 0 ? r.n_faces : 0))
        return fail("region addressed + assigned != faces", i);
      if (r.n_postcodes > 0 ? !(r.q > 0 && r.q <= 1) : r.q != 0) return fail("region Q out of (0,1]", i);
      if (!(std::fabs(r.q - it->second.second / r.n_faces) <= 1e-9)) return fail("region Q is not its faces' mean", i);
      if (!std::isfinite(r.area)) return fail("region area is not finite", i);
      sum_faces += r.n_faces;
      region_area += r.area;
      faces_of_set.erase(it);
      put(d, set), put(d, r.n_faces), put(d, r.n_addressed), put(d, r.n_assigned), put(d, r.n_parts), put(d, r.q);
      put(d, r.area), put(d, r.wkb, r.wkb_len);
    }
    if (!faces_of_set.empty()) return fail("a postcode set of faces has no region", 0);
    if (sum_faces != static_cast<int32_t>(n_faces)) return fail("regions do not hold every face once", 0);
    if (!(std::fabs(region_area - face_area) <= 1e-9 * std::max(1.0, face_area)))
      return fail("regions do not cover the faces' area", 0);
    double mq = ppc_map_q(ctx);
    if (!(mq >= 0 && mq <= 1)) return fail("map Q out of [0,1]", 0);
    if (!(std::fabs(mq - (n_faces ? q_sum / double(n_faces) : 0)) <= 1e-9)) return fail("map Q is not the faces' mean", 0);
    put(d, mq);

    // ---- batch reverse geocoding over these regions (locate.h) ----
    if (!c.cancel) {
      for (size_t i = 0; i < n_regions; ++i) {
        ppc_region_row r;
        ppc_region_get(ctx, i, &r);
        if (ppc_locator_add_region(ctx, r.region_id, r.wkb, r.wkb_len, "fuzz") != PPC_OK)
          return fail(std::string("the locator refused a region: ") + ppc_ctx_error(ctx), i);
      }
      if (ppc_locator_build(ctx) != PPC_OK) return fail(std::string("locator build: ") + ppc_ctx_error(ctx), 0);
      // (at most 600 probes: the brute force is quadratic, and the fuzzer's speed matters)
      size_t k = 0;
      auto probe = [&](double x, double y) {
        return ++k > 600 || ppc_locator_find(ctx, x, y) == brute_region(region_polys, x, y);
      };
      for (const ParcelIn& p : c.parcels)
        if (!probe(p.at.x, p.at.y)) return fail("the locator disagrees at a parcel point", k);
      for (const auto& [id, mp] : region_polys)
        for (const ppc::Polygon& p : mp) {
          std::vector<const std::vector<ppc::XY>*> rings{&p.shell};
          for (const auto& h : p.holes) rings.push_back(&h);
          for (const auto* r : rings) {
            for (size_t j = 0; j + 1 < r->size(); ++j) {
              const ppc::XY &a = (*r)[j], &b = (*r)[j + 1];
              if (!probe(a.x, a.y)) return fail("the locator disagrees at a region vertex", k);
              if (!probe((a.x + b.x) / 2, (a.y + b.y) / 2)) return fail("the locator disagrees at an edge midpoint", k);
              if (!probe(a.x - 0.37, a.y)) return fail("the locator disagrees left of a vertex", k);
            }
          }
        }
    }
  }

  // ---- anomalies and statistics ----
  run.rows_end = d.size();
  for (size_t i = 0; i < ppc_anomaly_count(ctx); ++i) {
    ppc_anomaly_row r;
    ppc_anomaly_get(ctx, i, &r);
    if (!r.kind || !r.kind[0] || !r.detail) return fail("anomaly without kind or detail", i);
    if (r.face_id < 0 || r.face_id > std::max<double>(m1_faces, double(n_faces))) return fail("anomaly names no face", i);
    if (r.wkb && !(v = parse_out(r.wkb, r.wkb_len, srid, g)).empty()) return fail("anomaly: " + v, i);
    put(d, r.kind), put(d, r.parcel_id ? r.parcel_id : "-"), put(d, r.face_id), put(d, r.detail);
    if (r.wkb) put(d, r.wkb, r.wkb_len);
  }
  for (size_t i = 0; i < ppc_stat_count(ctx); ++i) {
    const char* name;
    double val;
    ppc_stat_get(ctx, i, &name, &val);
    if (!name || !name[0] || !std::isfinite(val) || val < 0) return fail("bad statistic", i);
    // timings (seconds_*, max_poll_gap_*) differ from run to run; how S2.5
    // split the faces (split_in_place, S25_*) differs between its two ways
    const bool timing = std::strncmp(name, "seconds", 7) == 0 || std::strncmp(name, "max_poll_gap", 12) == 0 ||
                        std::strncmp(name, "memory_mb", 9) == 0 ||
                        std::strcmp(name, "split_in_place") == 0 || std::strncmp(name, "S25_", 4) == 0;
    if (!timing) put(d, name), put(d, val);
    if (std::strcmp(name, "dangling_edges_removed") == 0) run.dangling = val;
    if (verbose() && val != 0 && !timing) std::fprintf(stderr, "  %s = %g\n", name, val);
  }
  if (verbose())
    for (size_t i = 0; i < ppc_anomaly_count(ctx); ++i) {
      ppc_anomaly_row r;
      ppc_anomaly_get(ctx, i, &r);
      std::fprintf(stderr, "  anomaly %s %s face %d: %s\n", r.kind, r.parcel_id ? r.parcel_id : "-", r.face_id, r.detail);
    }
  return finish();
}

// fuzz_pipeline: decode, run; with bit 7 of b0, run again on the reversed
// rows and demand the same output (README: "the same rows in any order give
// byte-identical output"); with M2, run again with S2.5 by the sweep and
// demand the same output as in place.
// With PPC_FUZZ_VERBOSE: where two dumps first differ (bytes escaped).
inline void show_difference(const std::string& a, const std::string& b) {
  if (!verbose()) return;
  size_t i = 0;
  while (i < a.size() && i < b.size() && a[i] == b[i]) ++i;
  const size_t from = i > 80 ? i - 80 : 0;
  auto shown = [&](const std::string& d) {
    std::string out;
    char buf[8];
    for (unsigned char ch : d.substr(from, 160)) {
      if (ch >= 32 && ch < 127)
        out += char(ch);
      else
        std::snprintf(buf, sizeof buf, "\\x%02x", ch), out += buf;
    }
    return out;
  };
  std::fprintf(stderr, "first difference at byte %zu:\n  %s\n  %s\n", i, shown(a).c_str(), shown(b).c_str());
}

inline std::string check_pipeline(const uint8_t* data, size_t size) {
  Case c = decode(data, size);
  Run a = run_case(c, false);
  if (!a.violation.empty()) return a.violation;
  if (c.check_order && !c.cancel) {
    Run b = run_case(c, true);
    if (!b.violation.empty()) return "reversed rows: " + b.violation;
    if (a.complete != b.complete) return "reversed rows: a step failed in one order only";
    if (a.dump != b.dump) {
      show_difference(a.dump, b.dump);
      return "reversed rows give a different output";
    }
  }
  if (c.probe_dangling && a.complete && a.dangling == 0 && !c.parcels.empty() && !c.edges.empty()) {
    // From the lowest of the leftmost input points, down and to the left:
    // every other point of the line lies left of all input, so it touches
    // the input at that one point and can split no face. (A line from a
    // parcel's point, as before, crossed other faces when the point lay
    // outside its own: a real cut, not a dangling line.)
    Case p = c;
    bool any = false;
    ppc::XY from{0, 0};
    for (const EdgeIn& e : c.edges)
      for (const auto& part : e.parts)
        for (const ppc::XY& q : part)
          if (!any || q.x < from.x || (q.x == from.x && q.y < from.y)) from = q, any = true;
    if (!any) return {};
    EdgeIn probe;
    probe.parts.push_back({from, {from.x - 1000.37, from.y - 713.71}});
    p.edges.push_back(probe);
    Run b = run_case(p, false);
    if (!b.violation.empty()) return "with a dangling line: " + b.violation;
    if (b.complete && a.dump.compare(0, a.rows_end, b.dump, 0, b.rows_end) != 0) {
      show_difference(a.dump.substr(0, a.rows_end), b.dump.substr(0, b.rows_end));
      return "a dangling line changed the map";
    }
  }
  if (c.skeletonize && !c.cancel && a.complete) {
    // S2.5 in place and by the sweep: the same faces, edges and regions
    Case s = c;
    s.opt.force_sweep = 1;
    Run b = run_case(s, false);
    if (!b.violation.empty()) return "S2.5 by the sweep: " + b.violation;
    if (!b.complete) return "S2.5 by the sweep: a step failed that passed in place";
    if (a.dump != b.dump) {
      show_difference(a.dump, b.dump);
      return "S2.5 in place and by the sweep give different output";
    }
  }
  return {};
}

}  // namespace ppc_fuzz
