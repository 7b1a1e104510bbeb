#include "polygon_edges.h"

#include <CGAL/Arr_curve_data_traits_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <tuple>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "load.h"
#include "sweep.h"
#include "wkb.h"

namespace ppc {

// The noding of polygons constructs crossings between grid points (before
// snap rounding moves them): it keeps the exact kernel.
using XK = ExactKernel;
using XTraits = CGAL::Arr_non_caching_segment_traits_2<XK>;
using XPoint = XK::Point_2;
using XSegment = XTraits::Curve_2;

// The doubles nearest an exact point, from its interval (no lazy number).
static inline XY xapprox_xy(const XPoint& p) {
  const auto& a = p.approx();
  return {CGAL::to_double(a.x()), CGAL::to_double(a.y())};
}

namespace {

// The weight of a piece: the sum over the ring segments it is part of
// (overlapping segments merge in the sweep, split pieces keep theirs).
struct SumWeights {
  int32_t operator()(int32_t a, int32_t b) const { return a + b; }
};
using WTraits = CGAL::Arr_curve_data_traits_2<XTraits, int32_t, SumWeights>;
// vertex: unused; halfedge: walked (chains); face: polygons covering it
using WDcel = CGAL::Arr_extended_dcel<WTraits, int8_t, uint8_t, int32_t>;
using WArr = CGAL::Arrangement_2<WTraits, WDcel>;
using WCurve = WTraits::X_monotone_curve_2;
using H = WArr::Halfedge_handle;

constexpr int32_t kUnseen = INT32_MIN;

double ccb_area(WArr::Ccb_halfedge_const_circulator first) {
  double a = 0;
  auto c = first;
  do {
    const XY p = xapprox_xy(c->source()->point()), q = xapprox_xy(c->target()->point());
    a += p.x * q.y - q.x * p.y;
  } while (++c != first);
  return a / 2;
}

// ---- snap rounding of the crossings between grid points ----
//
// Where two boundaries cross between grid points, the crossing has to be
// rounded to the grid, and rounding alone can make new crossings and
// overlaps. Snap rounding (Hobby; Guibas and Marimont) does not: the
// pixels (unit squares centred on the grid points) that hold a vertex of
// the exact noding are hot, and a segment is replaced by the path through
// the centres of the hot pixels it meets, in order. Here only the
// segments that must move are rounded: those that pass through a pixel
// that holds a crossing between grid points, or through a hot pixel where
// a moved segment bends, without passing through its centre (the least
// set closed under that; a segment that already runs through a centre,
// such as one ending there, keeps its exact course). Every other segment
// is as it was. The caller then nodes the result again and checks that
// every vertex is a grid point.

using EK = CGAL::Exact_predicates_inexact_constructions_kernel;

struct Pix {
  int64_t x, y;
  bool operator==(const Pix& o) const { return x == o.x && y == o.y; }
};
struct PixHash {
  size_t operator()(const Pix& p) const {
    uint64_t h = static_cast<uint64_t>(p.x) * 0x9e3779b97f4a7c15ull ^ (static_cast<uint64_t>(p.y) + 0x632be59bd9b4e019ull);
    h ^= h >> 29;
    h *= 0xbf58476d1ce4e5b9ull;
    return static_cast<size_t>(h ^ (h >> 32));
  }
};

struct LSeg {
  int64_t x0, y0, x1, y1;  // local grid units, (x0, y0) < (x1, y1)
  int32_t w;
  uint8_t rigid = 0;  // never moves (the extent's segments, snap_round_segments)
};

// A piece of a rounded segment: its ends are grid points, or points on a
// rigid segment that are no grid point (doubles, exact).
struct DPiece {
  double x0, y0, x1, y1;
  int32_t w;
  int32_t of;  // the segment it is a piece of
};

// The pixel holding an exact coordinate: the grid point g with
// g - 0.5 <= v < g + 0.5.
// The pixel holding an exact coordinate: the grid point g with
// g - 0.5 <= v < g + 0.5.
int64_t pixel_of(const XK::FT& v) {
  const auto& a = v.approx();
  int64_t g = static_cast<int64_t>(std::floor((a.inf() + a.sup()) / 2 + 0.5));
  while (v < XK::FT(double(g) - 0.5)) --g;
  while (!(v < XK::FT(double(g) + 0.5))) ++g;
  return g;
}

// Whether an exact point is a grid point. (A constructed crossing can be a
// double that is no integer, and an integer whose interval is not a point.)
bool on_grid(const XPoint& p) {
  const auto& a = p.approx();
  if (a.x().is_point() && a.y().is_point())
    return std::floor(a.x().inf()) == a.x().inf() && std::floor(a.y().inf()) == a.y().inf();
  return p.x() == XK::FT(double(pixel_of(p.x()))) && p.y() == XK::FT(double(pixel_of(p.y())));
}

// Whether the segment meets the closed pixel of p (exact: half-integers and
// the grid coordinates are doubles).
bool meets_pixel(const LSeg& s, const Pix& p) {
  const double x0 = double(p.x) - 0.5, x1 = double(p.x) + 0.5, y0 = double(p.y) - 0.5, y1 = double(p.y) + 0.5;
  if (double(std::max(s.x0, s.x1)) < x0 || double(std::min(s.x0, s.x1)) > x1 ||
      double(std::max(s.y0, s.y1)) < y0 || double(std::min(s.y0, s.y1)) > y1)
    return false;
  const EK::Point_2 a(double(s.x0), double(s.y0)), b(double(s.x1), double(s.y1));
  int pos = 0, neg = 0;
  for (const auto& c : {EK::Point_2(x0, y0), EK::Point_2(x1, y0), EK::Point_2(x1, y1), EK::Point_2(x0, y1)}) {
    const auto o = CGAL::orientation(a, b, c);
    if (o == CGAL::LEFT_TURN) ++pos;
    else if (o == CGAL::RIGHT_TURN) ++neg;
    else return true;
  }
  return pos > 0 && neg > 0;
}

bool through_centre(const LSeg& s, const Pix& p) {
  if (p.x < std::min(s.x0, s.x1) || p.x > std::max(s.x0, s.x1) || p.y < std::min(s.y0, s.y1) ||
      p.y > std::max(s.y0, s.y1))
    return false;
  return CGAL::orientation(EK::Point_2(double(s.x0), double(s.y0)), EK::Point_2(double(s.x1), double(s.y1)),
                           EK::Point_2(double(p.x), double(p.y))) == CGAL::COLLINEAR;
}

// The segments in a uniform grid of cells about twice their mean length
// (by the cells their box, widened by a pixel, covers); finds the crossings
// of the exact noding and snap-rounds.
class SnapRounder {
 public:
  SnapRounder(const Model& m, const std::vector<LSeg>& segs) : m_(m), segs_(segs) {
    double total = 0;
    for (const LSeg& s : segs) total += std::hypot(double(s.x1 - s.x0), double(s.y1 - s.y0));
    cell_ = std::max<int64_t>(64, static_cast<int64_t>(2 * total / double(std::max<size_t>(1, segs.size()))));
    // points on rigid segments with as many fraction bits as the
    // coordinates leave in a double's 53, at most 40 (24 for coordinates
    // below 2^27 units, 134 km at 1 mm); with fewer than 8, rigid segments
    // are rounded like the others
    int64_t big = 0;
    bool rigid = false;
    for (const LSeg& s : segs)
      big = std::max({big, std::abs(s.x0), std::abs(s.y0), std::abs(s.x1), std::abs(s.y1)}), rigid = rigid || s.rigid;
    int bits = 0;
    while (bits < 62 && (int64_t(1) << bits) <= big) ++bits;
    dyadic_ = rigid ? std::min(40, 51 - bits) : 0;
    if (dyadic_ < 8) dyadic_ = 0;
    for (size_t i = 0; i < segs.size(); ++i) {
      if ((i & 4095) == 0) m.poll();
      const LSeg& s = segs[i];
      for_cells(s, [&](const Pix& c) { cells_[c].push_back(static_cast<int32_t>(i)); });
    }
  }

  // The vertices of the exact noding as pixels: every end point (grid
  // points: T-junctions and overlaps end at them) and every proper
  // crossing; hot() all of them, crossings_off_grid() the pixels of the
  // crossings that are no grid point. A pair of segments is tested in the
  // one cell that holds the lower-left corner of the overlap of their boxes.
  void find_crossings() {
    for (const LSeg& s : segs_) hot_.insert({s.x0, s.y0}), hot_.insert({s.x1, s.y1});
    size_t k = 0;
    for (const auto& [c, members] : cells_) {
      (void)c;
      for (size_t a = 0; a < members.size(); ++a)
        for (size_t b = a + 1; b < members.size(); ++b) {
          if ((++k & 65535) == 0) m_.poll();
          const LSeg &s = segs_[members[a]], &t = segs_[members[b]];
          // (a pair in several cells is tested in each: the sets keep a crossing once)
          if (std::max(s.x0, s.x1) < std::min(t.x0, t.x1) || std::max(t.x0, t.x1) < std::min(s.x0, s.x1) ||
              std::max(s.y0, s.y1) < std::min(t.y0, t.y1) || std::max(t.y0, t.y1) < std::min(s.y0, s.y1))
            continue;
          cross(members[a], members[b]);
        }
    }
    std::sort(start_.begin(), start_.end(), [](const Pix& a, const Pix& b) { return std::tie(a.x, a.y) < std::tie(b.x, b.y); });
    start_.erase(std::unique(start_.begin(), start_.end()), start_.end());
  }
  // (distinct pixels)
  size_t crossings_off_grid() const { return start_.size(); }

  struct Result {
    size_t moved = 0;       // segments replaced by paths
    size_t hot_active = 0;  // hot pixels they bend in
    size_t split = 0;       // segments split, unmoved, at crossings on the grid (split_on_grid)
    size_t fine = 0;        // crossings with rigid segments (each bends the other segment there)
    // the pieces, in the order of the segments and along each, in the
    // segment's direction, with its weight and index
    std::vector<DPiece> pieces;
  };
  // The closure: a pixel where a segment bends is active; every segment
  // that meets an active pixel off its centre moves, and bends at every
  // hot pixel it meets. The crossings off the grid start it. With
  // split_on_grid, a segment that a crossing on the grid lies inside is
  // split there too (it stays where it is): then no two pieces cross
  // between their end points, for a kernel that must not construct one.
  Result round(bool split_on_grid = false) {
    Result out;
    std::unordered_map<Pix, std::vector<Pix>, PixHash> hot_cells;
    for (const Pix& p : hot_) hot_cells[{cdiv(p.x), cdiv(p.y)}].push_back(p);
    m_.poll();
    std::vector<std::vector<Pix>> bends(segs_.size());
    std::vector<bool> moves(segs_.size(), false);
    std::unordered_set<Pix, PixHash> active;
    std::vector<Pix> queue(start_);
    size_t steps = 0;
    while (!queue.empty()) {
      if ((++steps & 1023) == 0) m_.poll();
      const Pix p = queue.back();
      queue.pop_back();
      if (!active.insert(p).second) continue;
      auto it = cells_.find({cdiv(p.x), cdiv(p.y)});
      if (it == cells_.end()) continue;
      for (int32_t i : it->second) {
        const LSeg& s = segs_[i];
        if (moves[i] || (s.rigid && dyadic_ > 0) || !meets_pixel(s, p) || through_centre(s, p)) continue;
        moves[i] = true;
        ++out.moved;
        bends[i].clear();
        for_cells(s, [&](const Pix& c) {
          auto h = hot_cells.find(c);
          if (h == hot_cells.end()) return;
          for (const Pix& q : h->second)
            if (meets_pixel(s, q)) bends[i].push_back(q), queue.push_back(q);
        });
      }
    }
    out.hot_active = active.size();
    if (split_on_grid) {
      for (const Pix& q : on_grid_) {
        auto it = cells_.find({cdiv(q.x), cdiv(q.y)});
        if (it == cells_.end()) continue;
        for (int32_t i : it->second) {
          const LSeg& s = segs_[i];
          if (moves[i] || (s.rigid && dyadic_ > 0) || (q.x == s.x0 && q.y == s.y0) || (q.x == s.x1 && q.y == s.y1) ||
              !through_centre(s, q))
            continue;
          if (bends[i].empty()) ++out.split;
          bends[i].push_back(q);
        }
      }
    }
    m_.poll();
    // points on rigid segments
    std::vector<std::vector<XY>> fine(segs_.size());
    for (const auto& [i, q] : fine_) fine[i].push_back(q);
    out.fine = fine_.size();
    // the paths: the centres (and points on rigid segments) in order along
    // the segment (ties by position)
    out.pieces.reserve(segs_.size() + 4 * (out.moved + out.split) + 2 * out.fine);
    auto add = [&](double x0, double y0, double x1, double y1, int32_t w, size_t i) {
      if (x0 == x1 && y0 == y1) return;
      out.pieces.push_back(DPiece{x0, y0, x1, y1, w, static_cast<int32_t>(i)});
    };
    std::vector<std::pair<long double, XY>> along;
    for (size_t i = 0; i < segs_.size(); ++i) {
      const LSeg& s = segs_[i];
      if (bends[i].empty() && fine[i].empty()) {
        add(double(s.x0), double(s.y0), double(s.x1), double(s.y1), s.w, i);
        continue;
      }
      along.clear();
      const long double dx = static_cast<long double>(s.x1 - s.x0), dy = static_cast<long double>(s.y1 - s.y0);
      for (const Pix& q : bends[i])
        along.push_back({static_cast<long double>(q.x - s.x0) * dx + static_cast<long double>(q.y - s.y0) * dy,
                         XY{double(q.x), double(q.y)}});
      for (const XY& q : fine[i])
        along.push_back({(static_cast<long double>(q.x) - s.x0) * dx + (static_cast<long double>(q.y) - s.y0) * dy, q});
      std::sort(along.begin(), along.end(), [](const auto& a, const auto& b) {
        return std::tie(a.first, a.second.x, a.second.y) < std::tie(b.first, b.second.x, b.second.y);
      });
      double px = double(s.x0), py = double(s.y0);
      for (const auto& a : along) {
        if (a.second.x == px && a.second.y == py) continue;
        add(px, py, a.second.x, a.second.y, s.w, i);
        px = a.second.x, py = a.second.y;
      }
      add(px, py, double(s.x1), double(s.y1), s.w, i);
    }
    return out;
  }

 private:
  int64_t cdiv(int64_t v) const { return v >= 0 ? v / cell_ : -((-v + cell_ - 1) / cell_); }
  // The cells within a pixel of the segment (a superset): column by
  // column, the segment's heights over the column widened by a pixel and a
  // margin for the doubles (a long segment covers the cells along it, not
  // its box).
  template <class F>
  void for_cells(const LSeg& s, F&& f) const {
    const int64_t xlo = std::min(s.x0, s.x1) - 1, xhi = std::max(s.x0, s.x1) + 1;
    const int64_t ylo = std::min(s.y0, s.y1) - 1, yhi = std::max(s.y0, s.y1) + 1;
    for (int64_t cx = cdiv(xlo); cx <= cdiv(xhi); ++cx) {
      int64_t a = ylo, b = yhi;
      if (s.x0 != s.x1) {
        const double xa = double(std::max(xlo, cx * cell_) - 1), xb = double(std::min(xhi, (cx + 1) * cell_) + 1);
        const double ta = std::clamp((xa - double(s.x0)) / double(s.x1 - s.x0), 0.0, 1.0),
                     tb = std::clamp((xb - double(s.x0)) / double(s.x1 - s.x0), 0.0, 1.0);
        const double ya = double(s.y0) + ta * double(s.y1 - s.y0), yb = double(s.y0) + tb * double(s.y1 - s.y0);
        a = std::max(ylo, static_cast<int64_t>(std::floor(std::min(ya, yb))) - 2);
        b = std::min(yhi, static_cast<int64_t>(std::ceil(std::max(ya, yb))) + 2);
      }
      for (int64_t cy = cdiv(a); cy <= cdiv(b); ++cy) f(Pix{cx, cy});
    }
  }
  // a proper crossing of s and t (each strictly on both sides of the
  // other): its pixel is hot; off the grid it starts the rounding
  void cross(int32_t is, int32_t it) {
    const LSeg &s = segs_[is], &t = segs_[it];
    const EK::Point_2 a(double(s.x0), double(s.y0)), b(double(s.x1), double(s.y1)), c(double(t.x0), double(t.y0)),
        d(double(t.x1), double(t.y1));
    const auto oc = CGAL::orientation(a, b, c), od = CGAL::orientation(a, b, d);
    if (oc == CGAL::COLLINEAR || od == CGAL::COLLINEAR || oc == od) return;
    const auto oa = CGAL::orientation(c, d, a), ob = CGAL::orientation(c, d, b);
    if (oa == CGAL::COLLINEAR || ob == CGAL::COLLINEAR || oa == ob) return;
    const auto x = CGAL::intersection(XK::Segment_2(XPoint(a.x(), a.y()), XPoint(b.x(), b.y())),
                                      XK::Segment_2(XPoint(c.x(), c.y()), XPoint(d.x(), d.y())));
    const XPoint* p = x ? boost::get<XPoint>(&*x) : nullptr;
    if (p == nullptr) throw std::logic_error("snap rounding: a proper crossing without a point");
    if (dyadic_ > 0 && s.rigid != t.rigid && !on_grid(*p)) {
      // a crossing with a rigid segment: the other one bends at a point of
      // the rigid one instead of at the pixel's centre
      const LSeg& r = s.rigid ? s : t;
      fine_.push_back({s.rigid ? it : is, on_rigid(r, *p)});
      return;
    }
    const Pix q{pixel_of(p->x()), pixel_of(p->y())};
    hot_.insert(q);
    if (!on_grid(*p))
      start_.push_back(q);
    else
      on_grid_.push_back(q);
  }
  // The point of rigid segment r nearest the exact point p (on r) among
  // r.a + (k / 2^dyadic_) (r.b - r.a), k an integer: a double pair that
  // lies exactly on r (dyadic_ is small enough for the sums to be exact).
  XY on_rigid(const LSeg& r, const XPoint& p) const {
    const XK::FT dx = XK::FT(double(r.x1 - r.x0)), dy = XK::FT(double(r.y1 - r.y0));
    const XK::FT t = std::abs(r.x1 - r.x0) >= std::abs(r.y1 - r.y0) ? (p.x() - XK::FT(double(r.x0))) / dx
                                                                    : (p.y() - XK::FT(double(r.y0))) / dy;
    const double scale = std::ldexp(1.0, dyadic_);
    const XK::FT ts = t * XK::FT(scale);
    int64_t k = static_cast<int64_t>(std::floor(CGAL::to_double(ts) + 0.5));
    while (XK::FT(double(k) - 0.5) > ts) --k;
    while (!(XK::FT(double(k) + 0.5) > ts)) ++k;
    k = std::clamp<int64_t>(k, 0, static_cast<int64_t>(scale));
    const __int128 nx = static_cast<__int128>(r.x0) * static_cast<__int128>(scale) + static_cast<__int128>(k) * (r.x1 - r.x0);
    const __int128 ny = static_cast<__int128>(r.y0) * static_cast<__int128>(scale) + static_cast<__int128>(k) * (r.y1 - r.y0);
    return {std::ldexp(static_cast<double>(nx), -dyadic_), std::ldexp(static_cast<double>(ny), -dyadic_)};
  }

  const Model& m_;
  const std::vector<LSeg>& segs_;
  int64_t cell_ = 64;
  std::unordered_map<Pix, std::vector<int32_t>, PixHash> cells_;
  std::unordered_set<Pix, PixHash> hot_;
  std::vector<Pix> start_;
  std::vector<Pix> on_grid_;  // crossings on a grid point (with repeats)
  std::vector<std::pair<int32_t, XY>> fine_;  // a segment and where it crosses a rigid one
  int dyadic_ = 0;  // the fraction bits of points on rigid segments (0: no rigid segments)
};

}  // namespace

SnappedSegments snap_round_segments(const Model& m, const std::vector<std::array<int64_t, 4>>& segs,
                                    const std::vector<char>& rigid, int64_t ox, int64_t oy) {
  std::vector<LSeg> local;
  local.reserve(segs.size());
  for (size_t i = 0; i < segs.size(); ++i) {
    const auto& s = segs[i];
    local.push_back(LSeg{s[0] - ox, s[1] - oy, s[2] - ox, s[3] - oy, 1, uint8_t(i < rigid.size() && rigid[i] ? 1 : 0)});
  }
  SnapRounder sr(m, local);
  sr.find_crossings();
  SnappedSegments out;
  out.crossings_off_grid = sr.crossings_off_grid();
  SnapRounder::Result r = sr.round(true);
  out.moved = r.moved, out.split = r.split, out.pixels = r.hot_active, out.rigid_crossings = r.fine;
  out.pieces.reserve(r.pieces.size());
  out.of.reserve(r.pieces.size());
  for (const DPiece& q : r.pieces) {
    if (std::floor(q.x0) == q.x0 && std::floor(q.y0) == q.y0 && std::floor(q.x1) == q.x1 && std::floor(q.y1) == q.y1) {
      out.pieces.push_back({static_cast<int64_t>(q.x0), static_cast<int64_t>(q.y0), static_cast<int64_t>(q.x1),
                            static_cast<int64_t>(q.y1)});
      out.of.push_back(q.of);
    } else {
      out.fine.push_back({q.x0, q.y0, q.x1, q.y1});
      out.fine_of.push_back(q.of);
    }
  }
  return out;
}

void PolygonEdges::add(const uint8_t* wkb, size_t len, const std::string& rowref) {
  WkbGeometry g = read_wkb_row(wkb, len, [&] { return "polygon at " + rowref; });
  if (g.type != static_cast<uint32_t>(WkbType::Polygon) && g.type != static_cast<uint32_t>(WkbType::MultiPolygon))
    throw InputError("polygon at " + rowref + " is a " + std::string(wkb_type_name(g.type)) +
                         ", not a POLYGON or MULTIPOLYGON",
                     "Pass parcel polygons; extract them with ST_CollectionExtract(geom, 3).");
  if (!m_.srid_set) {
    m_.srid = g.srid;
    m_.srid_set = true;
  } else if (g.srid != m_.srid) {
    throw InputError("polygon at " + rowref + " has SRID " + std::to_string(g.srid) + ", other rows have " +
                         std::to_string(m_.srid),
                     "All polygons must share one SRID: ST_Transform them first.");
  }
  ++polygons_;
  std::vector<std::pair<int64_t, int64_t>> r;
  for (const Polygon& poly : g.polygons) {
    for (size_t k = 0; k <= poly.holes.size(); ++k) {
      const Ring& ring = k == 0 ? poly.shell : poly.holes[k - 1];
      r.clear();
      for (const XY& p : ring) {
        const std::pair<int64_t, int64_t> q{snap_to_grid(p.x, m_.snap), snap_to_grid(p.y, m_.snap)};
        if (r.empty() || r.back() != q) r.push_back(q);
        else ++zero_length_;
      }
      if (r.size() < 4 || r.front() != r.back()) continue;  // collapsed on the grid
      const __int128 a = ring_twice_area(r);
      if (a == 0) continue;
      ++rings_;
      // the polygon on the left: a shell counter-clockwise, a hole clockwise
      const bool reverse = k == 0 ? a < 0 : a > 0;
      for (size_t i = 0; i + 1 < r.size(); ++i) {
        auto p = r[i], q = r[i + 1];
        if (reverse) std::swap(p, q);
        if (q < p)
          segs_.push_back({q.first, q.second, p.first, p.second, -1});
        else
          segs_.push_back({p.first, p.second, q.first, q.second, +1});
      }
    }
  }
}

PolygonEdgesResult PolygonEdges::run() {
  Model& m = m_;
  PolygonEdgesResult res;
  res.polygons = polygons_;
  res.rings = rings_;
  res.zero_length = zero_length_;
  res.segments = segs_.size();
  if (segs_.empty())
    throw InputError("no polygon has an area on the grid of snap " + std::to_string(m.snap),
                     "Pass parcel polygons in a projected SRID; a smaller snap keeps smaller polygons.");
  m.reset_poll_clock();
  // the same boundary twice (two neighbours) is one segment with both weights
  auto merge_duplicates = [](std::vector<Seg>& segs) {
    std::sort(segs.begin(), segs.end(), [](const Seg& a, const Seg& b) {
      return std::tie(a.x0, a.y0, a.x1, a.y1) < std::tie(b.x0, b.y0, b.x1, b.y1);
    });
    size_t k = 0;
    for (size_t i = 0; i < segs.size(); ++i) {
      if (k > 0 && segs[k - 1].x0 == segs[i].x0 && segs[k - 1].y0 == segs[i].y0 && segs[k - 1].x1 == segs[i].x1 &&
          segs[k - 1].y1 == segs[i].y1)
        segs[k - 1].w += segs[i].w;
      else
        segs[k++] = segs[i];
    }
    const size_t merged = segs.size() - k;
    segs.resize(k);
    return merged;
  };
  res.duplicates = merge_duplicates(segs_);
  int64_t minx = segs_[0].x0, miny = segs_[0].y0;
  for (const Seg& s : segs_) minx = std::min(minx, s.x0), miny = std::min({miny, s.y0, s.y1});
  m.ox = grid_origin(minx);
  m.oy = grid_origin(miny);
  m.poll();

  // Every vertex must be a grid point: then the lines are exactly noded on
  // the grid. Where boundaries cross between grid points the crossings are
  // snap-rounded (snap_round above) and the result noded again; should a
  // vertex still lie between grid points, the input is refused (the caller
  // nodes it with GEOS).
  std::vector<LSeg> local;
  local.reserve(segs_.size());
  for (const Seg& s : segs_) local.push_back({s.x0 - m.ox, s.y0 - m.oy, s.x1 - m.ox, s.y1 - m.oy, s.w});
  std::vector<Seg>().swap(segs_);
  // the crossings first (a grid of cells: cheaper than a sweep); without
  // one between grid points, one sweep nodes the segments as they are
  auto off_grid = [&](const WArr& a) {
    size_t n = 0;
    for (auto v = a.vertices_begin(); v != a.vertices_end(); ++v)
      if (!on_grid(v->point())) ++n;
    return n;
  };
  WArr arr;
  {
    SnapRounder sr(m, local);
    sr.find_crossings();
    res.crossings = sr.crossings_off_grid();
    std::vector<WCurve> curves;
    if (res.crossings > 0) {
      SnapRounder::Result r = sr.round();
      res.segments_rounded = r.moved;
      res.pixels_rounded = r.hot_active;
      curves.reserve(r.pieces.size());
      // a weight belongs to the left-to-right direction: a piece of a path
      // that runs right to left carries the opposite one
      for (DPiece q : r.pieces) {
        if (std::tie(q.x1, q.y1) < std::tie(q.x0, q.y0)) std::swap(q.x0, q.x1), std::swap(q.y0, q.y1), q.w = -q.w;
        curves.emplace_back(XSegment(XPoint(q.x0, q.y0), XPoint(q.x1, q.y1)), q.w);
      }
    } else {
      curves.reserve(local.size());
      for (const LSeg& s : local)
        curves.emplace_back(XSegment(XPoint(double(s.x0), double(s.y0)), XPoint(double(s.x1), double(s.y1))), s.w);
    }
    m.poll();
    insert_polled_into(m, arr, curves.begin(), curves.end());
  }
  m.poll();
  if (const size_t left = off_grid(arr); left > 0)
    throw InputError(std::to_string(left) + " crossings of the polygons' boundaries lie between grid points" +
                         (res.crossings > 0 ? " after snap rounding " + std::to_string(res.crossings) : std::string()),
                     "ppc_edges_from_polygons nodes such polygons with GEOS (snap rounding).");
  std::vector<LSeg>().swap(local);

  // polygons per face, from the unbounded face outwards
  for (auto f = arr.faces_begin(); f != arr.faces_end(); ++f) f->set_data(kUnseen);
  std::deque<WArr::Face_handle> queue;
  arr.unbounded_face()->set_data(0);
  queue.push_back(arr.unbounded_face());
  size_t seen = 0;
  while (!queue.empty()) {
    if ((++seen & 1023) == 0) m.poll();
    const WArr::Face_handle f = queue.front();
    queue.pop_front();
    auto visit = [&](WArr::Ccb_halfedge_circulator first) {
      auto h = first;
      do {
        const WArr::Face_handle g = h->twin()->face();
        const int32_t w = h->curve().data();
        const int32_t cov = h->direction() == CGAL::ARR_LEFT_TO_RIGHT ? f->data() - w : f->data() + w;
        if (g->data() == kUnseen) {
          g->set_data(cov);
          queue.push_back(g);
        } else if (g->data() != cov) {
          ++res.inconsistent;
        }
      } while (++h != first);
    };
    if (f->has_outer_ccb()) visit(f->outer_ccb());
    for (auto c = f->inner_ccbs_begin(); c != f->inner_ccbs_end(); ++c) visit(*c);
  }
  const double unit2 = m.snap * m.snap;
  for (auto f = arr.faces_begin(); f != arr.faces_end(); ++f) {
    if (f->is_unbounded()) continue;
    ++res.faces;
    const int32_t cov = f->data();
    if (cov == 1) continue;
    double area = f->has_outer_ccb() ? ccb_area(f->outer_ccb()) : 0;
    for (auto c = f->inner_ccbs_begin(); c != f->inner_ccbs_end(); ++c) area += ccb_area(*c);  // holes run clockwise
    area *= unit2;
    if (cov <= 0) ++res.gaps, res.gap_area += area;
    else ++res.overlaps, res.overlap_area += area;
  }
  m.poll();

  // node-to-node lines: chains of edges through vertices of degree 2 (as
  // ST_LineMerge joins them), a ring of such vertices one closed line
  for (auto h = arr.halfedges_begin(); h != arr.halfedges_end(); ++h) h->set_data(0);
  auto passes = [](H h) { return h->target()->degree() == 2; };
  auto grid_xy = [&](const XPoint& p) {
    const XY a = xapprox_xy(p);  // a grid point: exact
    return XY{(a.x + double(m.ox)) * m.snap, (a.y + double(m.oy)) * m.snap};
  };
  std::vector<H> chain;
  seen = 0;
  for (auto e = arr.edges_begin(); e != arr.edges_end(); ++e) {
    if ((++seen & 4095) == 0) m.poll();
    if (e->data()) continue;
    H first = e;
    while (passes(first->prev())) {
      first = first->prev();
      if (first == H(e)) break;  // a ring: any start (made canonical below)
    }
    chain.clear();
    H h = first;
    for (;;) {
      chain.push_back(h);
      h->set_data(1);
      h->twin()->set_data(1);
      if (!passes(h) || h->next() == first) break;
      h = h->next();
    }
    LineString line;
    line.reserve(chain.size() + 1);
    for (H g : chain) line.push_back(grid_xy(g->source()->point()));
    line.push_back(grid_xy(chain.back()->target()->point()));
    // canonical: a ring of degree-2 vertices from its smallest point, a
    // line from its smaller end; a closed line from and to a node stays at
    // the node (its ends); both run towards the smaller neighbour
    auto less = [](const XY& a, const XY& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); };
    const bool closed = line.front().x == line.back().x && line.front().y == line.back().y;
    if (closed) {
      line.pop_back();
      if (chain.front()->source()->degree() == 2)
        std::rotate(line.begin(), std::min_element(line.begin(), line.end(), less), line.end());
      if (line.size() > 2 && less(line.back(), line[1])) std::reverse(line.begin() + 1, line.end());
      line.push_back(line.front());
    } else if (less(line.back(), line.front())) {
      std::reverse(line.begin(), line.end());
    }
    res.edges.push_back(std::move(line));
  }
  m.poll();
  std::sort(res.edges.begin(), res.edges.end(), [](const LineString& a, const LineString& b) {
    return std::lexicographical_compare(a.begin(), a.end(), b.begin(), b.end(), [](const XY& p, const XY& q) {
      return p.x < q.x || (p.x == q.x && p.y < q.y);
    });
  });
  return res;
}

}  // namespace ppc
