// ppc fuzzing: the stored-map reader, i.e. the batch region locator
// (src/core/locate.h) fed hand-written ppc.map_region rows through the C
// API in the order src/pg/locate.c calls it. Header-only; included by
// fuzz_locator.cpp and by the regression test (fuzz_regress_test.cpp).
//
// check_locator(bytes) returns "" when every property held, otherwise a
// description of the first violation:
// - ppc_locator_add_region returns PPC_OK for a POLYGON/MULTIPOLYGON that
//   read_wkb parses and region_id > 0, PPC_EINPUT for anything else;
// - ppc_locator_build returns PPC_OK (PPC_EMEMLIMIT too when a memory
//   ceiling is set);
// - ppc_locator_find answers every point as brute_region does over the
//   accepted rows (rings closed, as the locator closes them), 0 for a
//   non-finite point.
//
// Bytes (missing bytes read as 0):
//   b0  bits 0-1 memory ceiling: 0, 3 none, 1 4 GB (ppc.max_memory's
//       default), 2 b1 * 16 bytes (a one-cell grid or PPC_EMEMLIMIT)
//       bit 2: the last (b1 & 31) * 16 bytes are query points (raw
//       doubles: NaN, infinities, anything), not rows
//   b1  the small ceiling's factor; the number of query points
// Then up to kMaxRows rows; op = first byte:
//   bits 0-1 region_id: 0 1 + (next byte & 7), 1 the next 4 bytes (any
//            int32), 2 INT32_MAX, 3 by the next byte: 0, -1, INT32_MIN or
//            -(byte)
//   bits 2-3 geometry: 0 garbage (next byte = length, then the bytes),
//            1 grid polygons, 2 polygons of raw doubles, 3 a zig-zag ring
//   bit 4    MULTIPOLYGON (kinds 1, 2)
//   bit 5    rings left unclosed (kinds 1, 2, 3)
//   bits 6-7 kind 1: scale and offset of the grid (kScale, kShift)
// Kind 1: byte p: 1 + (p & 1) polygons of 1 + (p >> 1 & 1) rings; each
//   ring: byte n, (n & 15) points, 2 bytes each: a coordinate byte c is
//   (c & 15) + kFrac[c >> 4], as in fuzz_pipeline.
// Kind 2: byte p as in kind 1; each ring: byte n, (n & 7) points of 16
//   bytes (two doubles, as read).
// Kind 3: bytes n0 n1: 2 + (n0 | n1 << 8) % kMaxZigzag points alternating
//   between the corners (0, 0) and (w, h) of a box (w, h: next bytes + 1),
//   each pulled in by 1e-4 per point, as issue 15's crash.
// Query points: every vertex, every edge's midpoint, points left and right
// of each vertex on its horizontal line (the half-open rule), the corners of
// the bounding box, and random points in and around it (a generator seeded
// by the bytes); at most kMaxQueries of them.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "fuzz_inputs.h"
#include "ppc_core.h"
#include "wkb.h"

namespace ppc_fuzz {

constexpr size_t kMaxRows = 8;
constexpr size_t kMaxZigzag = 400;
constexpr size_t kMaxQueries = 250;
constexpr double kScale[4] = {1, 1, 1e-3, 1e298};
constexpr double kShift[4] = {0, 155000.5, -1e7, -3e299};

struct LocatorRow {
  int32_t id = 0;
  std::vector<uint8_t> wkb;
};

struct LocatorCase {
  int64_t memory_limit = 0;
  std::vector<LocatorRow> rows;
  std::vector<ppc::XY> queries;  // from the bytes (b0 bit 2)
};

inline LocatorCase decode_locator(const uint8_t* data, size_t size) {
  LocatorCase c;
  const uint8_t b0 = size > 0 ? data[0] : 0, b1 = size > 1 ? data[1] : 0;
  const size_t tail = (b0 & 4) ? std::min<size_t>(size_t(b1 & 31) * 16, size > 2 ? size - 2 : 0) : 0;
  Bytes in(data, size - tail);
  in.u8(), in.u8();
  if ((b0 & 3) == 1) c.memory_limit = int64_t(4) << 30;
  if ((b0 & 3) == 2) c.memory_limit = int64_t(b1) * 16 + 1;
  auto f64 = [&] {
    uint8_t b[8];
    for (uint8_t& x : b) x = in.u8();
    double v;
    std::memcpy(&v, b, 8);
    return v;
  };
  while (in.more() && c.rows.size() < kMaxRows) {
    const uint8_t op = in.u8();
    LocatorRow r;
    switch (op & 3) {
      case 0: r.id = 1 + (in.u8() & 7); break;
      case 1: {
        uint32_t v = 0;
        for (int k = 0; k < 4; ++k) v |= uint32_t(in.u8()) << (8 * k);
        r.id = static_cast<int32_t>(v);
        break;
      }
      case 2: r.id = INT32_MAX; break;
      default: {
        const uint8_t b = in.u8();
        r.id = b == 0 ? 0 : b == 1 ? -1 : b == 2 ? INT32_MIN : -int32_t(b);
        break;
      }
    }
    const int kind = (op >> 2) & 3;
    const bool multi = op & 0x10, open = op & 0x20;
    if (kind == 0) {
      const uint8_t n = in.u8();
      for (int k = 0; k < n; ++k) r.wkb.push_back(in.u8());
      c.rows.push_back(std::move(r));
      continue;
    }
    std::vector<std::vector<std::vector<ppc::XY>>> polys;  // polygon -> rings
    if (kind == 3) {
      const size_t n = 2 + (size_t(in.u8()) | size_t(in.u8()) << 8) % kMaxZigzag;
      const double w = 1 + in.u8(), h = 1 + in.u8();
      std::vector<ppc::XY> ring;
      for (size_t k = 0; k < n; ++k)
        ring.push_back(k % 2 ? ppc::XY{w - double(k) * 1e-4, h} : ppc::XY{double(k) * 1e-4, 0});
      if (!open) ring.push_back(ring.front());
      polys.push_back({ring});
    } else {
      const uint8_t p = in.u8();
      const double scale = kScale[op >> 6], shift = kShift[op >> 6];
      for (int i = 0; i < 1 + (p & 1); ++i) {
        polys.emplace_back();
        for (int j = 0; j < 1 + ((p >> 1) & 1); ++j) {
          std::vector<ppc::XY> ring;
          const uint8_t n = in.u8();
          for (int k = 0; k < (kind == 1 ? (n & 15) : (n & 7)); ++k) {
            if (kind == 1) {
              const uint8_t cx = in.u8(), cy = in.u8();
              ring.push_back({((cx & 15) + kFrac[cx >> 4]) * scale + shift, ((cy & 15) + kFrac[cy >> 4]) * scale + shift});
            } else {
              const double x = f64(), y = f64();
              ring.push_back({x, y});
            }
          }
          if (!open && !ring.empty()) ring.push_back(ring.front());
          polys.back().push_back(std::move(ring));
        }
      }
    }
    Ewkb e;
    auto polygon = [&](const std::vector<std::vector<ppc::XY>>& rings, bool with_srid) {
      e.header(3, kSrid, with_srid);
      e.u32(static_cast<uint32_t>(rings.size()));
      for (const auto& ring : rings) e.points(ring);
    };
    if (multi || polys.size() > 1) {
      e.header(6, kSrid, true);
      e.u32(static_cast<uint32_t>(polys.size()));
      for (const auto& rings : polys) polygon(rings, false);
    } else {
      polygon(polys[0], true);
    }
    r.wkb = std::move(e.bytes);
    c.rows.push_back(std::move(r));
  }
  for (size_t k = size - tail; k + 16 <= size; k += 16) {
    double x, y;
    std::memcpy(&x, data + k, 8);
    std::memcpy(&y, data + k + 8, 8);
    c.queries.push_back({x, y});
  }
  return c;
}

inline std::string check_locator(const uint8_t* data, size_t size) {
  LocatorCase c = decode_locator(data, size);
  ppc_ctx* ctx = ppc_ctx_new(0.001, 0);
  if (ctx == nullptr) return {};  // out of memory before anything ran
  struct Free {
    ppc_ctx* c;
    ~Free() { ppc_ctx_free(c); }
  } free_ctx{ctx};
  if (c.memory_limit > 0) ppc_ctx_set_memory_limit(ctx, c.memory_limit);

  // the accepted rows, rings closed (the locator closes them; brute_region
  // takes a ring's points as they are)
  std::vector<std::pair<int32_t, ppc::MultiPolygon>> accepted;
  for (size_t k = 0; k < c.rows.size(); ++k) {
    const LocatorRow& r = c.rows[k];
    bool expect_ok = false;
    ppc::MultiPolygon mp;
    try {
      ppc::WkbGeometry g = ppc::read_wkb(r.wkb.data(), r.wkb.size());
      expect_ok = (g.type == 3 || g.type == 6) && r.id > 0;
      mp = std::move(g.polygons);
    } catch (const ppc::InputError&) {
    } catch (const std::exception& e) {
      return std::string("read_wkb threw a non-InputError: ") + e.what();
    }
    const std::string ref = std::to_string(r.id);
    const int rc = ppc_locator_add_region(ctx, r.id, r.wkb.data(), r.wkb.size(), ref.c_str());
    if (verbose()) std::fprintf(stderr, "  row %zu: id %d, %zu bytes -> %d %s\n", k, r.id, r.wkb.size(), rc, ppc_ctx_error(ctx));
    if (rc != (expect_ok ? PPC_OK : PPC_EINPUT))
      return "ppc_locator_add_region returned " + std::to_string(rc) + " for row " + std::to_string(k) + ": " +
             ppc_ctx_error(ctx);
    if (rc != PPC_OK) continue;
    for (ppc::Polygon& p : mp) {
      auto close = [](ppc::Ring& ring) {
        if (ring.size() >= 2 && !(ring.front().x == ring.back().x && ring.front().y == ring.back().y))
          ring.push_back(ring.front());
      };
      close(p.shell);
      for (auto& h : p.holes) close(h);
    }
    accepted.push_back({r.id, std::move(mp)});
  }
  const int rc = ppc_locator_build(ctx);
  if (verbose()) std::fprintf(stderr, "  build -> %d %s\n", rc, ppc_ctx_error(ctx));
  if (rc == PPC_EMEMLIMIT && c.memory_limit > 0) return {};
  if (rc != PPC_OK) return "ppc_locator_build returned " + std::to_string(rc) + ": " + ppc_ctx_error(ctx);
  size_t n_edges, cells, uniform, bytes;
  ppc_locator_stats(ctx, &n_edges, &cells, &uniform, &bytes);
  if (uniform > cells || (n_edges > 0 && cells == 0)) return "locator statistics are inconsistent";

  // A ring whose points are all one point has no edges for the locator;
  // brute_region would find a point on it. It is no boundary: dropped.
  std::vector<std::pair<int32_t, ppc::MultiPolygon>> regions = accepted;
  double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  std::vector<ppc::XY> pts;
  for (auto& [id, mp] : regions)
    for (ppc::Polygon& p : mp) {
      auto keep = [&](ppc::Ring& ring) {
        bool one_point = true;
        for (const ppc::XY& q : ring) one_point = one_point && q.x == ring[0].x && q.y == ring[0].y;
        if (one_point) ring.clear();
        for (size_t i = 0; i < ring.size(); ++i) {
          const ppc::XY& q = ring[i];
          x0 = std::min(x0, q.x), x1 = std::max(x1, q.x), y0 = std::min(y0, q.y), y1 = std::max(y1, q.y);
          pts.push_back(q);
          if (i + 1 < ring.size()) {
            const ppc::XY& r = ring[i + 1];
            pts.push_back({q.x * 0.5 + r.x * 0.5, q.y * 0.5 + r.y * 0.5});
            pts.push_back({q.x * 0.75 + r.x * 0.25, q.y});
            pts.push_back({q.x * 0.25 + r.x * 0.75, r.y});
          }
        }
      };
      keep(p.shell);
      for (auto& h : p.holes) keep(h);
    }
  std::seed_seq seed(data, data + size);
  std::mt19937 rng(seed);
  if (x0 <= x1) {
    pts.push_back({x0, y0}), pts.push_back({x1, y1}), pts.push_back({x0, y1}), pts.push_back({x1, y0});
    std::uniform_real_distribution<double> u(-0.1, 1.1);
    for (int k = 0; k < 100; ++k) {
      const double s = u(rng), t = u(rng);
      pts.push_back({x0 * (1 - s) + x1 * s, y0 * (1 - t) + y1 * t});  // (x1 - x0 may overflow)
    }
  }
  // a sample when there are too many (the zig-zag rings)
  if (pts.size() > kMaxQueries) {
    std::shuffle(pts.begin(), pts.end(), rng);
    pts.resize(kMaxQueries);
  }
  pts.insert(pts.end(), c.queries.begin(), c.queries.end());
  for (const ppc::XY& p : pts) {
    const int32_t got = ppc_locator_find(ctx, p.x, p.y);
    const int32_t want = std::isfinite(p.x) && std::isfinite(p.y) ? brute_region(regions, p.x, p.y) : 0;
    if (got != want) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "ppc_locator_find(%.17g, %.17g) = %d, brute force %d", p.x, p.y, got, want);
      return buf;
    }
  }
  return {};
}

}  // namespace ppc_fuzz
