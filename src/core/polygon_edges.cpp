#include "polygon_edges.h"

#include <CGAL/Arr_curve_data_traits_2.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <tuple>
#include <utility>

#include "load.h"
#include "sweep.h"
#include "wkb.h"

namespace ppc {

namespace {

// The weight of a piece: the sum over the ring segments it is part of
// (overlapping segments merge in the sweep, split pieces keep theirs).
struct SumWeights {
  int32_t operator()(int32_t a, int32_t b) const { return a + b; }
};
using WTraits = CGAL::Arr_curve_data_traits_2<Traits, int32_t, SumWeights>;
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
    const XY p = approx_xy(c->source()->point()), q = approx_xy(c->target()->point());
    a += p.x * q.y - q.x * p.y;
  } while (++c != first);
  return a / 2;
}

}  // namespace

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
  // the grid. Where boundaries cross between grid points the crossing
  // would have to be rounded, and rounding can make new crossings and
  // overlaps (snap rounding: not done here; rounding again and again did
  // not settle on Cambridge): the caller nodes such input with GEOS.
  WArr arr;
  {
    std::vector<WCurve> curves;
    curves.reserve(segs_.size());
    for (const Seg& s : segs_)
      curves.emplace_back(Segment(Point(double(s.x0 - m.ox), double(s.y0 - m.oy)),
                                  Point(double(s.x1 - m.ox), double(s.y1 - m.oy))),
                          s.w);
    std::vector<Seg>().swap(segs_);
    insert_polled_into(m, arr, curves.begin(), curves.end());
  }
  m.poll();
  for (auto v = arr.vertices_begin(); v != arr.vertices_end(); ++v) {
    const auto& ap = v->point().approx();
    if (!ap.x().is_point() || !ap.y().is_point()) ++res.crossings;
  }
  if (res.crossings > 0)
    throw InputError(std::to_string(res.crossings) + " crossings of the polygons' boundaries lie between grid points",
                     "ppc_edges_from_polygons nodes such polygons with GEOS (snap rounding).");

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
  auto grid_xy = [&](const Point& p) {
    const XY a = approx_xy(p);  // a grid point: exact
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
    // canonical: a ring from its smallest point towards its smaller
    // neighbour, a line from its smaller end
    auto less = [](const XY& a, const XY& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); };
    const bool closed = line.front().x == line.back().x && line.front().y == line.back().y;
    if (closed) {
      line.pop_back();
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
