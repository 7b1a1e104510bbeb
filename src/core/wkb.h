// ppc core: reading and writing (E)WKB, the only way geometry crosses into
// and out of the core. ISO and PostGIS EWKB flavours are read; EWKB is written.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry.h"

namespace ppc {

enum class WkbType : uint32_t {
  Point = 1,
  LineString = 2,
  Polygon = 3,
  MultiPoint = 4,
  MultiLineString = 5,
  MultiPolygon = 6,
  GeometryCollection = 7,
  CircularString = 8,
  CompoundCurve = 9,
  CurvePolygon = 10,
  MultiCurve = 11,
  MultiSurface = 12,
  PolyhedralSurface = 15,
  Tin = 16,
  Triangle = 17,
};

const char* wkb_type_name(uint32_t type);

// What a geometry read from WKB looks like: its type, SRID (0 if absent),
// whether it had Z or M ordinates (dropped), and its linework or points.
struct WkbGeometry {
  uint32_t type = 0;  // base type, see WkbType
  int32_t srid = 0;
  bool has_z = false, has_m = false;
  std::vector<LineString> lines;  // LineString / MultiLineString parts
  std::vector<XY> points;         // Point / MultiPoint
  MultiPolygon polygons;          // Polygon / MultiPolygon (rings as read: not checked)
  bool empty() const { return lines.empty() && points.empty() && polygons.empty(); }
};

// Parses a whole WKB/EWKB buffer. Throws InputError on malformed input
// (truncated, unknown type, trailing bytes, non-finite coordinates,
// nesting too deep). Points, lines and polygons (also inside multi
// geometries and collections) are kept; curves, surfaces and triangles are
// recognised (their type is returned) but their coordinates are not kept.
WkbGeometry read_wkb(const uint8_t* data, size_t len);

// EWKB (little endian, with SRID) writers.
class WkbWriter {
 public:
  explicit WkbWriter(int32_t srid) : srid_(srid) {}
  std::vector<uint8_t> point(const XY& p) const;
  std::vector<uint8_t> linestring(const LineString& l) const;
  std::vector<uint8_t> polygon(const Polygon& p) const;
  std::vector<uint8_t> multipolygon(const MultiPolygon& mp) const;
  // The same, appended to out (a buffer used again for many geometries).
  void linestring(const LineString& l, std::vector<uint8_t>& out) const;
  void polygon(const Polygon& p, std::vector<uint8_t>& out) const;
  void multipolygon(const MultiPolygon& mp, std::vector<uint8_t>& out) const;

 private:
  int32_t srid_;
};

}  // namespace ppc
