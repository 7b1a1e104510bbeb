// ppc core: the Voronoi baseline's cells (see voronoi_cells.h).
#include "voronoi_cells.h"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <numeric>
#include <tuple>
#include <utility>

#include "wkb.h"

namespace ppc {

namespace {

// Sites are on the integer grid (doubles): Epick's filtered predicates are
// exact on them, and the nearest-vertex search only compares distances.
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int32_t, K>;
using Tds = CGAL::Triangulation_data_structure_2<Vb>;
using DT = CGAL::Delaunay_triangulation_2<K, Tds>;

struct Site {
  double x = 0, y = 0;           // local grid units
  std::vector<int32_t> parcels;  // in id order
  int32_t code = -1;
  std::vector<int32_t> faces;  // the pieces of its cell (face indices)
};

void add_edge_crossing(double Y, const XY& a, const XY& b, std::vector<double>& xs) {
  if ((a.y < Y) == (b.y < Y)) return;
  xs.push_back(a.x + (Y - a.y) * (b.x - a.x) / (b.y - a.y));
}

// 1: q lies inside bounded face f, 0: on its boundary, -1: outside
// (exact predicates on the arrangement's double points: the parity of the
// boundary edges a ray to the left crosses).
int point_in_face(Arrangement::Face_const_handle f, const Point& q) {
  bool in = false, on = false;
  auto walk = [&](Arrangement::Ccb_halfedge_const_circulator c) {
    auto e = c;
    do {
      const Point &a = c->source()->point(), &b = c->target()->point();
      const auto o = CGAL::orientation(a, b, q);
      if (o == CGAL::COLLINEAR && std::min(a.x(), b.x()) <= q.x() && q.x() <= std::max(a.x(), b.x()) &&
          std::min(a.y(), b.y()) <= q.y() && q.y() <= std::max(a.y(), b.y()))
        on = true;
      // the edge spans q's height (half-open below); q right of it when
      // the turn from its lower to its upper end towards q is clockwise
      const bool a_below = a.y() < q.y(), b_below = b.y() < q.y();
      if (a_below != b_below && o == (a_below ? CGAL::RIGHT_TURN : CGAL::LEFT_TURN)) in = !in;
    } while (++c != e);
  };
  for (auto o = f->outer_ccbs_begin(); o != f->outer_ccbs_end(); ++o) walk(*o);
  for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) walk(*h);
  return on ? 0 : in ? 1 : -1;
}

}  // namespace

XY face_interior_point(const Model& m, Arrangement::Face_const_handle f) {
  (void)m;
  // (buffers kept across calls: a call per face)
  thread_local std::vector<std::pair<XY, XY>> segs;
  thread_local std::vector<double> ys, xs;
  segs.clear(), ys.clear(), xs.clear();
  auto walk = [&](Arrangement::Ccb_halfedge_const_circulator c) {
    auto e = c;
    do {
      const XY a = approx_xy(c->source()->point()), b = approx_xy(c->target()->point());
      segs.emplace_back(a, b);
      ys.push_back(a.y);
    } while (++c != e);
  };
  for (auto o = f->outer_ccbs_begin(); o != f->outer_ccbs_end(); ++o) walk(*o);
  for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) walk(*h);
  std::sort(ys.begin(), ys.end());
  ys.erase(std::unique(ys.begin(), ys.end()), ys.end());
  if (ys.size() < 2) throw std::logic_error("a bounded face without height");
  // the gap between two vertex heights that holds the middle height, else
  // (rounding left no double inside it) the widest gap
  const double mid = ys.front() + (ys.back() - ys.front()) / 2;
  size_t hi = static_cast<size_t>(std::upper_bound(ys.begin(), ys.end(), mid) - ys.begin());
  hi = std::min(std::max<size_t>(hi, 1), ys.size() - 1);
  double Y = ys[hi - 1] + (ys[hi] - ys[hi - 1]) / 2;
  if (!(ys[hi - 1] < Y && Y < ys[hi])) {
    size_t best = 1;
    for (size_t i = 1; i < ys.size(); ++i)
      if (ys[i] - ys[i - 1] > ys[best] - ys[best - 1]) best = i;
    Y = ys[best - 1] + (ys[best] - ys[best - 1]) / 2;
  }
  for (const auto& [a, b] : segs) add_edge_crossing(Y, a, b, xs);
  std::sort(xs.begin(), xs.end());
  // even-odd: the face lies between crossings 0-1, 2-3, ... (an edge with
  // the face on both sides crosses twice at one x: a run of width 0)
  double bx = 0, width = -1;
  for (size_t i = 0; i + 1 < xs.size(); i += 2)
    if (xs[i + 1] - xs[i] > width) width = xs[i + 1] - xs[i], bx = xs[i] + width / 2;
  if (width < 0) throw std::logic_error("a horizontal line through a face crosses no run of it");
  return {bx, Y};
}

VoronoiCellsResult label_voronoi_cells(Model& m) {
  Stopwatch sw;
  VoronoiCellsResult r;
  const WkbWriter w(m.srid);

  // the sites: address points, several parcels on one point as one site
  std::vector<int32_t> order;
  order.reserve(m.parcels.size());
  for (size_t i = 0; i < m.parcels.size(); ++i)
    if (!m.parcels[i].postcodes.empty()) order.push_back(static_cast<int32_t>(i));
  std::sort(order.begin(), order.end(), [&](int32_t a, int32_t b) {
    const Parcel &p = m.parcels[a], &q = m.parcels[b];
    return std::tie(p.gx, p.gy, a) < std::tie(q.gx, q.gy, b);
  });
  std::vector<Site> sites;
  std::vector<int32_t> site_of(m.parcels.size(), -1);
  for (size_t k = 0; k < order.size(); ++k) {
    if ((k & 1023) == 0) m.poll();
    const Parcel& p = m.parcels[order[k]];
    if (sites.empty() || m.parcels[sites.back().parcels.front()].gx != p.gx ||
        m.parcels[sites.back().parcels.front()].gy != p.gy) {
      sites.emplace_back();
      sites.back().x = p.gx - double(m.ox);
      sites.back().y = p.gy - double(m.oy);
    }
    sites.back().parcels.push_back(order[k]);
    site_of[order[k]] = static_cast<int32_t>(sites.size() - 1);
  }
  std::vector<int32_t>().swap(order);
  if (sites.empty()) throw InputError("no parcel has a postcode", "The Voronoi map is made of the address points.");
  for (Site& s : sites) {
    std::vector<std::string> pcs;
    for (int32_t i : s.parcels) pcs.insert(pcs.end(), m.parcels[i].postcodes.begin(), m.parcels[i].postcodes.end());
    std::sort(pcs.begin(), pcs.end());
    pcs.erase(std::unique(pcs.begin(), pcs.end()), pcs.end());
    s.code = m.intern_codes(pcs);
    if (s.parcels.size() > 1) r.sharing += s.parcels.size();
  }
  r.sites = sites.size();

  // the faces M1 found a site in (when it located the parcels)
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    const int32_t fi = f->data().info;
    if (fi < 0 || m.faces[fi].parcel < 0) continue;
    const int32_t s = site_of[m.faces[fi].parcel];
    if (s >= 0) sites[s].faces.push_back(fi);
  }

  // the others: the nearest site to a point inside
  DT dt;
  {
    std::vector<std::pair<K::Point_2, int32_t>> pts;
    pts.reserve(sites.size());
    for (size_t i = 0; i < sites.size(); ++i) pts.emplace_back(K::Point_2(sites[i].x, sites[i].y), int32_t(i));
    dt.insert(pts.begin(), pts.end());
  }
  m.poll();
  std::vector<Arrangement::Face_handle> handle(m.faces.size());
  DT::Vertex_handle hint;
  size_t seen = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if ((++seen & 255) == 0) m.poll();
    const int32_t fi = f->data().info;
    if (fi < 0) continue;
    handle[fi] = f;
    if (m.faces[fi].parcel >= 0 && site_of[m.faces[fi].parcel] >= 0) continue;  // holds its site
    const XY q = face_interior_point(m, f);
    hint = dt.nearest_vertex(K::Point_2(q.x, q.y), hint == DT::Vertex_handle() ? DT::Face_handle() : hint->face());
    Site& s = sites[hint->info()];
    FaceInfo& face = m.faces[fi];
    face.parcel = s.parcels.front();
    face.extra.clear();
    face.code = s.code;
    face.iteration = 0;
    face.infrastructure = false;
    face.origin = FaceOrigin::Addressed;
    s.faces.push_back(fi);
    ++r.labelled;
  }

  // The anomalies are the address points' only. Where a site lies: in one
  // of its cell's pieces, on a piece's boundary, or outside them all (then
  // outside the clip: the cell holds its site); a site without a piece
  // lies outside the clip, or its cell vanished on the grid.
  std::vector<Anomaly> kept;
  std::vector<Arrangement::Halfedge_const_handle> extent_edges;
  for (auto e = m.arr.edges_begin(); e != m.arr.edges_end(); ++e)
    if (e->data().extent) extent_edges.push_back(e);
  for (size_t k = 0; k < sites.size(); ++k) {
    if ((k & 255) == 0) m.poll();
    Site& s = sites[k];
    std::sort(s.faces.begin(), s.faces.end());
    const Point q(s.x, s.y);
    int where = -1;  // -1 outside its pieces, 0 on a boundary, 1 inside
    for (int32_t fi : s.faces) {
      where = std::max(where, point_in_face(handle[fi], q));
      if (where == 1) break;
    }
    const std::vector<uint8_t> at = w.point(m.to_global(s.x, s.y));
    const std::string& first = m.parcels[s.parcels.front()].id;
    const int32_t face = s.faces.empty() ? -1 : s.faces.front();
    if (s.faces.empty()) {
      ++r.sites_without_face;
      // inside the clip? the parity of the clip's edges a ray to the left crosses
      bool in = false;
      for (const auto& e : extent_edges) {
        const Point &a = e->source()->point(), &b = e->target()->point();
        const bool a_below = CGAL::compare_y(a, q) == CGAL::SMALLER, b_below = CGAL::compare_y(b, q) == CGAL::SMALLER;
        if (a_below != b_below && CGAL::orientation(a, b, q) == (a_below ? CGAL::RIGHT_TURN : CGAL::LEFT_TURN)) in = !in;
      }
      if (in || extent_edges.empty()) {
        kept.push_back({"site_without_cell", first, -1, at,
                        "no piece of this address point's Voronoi cell is left on the grid (a site within the grid "
                        "size of another)"});
        continue;
      }
      where = -1;
    }
    if (where < 0) {
      ++r.sites_outside;
      for (int32_t i : s.parcels)
        kept.push_back({"parcel_outside_clip", m.parcels[i].id, face, at, "the address point lies outside the clip area"});
    } else if (where == 0) {
      for (int32_t i : s.parcels)
        kept.push_back({"parcel_on_boundary", m.parcels[i].id, face, at,
                        "the address point lies on the boundary of its Voronoi cell (sites within the grid size)"});
    }
    if (s.parcels.size() > 1)
      for (int32_t i : s.parcels)
        kept.push_back({"several_parcels_at_point", m.parcels[i].id, face, at,
                        std::to_string(s.parcels.size()) + " parcels share this address point; one Voronoi cell serves them all"});
  }
  m.anomalies.swap(kept);

  const double t = sw.seconds();
  m.stat("sites", double(r.sites));
  m.stat("sites_outside_clip", double(r.sites_outside));
  m.stat("cells_outside_clip", double(r.sites_without_face));
  m.stat("parcels_sharing_a_point", double(r.sharing));
  m.stat("faces_given_nearest_site", double(r.labelled));
  m.stat("seconds_voronoi_cells", t);
  m.note("Voronoi cells: " + count_of(r.sites, "site", "sites") + " (" +
         count_of(r.sharing, "parcel", "parcels") + " sharing a point, " + std::to_string(r.sites_outside) +
         " outside the clip); " + count_of(r.labelled, "piece", "pieces") +
         " of cells without their site took the nearest site's postcodes" + m.secs(t));
  return r;
}

}  // namespace ppc
