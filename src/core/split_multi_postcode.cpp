#include "split_multi_postcode.h"

#include <CGAL/intersections.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

namespace ppc {

namespace {

using FaceC = Arrangement::Face_const_handle;

struct RingEdge {
  XY a, b;        // local grid units
  int32_t other;  // the face across (index into Model::faces), -1 outside
};
using EdgeRing = std::vector<RingEdge>;

// The boundary of a face as rings, each starting at its lexicographically
// smallest vertex, the outer ring first and the holes by their start, so
// that sums over them do not depend on CGAL's choice of start halfedge.
std::vector<EdgeRing> rings_of(FaceC f) {
  std::vector<EdgeRing> rings;
  auto add = [&](Arrangement::Ccb_halfedge_const_circulator first) {
    EdgeRing r;
    auto c = first;
    do {
      r.push_back({approx_xy(c->source()->point()), approx_xy(c->target()->point()), c->twin()->face()->data().info});
    } while (++c != first);
    auto smaller = [](const RingEdge& p, const RingEdge& q) { return std::tie(p.a.x, p.a.y) < std::tie(q.a.x, q.a.y); };
    std::rotate(r.begin(), std::min_element(r.begin(), r.end(), smaller), r.end());
    rings.push_back(std::move(r));
  };
  if (f->has_outer_ccb()) add(f->outer_ccb());
  const size_t holes = rings.size();
  for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) add(*h);
  std::sort(rings.begin() + static_cast<std::ptrdiff_t>(holes), rings.end(), [](const EdgeRing& p, const EdgeRing& q) {
    return std::tie(p[0].a.x, p[0].a.y) < std::tie(q[0].a.x, q[0].a.y);
  });
  return rings;
}

// Area, centroid and central second moments of area (holes run clockwise
// and count negative).
struct Moments {
  double area = 0;
  XY c;
  double sxx = 0, syy = 0, sxy = 0;
};

Moments moments(const std::vector<EdgeRing>& rings) {
  Moments m;
  if (rings.empty() || rings[0].empty()) return m;
  const XY o = rings[0][0].a;  // small numbers: relative to the first vertex
  double a2 = 0, cx = 0, cy = 0;
  for (const EdgeRing& r : rings)
    for (const RingEdge& e : r) {
      double x0 = e.a.x - o.x, y0 = e.a.y - o.y, x1 = e.b.x - o.x, y1 = e.b.y - o.y;
      double cr = x0 * y1 - x1 * y0;
      a2 += cr;
      cx += (x0 + x1) * cr;
      cy += (y0 + y1) * cr;
    }
  if (a2 == 0) return m;
  m.area = a2 / 2;
  m.c = {o.x + cx / (3 * a2), o.y + cy / (3 * a2)};
  for (const EdgeRing& r : rings)
    for (const RingEdge& e : r) {
      double x0 = e.a.x - m.c.x, y0 = e.a.y - m.c.y, x1 = e.b.x - m.c.x, y1 = e.b.y - m.c.y;
      double cr = x0 * y1 - x1 * y0;
      m.sxx += (x0 * x0 + x0 * x1 + x1 * x1) * cr / 12;
      m.syy += (y0 * y0 + y0 * y1 + y1 * y1) * cr / 12;
      m.sxy += (x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0) * cr / 24;
    }
  return m;
}

double proj(XY p, XY c, XY u) { return (p.x - c.x) * u.x + (p.y - c.y) * u.y; }

// Area of the face on the side proj <= t (each ring clipped to the half-plane).
double area_below(const std::vector<EdgeRing>& rings, XY c, XY u, double t) {
  double a2 = 0;
  std::vector<XY> out;
  for (const EdgeRing& r : rings) {
    out.clear();
    for (const RingEdge& e : r) {
      double dp = proj(e.a, c, u) - t, dq = proj(e.b, c, u) - t;
      XY p{e.a.x - c.x, e.a.y - c.y}, q{e.b.x - c.x, e.b.y - c.y};
      if (dp <= 0) out.push_back(p);
      if ((dp < 0 && dq > 0) || (dp > 0 && dq < 0)) {
        double s = dp / (dp - dq);
        out.push_back({p.x + s * (q.x - p.x), p.y + s * (q.y - p.y)});
      }
    }
    for (size_t i = 0; i < out.size(); ++i) {
      const XY &p = out[i], &q = out[(i + 1) % out.size()];
      a2 += p.x * q.y - q.x * p.y;
    }
  }
  return a2 / 2;
}

struct Plan {
  int32_t face = -1;
  XY c, u;
  std::vector<double> cuts;        // positions along u, ascending
  std::vector<std::string> order;  // postcode of each strip
  std::vector<std::string> all;    // the face's postcodes
};

// Which postcode goes to which strip: the assignment that maximises the
// boundary each strip shares with addressed neighbours of its postcode.
std::vector<std::string> strip_order(const Model& m, const std::vector<EdgeRing>& rings, const Plan& plan) {
  const std::vector<std::string>& codes = plan.all;
  const size_t k = codes.size();
  auto strip_of = [&](double t) {
    return static_cast<size_t>(std::upper_bound(plan.cuts.begin(), plan.cuts.end(), t) - plan.cuts.begin());
  };
  // (strip, code, length, projection), summed in a fixed order
  std::vector<std::tuple<size_t, size_t, double, double>> ev;
  for (const EdgeRing& r : rings)
    for (const RingEdge& e : r) {
      if (e.other < 0) continue;
      const FaceInfo& o = m.faces[e.other];
      if (o.code < 0 || o.iteration != 0) continue;
      const std::vector<std::string>& theirs = m.codes[o.code];
      XY mid{(e.a.x + e.b.x) / 2, (e.a.y + e.b.y) / 2};
      double t = proj(mid, plan.c, plan.u), len = std::hypot(e.b.x - e.a.x, e.b.y - e.a.y);
      for (size_t ci = 0; ci < k; ++ci)
        if (std::binary_search(theirs.begin(), theirs.end(), codes[ci])) ev.emplace_back(strip_of(t), ci, len, t);
    }
  std::sort(ev.begin(), ev.end());
  std::vector<std::string> order(codes);
  if (k <= 7) {
    std::vector<double> w(k * k, 0.0);  // w[strip * k + code]
    for (const auto& [s, ci, len, t] : ev) w[s * k + ci] += len;
    std::vector<size_t> perm(k), best;
    for (size_t i = 0; i < k; ++i) perm[i] = i;
    double best_score = -1;
    do {
      double score = 0;
      for (size_t s = 0; s < k; ++s) score += w[s * k + perm[s]];
      if (score > best_score) best_score = score, best = perm;
    } while (std::next_permutation(perm.begin(), perm.end()));
    for (size_t s = 0; s < k; ++s) order[s] = codes[best[s]];
  } else {
    // many postcodes: by the mean position of their neighbours along the axis
    std::vector<double> sum(k, 0), wsum(k, 0);
    for (const auto& [s, ci, len, t] : ev) sum[ci] += len * t, wsum[ci] += len;
    std::vector<size_t> idx(k);
    for (size_t i = 0; i < k; ++i) idx[i] = i;
    auto key = [&](size_t i) { return wsum[i] > 0 ? sum[i] / wsum[i] : std::numeric_limits<double>::infinity(); };
    std::stable_sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return key(a) < key(b); });
    for (size_t s = 0; s < k; ++s) order[s] = codes[idx[s]];
  }
  return order;
}

}  // namespace

namespace {

std::string parcel_of(const Model& m, const FaceInfo& info) {
  return info.parcel >= 0 ? m.parcels[info.parcel].id : std::string();
}

// The positions along the plan's axis that cut the face's area into k
// equal strips (bisection); lo..hi is the face's extent along the axis.
std::vector<double> cut_positions(const std::vector<EdgeRing>& rings, const Plan& plan, double area, size_t k,
                                  double lo, double hi) {
  std::vector<double> out;
  for (size_t i = 1; i < k; ++i) {
    const double target = area * double(i) / double(k);
    double a = lo, b = hi;
    for (int it = 0; it < 100 && a < b; ++it) {
      double mid = a + (b - a) / 2;
      if (mid <= a || mid >= b) break;
      if (area_below(rings, plan.c, plan.u, mid) < target)
        a = mid;
      else
        b = mid;
    }
    out.push_back(a + (b - a) / 2);
  }
  return out;
}

using XK = ExactKernel;

// Strictly inside the face (exact predicates; a point on its boundary is not).
bool strictly_inside_exact(const std::vector<Arrangement::Halfedge_const_handle>& hes, const XK::Point_2& p) {
  bool in = false;
  for (auto h : hes) {
    const XK::Point_2 a(h->source()->point().x(), h->source()->point().y()),
        b(h->target()->point().x(), h->target()->point().y());
    CGAL::Orientation o = CGAL::orientation(a, b, p);
    if (o == CGAL::COLLINEAR && CGAL::collinear_are_ordered_along_line(a, p, b)) return false;
    bool a_up = CGAL::compare_y(a, p) == CGAL::LARGER, b_up = CGAL::compare_y(b, p) == CGAL::LARGER;
    if (a_up != b_up && ((b_up && o == CGAL::LEFT_TURN) || (a_up && o == CGAL::RIGHT_TURN))) in = !in;
  }
  return in;
}

// A double point exactly on segment ab near the exact point x of it:
// a + (k / 2^d) (b - a) for the nearest k, with the most fraction bits d
// (40 down to 8) at which that point is a double pair. False when none is.
bool on_edge_near(const Point& a, const Point& b, const XK::Point_2& x, Point& out) {
  const XK::Point_2 ea(a.x(), a.y()), eb(b.x(), b.y());
  if (x == ea) return out = a, true;
  if (x == eb) return out = b, true;
  const bool by_x = std::abs(b.x() - a.x()) >= std::abs(b.y() - a.y());
  const XK::FT t = by_x ? (x.x() - ea.x()) / (eb.x() - ea.x()) : (x.y() - ea.y()) / (eb.y() - ea.y());
  for (int d = 40; d >= 8; d -= 4) {
    const double scale = std::ldexp(1.0, d);
    const double k = std::floor(CGAL::to_double(t * XK::FT(scale)) + 0.5);
    if (!(k > 0 && k < scale)) continue;
    const XK::FT f = XK::FT(k) / XK::FT(scale);
    const XK::FT px = ea.x() + f * (eb.x() - ea.x()), py = ea.y() + f * (eb.y() - ea.y());
    const double dx = CGAL::to_double(px), dy = CGAL::to_double(py);
    if (XK::FT(dx) == px && XK::FT(dy) == py) return out = Point(dx, dy), true;
  }
  return false;
}

// Whether segment pq meets the face's boundary only at its ends (exact).
bool clear_of_boundary(const std::vector<Arrangement::Halfedge_const_handle>& hes, const Point& p, const Point& q) {
  const Kernel::Segment_2 pq(p, q);
  const XK::Point_2 ep(p.x(), p.y()), eq(q.x(), q.y());
  const XK::Segment_2 epq(ep, eq);
  for (auto h : hes) {
    const Point &a = h->source()->point(), &b = h->target()->point();
    if (!CGAL::do_intersect(pq, Kernel::Segment_2(a, b))) continue;
    auto x = CGAL::intersection(epq, XK::Segment_2(XK::Point_2(a.x(), a.y()), XK::Point_2(b.x(), b.y())));
    if (!x) continue;
    const XK::Point_2* at = boost::get<XK::Point_2>(&*x);
    if (at == nullptr || (*at != ep && *at != eq)) return false;
  }
  return true;
}

// Each cut line of the plan clipped exactly to the face: the pieces inside
// it, appended to cuts. The hits of a cut line with the face's edges are
// exact; each becomes a double point exactly on its edge (on_edge_near:
// the arrangement's points are doubles), and a piece is kept only when it
// meets the boundary at its ends alone. False when a cut line has no piece
// inside or a hit has no such point.
bool clip_cuts(Arrangement::Face_handle f, const Plan& plan, double wlo, double whi,
               std::vector<Model::NewSegment>& cuts) {
  const XY w{-plan.u.y, plan.u.x};
  std::vector<Arrangement::Halfedge_const_handle> hes;
  auto collect = [&](Arrangement::Ccb_halfedge_const_circulator first) {
    auto c = first;
    do hes.push_back(c);
    while (++c != first);
  };
  if (f->has_outer_ccb()) collect(f->outer_ccb());
  for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) collect(*h);
  struct Hit {
    XK::Point_2 x;  // exact
    Point p;        // on the edge
  };
  for (double t : plan.cuts) {
    XY base{plan.c.x + t * plan.u.x, plan.c.y + t * plan.u.y};
    const XK::Point_2 p0(base.x + (wlo - 1) * w.x, base.y + (wlo - 1) * w.y);
    const XK::Point_2 p1(base.x + (whi + 1) * w.x, base.y + (whi + 1) * w.y);
    const XK::Segment_2 chord(p0, p1);
    std::vector<Hit> hits;
    for (auto h : hes) {
      const Point &a = h->source()->point(), &b = h->target()->point();
      const XK::Segment_2 e(XK::Point_2(a.x(), a.y()), XK::Point_2(b.x(), b.y()));
      if (!CGAL::do_intersect(chord, e)) continue;
      auto x = CGAL::intersection(chord, e);
      if (!x) continue;
      if (const XK::Point_2* q = boost::get<XK::Point_2>(&*x)) {
        Point on;
        if (!on_edge_near(a, b, *q, on)) return false;
        hits.push_back({*q, on});
      } else if (const XK::Segment_2* sg = boost::get<XK::Segment_2>(&*x)) {
        // an overlap ends at the edge's end points (the chord's lie outside the face)
        for (const XK::Point_2& q : {sg->source(), sg->target()}) {
          Point on;
          if (!on_edge_near(a, b, q, on)) return false;
          hits.push_back({q, on});
        }
      }
    }
    std::sort(hits.begin(), hits.end(), [&](const Hit& a, const Hit& b) {
      return CGAL::compare_distance_to_point(p0, a.x, b.x) == CGAL::SMALLER;
    });
    hits.erase(std::unique(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.x == b.x; }), hits.end());
    size_t pieces = 0;
    for (size_t j = 0; j + 1 < hits.size(); ++j)
      if (strictly_inside_exact(hes, CGAL::midpoint(hits[j].x, hits[j + 1].x))) {
        if (hits[j].p == hits[j + 1].p || !clear_of_boundary(hes, hits[j].p, hits[j + 1].p)) return false;
        cuts.push_back({hits[j].p, hits[j + 1].p, plan.face, EdgeKind::Split});
        ++pieces;
      }
    if (pieces == 0) return false;
  }
  return true;
}

// The plan of one face with k > 1 postcodes: its major axis, the cut
// positions, the cut segments (into cuts) and the strips' postcodes. False
// (reported) when the face cannot be split.
bool plan_face(Model& m, Arrangement::Face_handle f, Plan& plan, std::vector<Model::NewSegment>& cuts,
               SplitResult& res) {
  const int32_t fi = f->data().info;
  const FaceInfo& info = m.faces[fi];
  plan.face = fi;
  plan.all = m.codes[info.code];
  const size_t k = plan.all.size();
  std::vector<EdgeRing> rings = rings_of(f);
  Moments mo = moments(rings);
  if (!(mo.area > 0)) {
    ++res.failed;
    m.add_anomaly("split_failed", parcel_of(m, info), fi, {}, "the face has no area to split");
    return false;
  }
  // the major axis (towards +x; a square or a circle: the x axis)
  double th = 0.5 * std::atan2(2 * mo.sxy, mo.sxx - mo.syy);
  plan.c = mo.c;
  plan.u = {std::cos(th), std::sin(th)};
  const XY w{-plan.u.y, plan.u.x};
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, wlo = lo, whi = -lo;
  for (const EdgeRing& r : rings)
    for (const RingEdge& e : r) {
      double t = proj(e.a, plan.c, plan.u), s = proj(e.a, plan.c, w);
      lo = std::min(lo, t), hi = std::max(hi, t), wlo = std::min(wlo, s), whi = std::max(whi, s);
    }
  plan.cuts = cut_positions(rings, plan, mo.area, k, lo, hi);
  const size_t before = cuts.size();
  if (!clip_cuts(f, plan, wlo, whi, cuts)) {
    cuts.resize(before);
    ++res.failed;
    m.add_anomaly("split_failed", parcel_of(m, info), fi, {},
                  "no cut line could be placed inside the face; it keeps its " + std::to_string(k) + " postcodes");
    return false;
  }
  plan.order = strip_order(m, rings, plan);
  return true;
}

// After the cuts went into the arrangement: every part of a planned face
// gets the postcode of the strip its centroid lies in.
void give_strips(Model& m, const std::vector<Plan>& plans, const Model::SplitOutcome& split, SplitResult& res,
                 size_t& seen) {
  std::vector<int32_t> plan_of(m.faces.size(), -1);
  for (size_t i = 0; i < plans.size(); ++i) plan_of[plans[i].face] = static_cast<int32_t>(i);
  std::vector<std::vector<int32_t>> parts(plans.size());
  std::vector<std::vector<size_t>> strips(plans.size());
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if ((++seen & 255) == 0) m.poll();
    const int32_t fi = f->data().info;
    if (fi < 0) continue;
    const int32_t src = split.part_of[fi];
    const int32_t pi = src >= 0 && static_cast<size_t>(src) < plan_of.size() ? plan_of[src] : -1;
    if (pi < 0) continue;
    const Plan& plan = plans[pi];
    Moments mo = moments(rings_of(f));
    double t = proj(mo.c, plan.c, plan.u);
    parts[pi].push_back(fi);
    strips[pi].push_back(
        static_cast<size_t>(std::upper_bound(plan.cuts.begin(), plan.cuts.end(), t) - plan.cuts.begin()));
  }
  for (size_t pi = 0; pi < plans.size(); ++pi) {
    const Plan& plan = plans[pi];
    std::vector<bool> used(plan.order.size(), false);
    for (size_t s : strips[pi]) used[s] = true;
    if (std::find(used.begin(), used.end(), false) != used.end()) {
      // a strip without a part would lose its postcode: the parts keep them all
      ++res.failed;
      m.add_anomaly("split_failed", parcel_of(m, m.faces[plan.face]), plan.face, {},
                    "a strip of the split found no part; the parts keep all " + std::to_string(plan.all.size()) +
                        " postcodes");
      continue;
    }
    for (size_t j = 0; j < parts[pi].size(); ++j) m.faces[parts[pi][j]].code = m.intern_codes({plan.order[strips[pi][j]]});
    ++res.faces;
    res.parts += parts[pi].size();
  }
}

}  // namespace

SplitResult split_multi_postcode_faces(Model& m) {
  Stopwatch sw;
  SplitResult res;
  std::vector<Plan> plans;
  std::vector<Model::NewSegment> cuts;
  size_t seen = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if ((++seen & 255) == 0) m.poll();
    const int32_t fi = f->data().info;
    if (fi < 0) continue;
    const FaceInfo& info = m.faces[fi];
    if (info.code < 0 || m.codes[info.code].size() < 2) continue;
    Plan plan;
    if (plan_face(m, f, plan, cuts, res)) plans.push_back(std::move(plan));
  }
  res.cuts = cuts.size();
  double t_plan = sw.seconds();
  if (!cuts.empty()) {
    Model::SplitOutcome split = m.split_faces(cuts);
    std::vector<Model::NewSegment>().swap(cuts);
    if (split.lost)
      m.add_anomaly("face_without_source", {}, -1, {}, std::to_string(split.lost) + " faces could not be traced back");
    give_strips(m, plans, split, res, seen);
  }
  double t_all = sw.seconds();
  m.stat("split_faces", double(res.faces));
  m.stat("split_parts", double(res.parts));
  m.stat("split_cuts", double(res.cuts));
  m.stat("split_failed", double(res.failed));
  m.stat("seconds_split", t_all);
  m.note("split: " + count_of(res.faces, "face", "faces") + " with several postcodes split into " +
         count_of(res.parts, "part", "parts") + " by " + count_of(res.cuts, "cut segment", "cut segments") + " (" +
         std::to_string(res.failed) + " left whole)" + m.secs(t_plan) + "; rebuilt" + m.secs(t_all - t_plan));
  return res;
}

}  // namespace ppc
