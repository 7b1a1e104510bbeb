#include "wkb.h"

#include <cmath>
#include <cstring>

namespace ppc {

namespace {

constexpr uint32_t kEwkbZ = 0x80000000u, kEwkbM = 0x40000000u, kEwkbSrid = 0x20000000u;
constexpr int kMaxDepth = 8;

class Reader {
 public:
  Reader(const uint8_t* d, size_t n) : d_(d), n_(n) {}

  void geometry(WkbGeometry& g, int depth, bool top) {
    if (depth > kMaxDepth) throw InputError("WKB nesting is too deep");
    uint8_t order = byte();
    if (order > 1) throw InputError("malformed WKB: bad byte order marker");
    bool le = order == 1;
    uint32_t t = u32(le);
    bool z = (t & kEwkbZ) != 0, m = (t & kEwkbM) != 0;
    int32_t srid = 0;
    if (t & kEwkbSrid) srid = static_cast<int32_t>(u32(le));
    t &= 0x0fffffffu;
    // ISO WKB: 1000 Z, 2000 M, 3000 ZM.
    if (t >= 1000 && t < 4000) {
      uint32_t dim = t / 1000;
      z = z || dim == 1 || dim == 3;
      m = m || dim == 2 || dim == 3;
      t %= 1000;
    }
    if (t < 1 || t > 17) throw InputError("malformed WKB: unknown geometry type " + std::to_string(t));
    if (top) {
      g.type = t;
      g.srid = srid;
    }
    g.has_z = g.has_z || z;
    g.has_m = g.has_m || m;
    int dims = 2 + (z ? 1 : 0) + (m ? 1 : 0);
    switch (static_cast<WkbType>(t)) {
      case WkbType::Point: {
        XY p = coord(le, dims);
        // POINT EMPTY is written as NaN NaN.
        if (std::isnan(p.x) && std::isnan(p.y)) break;
        check(p);
        g.points.push_back(p);
        break;
      }
      case WkbType::LineString: {
        LineString l = coords(le, dims);
        if (!l.empty()) g.lines.push_back(std::move(l));
        break;
      }
      case WkbType::MultiPoint:
      case WkbType::MultiLineString:
      case WkbType::MultiPolygon:
      case WkbType::GeometryCollection: {
        uint32_t n = count(le, 5);
        for (uint32_t i = 0; i < n; ++i) {
          WkbGeometry sub;
          geometry(sub, depth + 1, false);
          g.has_z = g.has_z || sub.has_z;
          g.has_m = g.has_m || sub.has_m;
          uint32_t want = t == static_cast<uint32_t>(WkbType::MultiPoint) ? 1u
                          : t == static_cast<uint32_t>(WkbType::MultiPolygon) ? 3u
                                                                               : 2u;
          if (t != static_cast<uint32_t>(WkbType::GeometryCollection) && sub_type_ != want)
            throw InputError("malformed WKB: wrong member type in a multi geometry");
          for (auto& l : sub.lines) g.lines.push_back(std::move(l));
          for (auto& p : sub.points) g.points.push_back(p);
          for (auto& p : sub.polygons) g.polygons.push_back(std::move(p));
        }
        break;
      }
      case WkbType::Polygon: {
        // POLYGON EMPTY has no rings and is kept as nothing
        uint32_t rings = count(le, 4);
        if (rings == 0) break;
        Polygon p;
        p.shell = coords(le, dims);
        for (uint32_t i = 1; i < rings; ++i) p.holes.push_back(coords(le, dims));
        g.polygons.push_back(std::move(p));
        break;
      }
      case WkbType::Triangle: {
        uint32_t rings = count(le, 4);
        for (uint32_t i = 0; i < rings; ++i) coords(le, dims);
        break;
      }
      default:
        // Curves, surfaces and their collections: the caller refuses the type;
        // we do not need to walk their bodies.
        pos_ = n_;
        break;
    }
    sub_type_ = t;
  }

  bool at_end() const { return pos_ == n_; }

 private:
  uint8_t byte() {
    need(1);
    return d_[pos_++];
  }
  uint32_t u32(bool le) {
    need(4);
    uint32_t v;
    if (le) {
      v = uint32_t(d_[pos_]) | uint32_t(d_[pos_ + 1]) << 8 | uint32_t(d_[pos_ + 2]) << 16 |
          uint32_t(d_[pos_ + 3]) << 24;
    } else {
      v = uint32_t(d_[pos_ + 3]) | uint32_t(d_[pos_ + 2]) << 8 | uint32_t(d_[pos_ + 1]) << 16 |
          uint32_t(d_[pos_]) << 24;
    }
    pos_ += 4;
    return v;
  }
  double f64(bool le) {
    need(8);
    uint8_t b[8];
    for (int i = 0; i < 8; ++i) b[i] = le ? d_[pos_ + i] : d_[pos_ + 7 - i];
    pos_ += 8;
    double v;
    std::memcpy(&v, b, 8);
    return v;
  }
  // A count of items that each take at least min_bytes: refuses counts that
  // cannot fit in the rest of the buffer before anything is allocated.
  uint32_t count(bool le, size_t min_bytes) {
    uint32_t n = u32(le);
    if (static_cast<uint64_t>(n) * min_bytes > n_ - pos_) throw InputError("malformed WKB: truncated");
    return n;
  }
  XY coord(bool le, int dims) {
    XY p;
    p.x = f64(le);
    p.y = f64(le);
    for (int i = 2; i < dims; ++i) f64(le);
    return p;
  }
  LineString coords(bool le, int dims) {
    uint32_t n = count(le, 8u * dims);
    LineString l;
    l.reserve(n);
    for (uint32_t i = 0; i < n; ++i) {
      XY p = coord(le, dims);
      check(p);
      l.push_back(p);
    }
    return l;
  }
  static void check(const XY& p) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y))
      throw InputError("geometry has a NaN or infinite coordinate",
                       "Repair or remove the geometry; ppc needs finite coordinates.");
  }
  void need(size_t k) const {
    if (n_ - pos_ < k) throw InputError("malformed WKB: truncated");
  }

  const uint8_t* d_;
  size_t n_;
  size_t pos_ = 0;
  uint32_t sub_type_ = 0;
};

void put_u32(std::vector<uint8_t>& o, uint32_t v) {
  for (int i = 0; i < 4; ++i) o.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_f64(std::vector<uint8_t>& o, double v) {
  uint8_t b[8];
  std::memcpy(b, &v, 8);
  o.insert(o.end(), b, b + 8);
}
void put_header(std::vector<uint8_t>& o, uint32_t type, int32_t srid, bool with_srid) {
  o.push_back(1);
  put_u32(o, type | (with_srid ? kEwkbSrid : 0u));
  if (with_srid) put_u32(o, static_cast<uint32_t>(srid));
}
void put_points(std::vector<uint8_t>& o, const std::vector<XY>& pts) {
  put_u32(o, static_cast<uint32_t>(pts.size()));
  for (const XY& p : pts) {
    put_f64(o, p.x);
    put_f64(o, p.y);
  }
}
void put_polygon_body(std::vector<uint8_t>& o, const Polygon& p) {
  put_u32(o, static_cast<uint32_t>(1 + p.holes.size()));
  put_points(o, p.shell);
  for (const Ring& h : p.holes) put_points(o, h);
}

}  // namespace

const char* wkb_type_name(uint32_t type) {
  static const char* names[] = {"GEOMETRY",        "POINT",          "LINESTRING",    "POLYGON",
                                "MULTIPOINT",      "MULTILINESTRING", "MULTIPOLYGON", "GEOMETRYCOLLECTION",
                                "CIRCULARSTRING",  "COMPOUNDCURVE",  "CURVEPOLYGON",  "MULTICURVE",
                                "MULTISURFACE",    "CURVE",          "SURFACE",       "POLYHEDRALSURFACE",
                                "TIN",             "TRIANGLE"};
  return type < sizeof(names) / sizeof(names[0]) ? names[type] : "UNKNOWN";
}

WkbGeometry read_wkb(const uint8_t* data, size_t len) {
  if (data == nullptr || len == 0) throw InputError("malformed WKB: empty buffer");
  Reader r(data, len);
  WkbGeometry g;
  r.geometry(g, 0, true);
  if (!r.at_end() && g.type <= static_cast<uint32_t>(WkbType::GeometryCollection))
    throw InputError("malformed WKB: trailing bytes");
  return g;
}

std::vector<uint8_t> WkbWriter::point(const XY& p) const {
  std::vector<uint8_t> o;
  put_header(o, 1, srid_, true);
  put_f64(o, p.x);
  put_f64(o, p.y);
  return o;
}

void WkbWriter::linestring(const LineString& l, std::vector<uint8_t>& o) const {
  o.reserve(o.size() + 13 + 16 * l.size());
  put_header(o, 2, srid_, true);
  put_points(o, l);
}

void WkbWriter::polygon(const Polygon& p, std::vector<uint8_t>& o) const {
  put_header(o, 3, srid_, true);
  put_polygon_body(o, p);
}

void WkbWriter::multipolygon(const MultiPolygon& mp, std::vector<uint8_t>& o) const {
  put_header(o, 6, srid_, true);
  put_u32(o, static_cast<uint32_t>(mp.size()));
  for (const Polygon& p : mp) {
    put_header(o, 3, 0, false);
    put_polygon_body(o, p);
  }
}

std::vector<uint8_t> WkbWriter::linestring(const LineString& l) const {
  std::vector<uint8_t> o;
  linestring(l, o);
  return o;
}

std::vector<uint8_t> WkbWriter::polygon(const Polygon& p) const {
  std::vector<uint8_t> o;
  polygon(p, o);
  return o;
}

std::vector<uint8_t> WkbWriter::multipolygon(const MultiPolygon& mp) const {
  std::vector<uint8_t> o;
  multipolygon(mp, o);
  return o;
}

}  // namespace ppc
