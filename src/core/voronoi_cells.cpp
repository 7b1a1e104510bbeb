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
  int32_t face = -1;  // the lowest face index of its cell
  bool outside = false;
};

void add_edge_crossing(double Y, const XY& a, const XY& b, std::vector<double>& xs) {
  if ((a.y < Y) == (b.y < Y)) return;
  xs.push_back(a.x + (Y - a.y) * (b.x - a.x) / (b.y - a.y));
}

}  // namespace

XY face_interior_point(const Model& m, Arrangement::Face_const_handle f) {
  (void)m;
  std::vector<std::pair<XY, XY>> segs;
  std::vector<double> ys;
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
  std::vector<double> xs;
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

  // the faces M1 found a site in
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    const int32_t fi = f->data().info;
    if (fi < 0 || m.faces[fi].parcel < 0) continue;
    const int32_t s = site_of[m.faces[fi].parcel];
    if (s >= 0 && (sites[s].face < 0 || fi < sites[s].face)) sites[s].face = fi;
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
  DT::Vertex_handle hint;
  size_t seen = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if ((++seen & 255) == 0) m.poll();
    const int32_t fi = f->data().info;
    if (fi < 0 || m.faces[fi].parcel >= 0) continue;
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
    if (s.face < 0 || fi < s.face) s.face = fi;
    ++r.labelled;
  }

  // the anomalies of the address points only
  std::vector<Anomaly> kept;
  auto parcel_index = [&](const std::string& id) -> int32_t {
    auto it = std::lower_bound(m.parcels.begin(), m.parcels.end(), id,
                               [](const Parcel& p, const std::string& v) { return p.id < v; });
    return it != m.parcels.end() && it->id == id ? static_cast<int32_t>(it - m.parcels.begin()) : -1;
  };
  const bool sorted = std::is_sorted(m.parcels.begin(), m.parcels.end(),
                                     [](const Parcel& a, const Parcel& b) { return a.id < b.id; });
  for (Anomaly& a : m.anomalies) {
    const int32_t pi = sorted ? parcel_index(a.parcel_id) : -1;
    const int32_t s = pi >= 0 ? site_of[pi] : -1;
    if (a.kind == "parcel_outside" && s >= 0) {
      if (!sites[s].outside) ++r.sites_outside;
      sites[s].outside = true;
      kept.push_back({"parcel_outside_clip", a.parcel_id, sites[s].face, std::move(a.wkb),
                      "the address point lies outside the clip area"});
    } else if (a.kind == "parcel_on_boundary") {
      kept.push_back(std::move(a));
    } else if (a.kind == "several_parcels_in_face" && s >= 0 && a.face >= 0 && m.faces[a.face].parcel >= 0 &&
               site_of[m.faces[a.face].parcel] != s) {
      a.detail += " (sites closer together than the Voronoi cells' linework can part)";
      kept.push_back(std::move(a));
    }
  }
  for (const Site& s : sites) {
    if (s.face < 0) ++r.sites_without_face;
    if (s.parcels.size() < 2) continue;
    for (int32_t i : s.parcels)
      kept.push_back({"several_parcels_at_point", m.parcels[i].id, s.face, w.point(m.to_global(s.x, s.y)),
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
