#include "assign.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <tuple>
#include <unordered_map>

#include "output.h"
#include "union_find.h"
#include "wkb.h"

namespace ppc {

namespace {

double point_segment(const XY& p, const XY& a, const XY& b) {
  const double dx = b.x - a.x, dy = b.y - a.y, l2 = dx * dx + dy * dy;
  double t = l2 > 0 ? ((p.x - a.x) * dx + (p.y - a.y) * dy) / l2 : 0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(p.x - (a.x + t * dx), p.y - (a.y + t * dy));
}

// Code order for ties: by the postcode set itself.
std::vector<int32_t> code_ranks(const Model& m) {
  std::vector<int32_t> rank(m.codes.size()), order(m.codes.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int32_t>(i);
  std::sort(order.begin(), order.end(), [&](int32_t x, int32_t y) { return m.codes[x] < m.codes[y]; });
  for (size_t i = 0; i < order.size(); ++i) rank[order[i]] = static_cast<int32_t>(i);
  return rank;
}

// Adjacency with shared boundary length, summed over edges in whole
// nanometres: integer sums do not depend on the order of the edges (a sum
// of doubles does in its last bits, and so could a tie), so the same faces
// and edges give the same assignment however the arrangement was built.
std::vector<std::unordered_map<int32_t, int64_t>> shared_lengths(Model& m, const AssignTopology& topo) {
  std::vector<std::unordered_map<int32_t, int64_t>> adj(m.faces.size());
  size_t seen = 0;
  topo.edges([&](int32_t a, int32_t b, const XY& p, const XY& q) {
    if ((++seen & 4095) == 0) m.poll();
    if (a < 0 || b < 0 || a == b) return;
    const int64_t len = std::llround(std::hypot(p.x - q.x, p.y - q.y) * 1e9);
    adj[a][b] += len;
    adj[b][a] += len;
  });
  m.poll();
  return adj;
}

// The boundary edges of the faces that have a postcode, with samples along
// them in a uniform grid (counting sort by cell): a segment within d of a
// point has a sample within d + cell/2 of it.
class CodedEdges {
 public:
  struct Seg {
    XY a, b;
    int32_t code;  // the better-ranked postcode set of its coded sides
  };
  CodedEdges(const Model& m, const AssignTopology& topo, const std::vector<int32_t>& rank) {
    // (each edge from its smaller end: the distance's last bits do not
    // depend on which way round the topology keeps it)
    topo.edges([&](int32_t fa, int32_t fb, const XY& p, const XY& q) {
      if ((segs_.size() & 4095) == 0) m.poll();
      int32_t best = -1;
      for (int32_t fi : {fa, fb}) {
        if (fi < 0 || m.faces[fi].code < 0) continue;
        const int32_t c = m.faces[fi].code;
        if (best < 0 || rank[c] < rank[best]) best = c;
      }
      if (best < 0) return;
      if (std::tie(q.x, q.y) < std::tie(p.x, p.y))
        segs_.push_back({q, p, best});
      else
        segs_.push_back({p, q, best});
    });
    if (segs_.empty()) return;
    x0_ = x1_ = segs_[0].a.x, y0_ = y1_ = segs_[0].a.y;
    for (const Seg& g : segs_)
      for (const XY& p : {g.a, g.b}) x0_ = std::min(x0_, p.x), x1_ = std::max(x1_, p.x), y0_ = std::min(y0_, p.y), y1_ = std::max(y1_, p.y);
    const double w = std::max(x1_ - x0_, 1e-3), h = std::max(y1_ - y0_, 1e-3);
    cell_ = std::max(std::sqrt(w * h / double(segs_.size())), 1e-3);
    cell_ = std::max(cell_, std::max(w, h) / double(4 * segs_.size() + 16));  // a grid of O(segments) cells
    nx_ = static_cast<int64_t>(w / cell_) + 1, ny_ = static_cast<int64_t>(h / cell_) + 1;
    // samples: both ends and every cell along the segment, counted first
    std::vector<int64_t> cell_of;
    std::vector<int32_t> seg_of;
    for (size_t i = 0; i < segs_.size(); ++i) {
      if ((i & 4095) == 0) m.poll();
      const Seg& g = segs_[i];
      const double len = std::hypot(g.b.x - g.a.x, g.b.y - g.a.y);
      const int64_t k = static_cast<int64_t>(len / cell_) + 1;
      for (int64_t j = 0; j <= k; ++j) {
        const double t = double(j) / double(k);
        cell_of.push_back(cell(g.a.x + t * (g.b.x - g.a.x), g.a.y + t * (g.b.y - g.a.y)));
        seg_of.push_back(static_cast<int32_t>(i));
      }
    }
    start_.assign(static_cast<size_t>(nx_ * ny_ + 1), 0);
    for (int64_t c : cell_of) ++start_[static_cast<size_t>(c) + 1];
    for (size_t i = 1; i < start_.size(); ++i) start_[i] += start_[i - 1];
    items_.resize(cell_of.size());
    std::vector<int64_t> fill(start_.begin(), start_.end() - 1);
    for (size_t i = 0; i < cell_of.size(); ++i) {
      if ((i & 65535) == 0) m.poll();
      items_[static_cast<size_t>(fill[static_cast<size_t>(cell_of[i])]++)] = seg_of[i];
    }
  }
  bool empty() const { return segs_.empty(); }

  // The nearest coded edge to any of the points (all inside [bx0, bx1] x
  // [by0, by1]): its postcode set and distance; ties go to the better
  // rank, then to the point that `first` puts first (*which: its index).
  template <class First>
  std::pair<int32_t, double> nearest(const Model& m, const std::vector<XY>& pts, double bx0, double by0, double bx1,
                                     double by1, const std::vector<int32_t>& rank, const First& first,
                                     size_t* which) const {
    int32_t best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    if (stamp_.size() != segs_.size()) stamp_.assign(segs_.size(), 0);
    ++call_;
    const int64_t cx0 = clampx(bx0), cx1 = clampx(bx1), cy0 = clampy(by0), cy1 = clampy(by1);
    for (int64_t r = 0;; ++r) {
      m.poll();
      // a cell of ring r is at least (r - 1) cells from the box
      if (best >= 0 && double(r - 1) * cell_ > best_d + cell_) break;
      const int64_t lx = cx0 - r, hx = cx1 + r, ly = cy0 - r, hy = cy1 + r;
      auto visit = [&](int64_t x, int64_t y) {
        if (x < 0 || y < 0 || x >= nx_ || y >= ny_) return;
        const size_t c = static_cast<size_t>(y * nx_ + x);
        for (int64_t i = start_[c]; i < start_[c + 1]; ++i) {
          const int32_t s = items_[static_cast<size_t>(i)];
          if (stamp_[static_cast<size_t>(s)] == call_) continue;
          stamp_[static_cast<size_t>(s)] = call_;
          const Seg& g = segs_[static_cast<size_t>(s)];
          for (size_t k = 0; k < pts.size(); ++k) {
            const double d = point_segment(pts[k], g.a, g.b);
            if (d < best_d ||
                (d == best_d && (rank[g.code] < rank[best] || (g.code == best && first(k, *which)))))
              best = g.code, best_d = d, *which = k;
          }
        }
      };
      for (int64_t x = lx; x <= hx; ++x) {
        visit(x, ly);
        if (hy != ly) visit(x, hy);
      }
      for (int64_t y = ly + 1; y < hy; ++y) {
        visit(lx, y);
        if (hx != lx) visit(hx, y);
      }
      if (r == 0)
        for (int64_t y = ly + 1; y < hy; ++y)
          for (int64_t x = lx + 1; x < hx; ++x) visit(x, y);
      if (lx <= 0 && ly <= 0 && hx >= nx_ - 1 && hy >= ny_ - 1) break;  // every cell seen
    }
    return {best, best_d};
  }

 private:
  int64_t clampx(double x) const { return static_cast<int64_t>(std::clamp((x - x0_) / cell_, 0.0, double(nx_ - 1))); }
  int64_t clampy(double y) const { return static_cast<int64_t>(std::clamp((y - y0_) / cell_, 0.0, double(ny_ - 1))); }
  int64_t cell(double x, double y) const { return clampy(y) * nx_ + clampx(x); }
  std::vector<Seg> segs_;
  double x0_ = 0, y0_ = 0, x1_ = 0, y1_ = 0, cell_ = 1;
  int64_t nx_ = 1, ny_ = 1;
  std::vector<int64_t> start_;
  std::vector<int32_t> items_;
  mutable std::vector<uint32_t> stamp_;  // segments seen by the current call
  mutable uint32_t call_ = 0;
};

}  // namespace

// Every connected group of faces without postcode that region growing
// cannot reach gets, at one face, the postcode of the nearest face with
// one: the shortest distance from the group's boundary vertices to that
// face's boundary. The face seeded is the group's face at that vertex;
// growing then fills the rest of the group from it.
size_t seed_unreachable(Model& m, const AssignTopology& topo, const std::vector<int32_t>& todo,
                        const std::vector<std::unordered_map<int32_t, int64_t>>& adj, const std::vector<int32_t>& rank,
                        int32_t iteration) {
  CodedEdges coded(m, topo, rank);
  if (coded.empty()) return 0;
  std::vector<int32_t> group(m.faces.size(), -1);
  for (int32_t f : todo) group[f] = -2;
  // groups in the order of their M1 faces (indices are deterministic too:
  // the arrangement is built from sorted input)
  std::vector<int32_t> order = todo;
  std::stable_sort(order.begin(), order.end(),
                   [&](int32_t a, int32_t b) { return m.faces[a].source_id < m.faces[b].source_id; });
  size_t seeded = 0;
  WkbWriter w(m.srid);
  for (int32_t start : order) {
    if (group[start] != -2) continue;
    std::vector<int32_t> members{start};
    group[start] = start;
    for (size_t i = 0; i < members.size(); ++i)
      for (const auto& [g, len] : adj[members[i]])
        if (group[g] == -2) group[g] = start, members.push_back(g);
    // the group's boundary vertices (edges to faces outside the group)
    std::vector<XY> pts;
    std::vector<int32_t> at;
    double bx0 = 0, by0 = 0, bx1 = 0, by1 = 0;
    for (int32_t f : members) {
      m.poll();
      topo.boundary(f, [&](const XY& p, int32_t other) {
        if (other >= 0 && group[other] == start) return;
        if (pts.empty()) bx0 = bx1 = p.x, by0 = by1 = p.y;
        bx0 = std::min(bx0, p.x), bx1 = std::max(bx1, p.x), by0 = std::min(by0, p.y), by1 = std::max(by1, p.y);
        pts.push_back(p);
        at.push_back(f);
      });
    }
    if (pts.empty()) continue;
    size_t which = 0;
    auto first = [&](size_t k, size_t j) {
      if (pts[k].x != pts[j].x || pts[k].y != pts[j].y) return std::tie(pts[k].x, pts[k].y) < std::tie(pts[j].x, pts[j].y);
      return at[k] != at[j] && topo.before(at[k], at[j]);
    };
    auto [code, dist] = coded.nearest(m, pts, bx0, by0, bx1, by1, rank, first, &which);
    if (code < 0) continue;
    FaceInfo& seed = m.faces[at[which]];
    seed.code = code;
    seed.iteration = iteration;
    seed.nearest = true;
    ++seeded;
    std::string pcs;
    for (const std::string& pc : m.codes[code]) pcs += (pcs.empty() ? "" : ",") + pc;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3f", dist);
    m.add_anomaly("face_unreachable", seed.parcel >= 0 ? m.parcels[seed.parcel].id : std::string(), at[which],
                  w.point(pts[which]),
                  "no face with a postcode can be reached from this group of " + count_of(members.size(), "face", "faces") +
                      "; this face took postcode " + pcs + " of the nearest face, " + buf + " m away, and the group grew from it");
  }
  return seeded;
}

namespace {

// The arrangement as M3's topology.
class ArrangementTopology : public AssignTopology {
 public:
  explicit ArrangementTopology(const Model& m) : m_(m) {}
  void edges(const std::function<void(int32_t, int32_t, const XY&, const XY&)>& fn) const override {
    for (auto e = m_.arr.edges_begin(); e != m_.arr.edges_end(); ++e)
      fn(e->face()->data().info, e->twin()->face()->data().info, m_.to_global(e->source()->point()),
         m_.to_global(e->target()->point()));
  }
  void boundary(int32_t f, const std::function<void(const XY&, int32_t)>& fn) const override {
    auto fh = handle(f);
    auto look = [&](Arrangement::Ccb_halfedge_const_circulator first) {
      auto e = first;
      do fn(m_.to_global(e->source()->point()), e->twin()->face()->data().info);
      while (++e != first);
    };
    if (fh->has_outer_ccb()) look(fh->outer_ccb());
    for (auto h = fh->inner_ccbs_begin(); h != fh->inner_ccbs_end(); ++h) look(*h);
  }
  // by the keys the public ids will be given by (output.h)
  bool before(int32_t a, int32_t b) const override {
    if (rank_.empty()) rank_ = parcel_ranks(m_);
    return face_key(m_, handle(a), rank_) < face_key(m_, handle(b), rank_);
  }
  // (each face's key once)
  void sort_by_id(std::vector<int32_t>& faces) const override {
    if (rank_.empty()) rank_ = parcel_ranks(m_);
    std::vector<std::pair<FaceKey, int32_t>> keyed;
    keyed.reserve(faces.size());
    for (int32_t f : faces) keyed.emplace_back(face_key(m_, handle(f), rank_), f);
    std::sort(keyed.begin(), keyed.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    for (size_t i = 0; i < keyed.size(); ++i) faces[i] = keyed[i].second;
  }

 private:
  Arrangement::Face_const_handle handle(int32_t f) const {
    if (handle_.empty()) {
      handle_.resize(m_.faces.size());
      for (auto h = m_.arr.faces_begin(); h != m_.arr.faces_end(); ++h)
        if (h->data().info >= 0) handle_[static_cast<size_t>(h->data().info)] = h;
    }
    return handle_[static_cast<size_t>(f)];
  }
  const Model& m_;
  mutable std::vector<Arrangement::Face_const_handle> handle_;
  mutable std::vector<int32_t> rank_;
};

}  // namespace

AssignStats assign(Model& m, bool skip_infrastructure, bool nearest) {
  return assign(m, ArrangementTopology(m), skip_infrastructure, nearest);
}

AssignStats assign(Model& m, const AssignTopology& topo, bool skip_infrastructure, bool nearest) {
  Stopwatch sw;
  AssignStats st;
  const size_t n = m.faces.size();
  std::vector<std::unordered_map<int32_t, int64_t>> adj = shared_lengths(m, topo);
  const std::vector<int32_t> rank = code_ranks(m);
  // Building groups (buildings.h): the faces of a group are one unit,
  // listed once, by the face that stands for it.
  const bool units = m.unit.size() == n;
  std::unordered_map<int32_t, std::vector<int32_t>> unit_faces;
  if (units)
    for (size_t i = 0; i < n; ++i)
      if (m.unit[i] >= 0) unit_faces[m.unit[i]].push_back(static_cast<int32_t>(i));
  auto each_face = [&](int32_t f, auto&& fn) {
    auto u = units && m.unit[f] == f ? unit_faces.find(f) : unit_faces.end();
    if (u == unit_faces.end())
      fn(f);
    else
      for (int32_t g : u->second) fn(g);
  };
  std::vector<int32_t> todo;
  int32_t offset = 0;
  for (size_t i = 0; i < n; ++i) {
    offset = std::max(offset, m.faces[i].iteration);
    if (units && m.unit[i] >= 0 && m.unit[i] != static_cast<int32_t>(i)) continue;
    bool infra = false;
    each_face(static_cast<int32_t>(i), [&](int32_t g) { infra = infra || m.faces[g].infrastructure; });
    if (m.faces[i].code < 0 && !(skip_infrastructure && infra)) todo.push_back(static_cast<int32_t>(i));
  }
  std::vector<std::pair<int32_t, int32_t>> decided;
  std::unordered_map<int32_t, int64_t> sum;
  int32_t seeded_round = 0;
  bool first_round = true;
  while (!todo.empty()) {
    m.poll();
    decided.clear();
    std::vector<int32_t> rest;
    for (int32_t f : todo) {
      // a group held by an address takes its postcode set in the first round
      if (units && m.unit[f] == f && m.unit_code[f] >= 0) {
        if (first_round)
          decided.emplace_back(f, m.unit_code[f]);
        else
          rest.push_back(f);
        continue;
      }
      sum.clear();
      each_face(f, [&](int32_t h) {
        for (auto& [g, len] : adj[h]) {
          int32_t c = m.faces[g].code;
          if (c >= 0) sum[c] += len;
        }
      });
      if (sum.empty()) {
        rest.push_back(f);
        continue;
      }
      int32_t best = -1;
      int64_t best_len = -1;
      bool tie = false;
      for (auto& [c, len] : sum) {
        if (len > best_len || (len == best_len && rank[c] < rank[best])) {
          tie = len == best_len;
          best = c, best_len = len;
        } else if (len == best_len) {
          tie = true;
        }
      }
      if (tie) ++st.ties;
      decided.emplace_back(f, best);
    }
    first_round = false;
    if (decided.empty()) {
      // stuck: seed the unreachable groups (once) and grow on from them
      if (!nearest || skip_infrastructure || seeded_round > 0 || todo.empty()) break;
      seeded_round = offset + st.rounds + 1;
      std::vector<int32_t> todo_faces;
      for (int32_t f : todo) each_face(f, [&](int32_t g) { todo_faces.push_back(g); });
      st.nearest = seed_unreachable(m, topo, todo_faces, adj, rank, seeded_round);
      if (st.nearest == 0) break;
      ++st.rounds;
      std::vector<int32_t> rest2;
      for (int32_t f : todo) {
        // a building group seeded at one face: all of it
        int32_t c = -1;
        each_face(f, [&](int32_t g) { c = c >= 0 ? c : m.faces[g].code; });
        if (c < 0) {
          rest2.push_back(f);
          continue;
        }
        each_face(f, [&](int32_t g) {
          if (m.faces[g].code >= 0) return;
          m.faces[g].code = c;
          m.faces[g].iteration = seeded_round;
          ++st.assigned;
        });
      }
      st.assigned += st.nearest;
      todo.swap(rest2);
      continue;
    }
    ++st.rounds;
    for (const auto& d : decided) {
      const int32_t c = d.second;  // (C++17: a lambda cannot capture a structured binding)
      each_face(d.first, [&](int32_t g) {
        m.faces[g].code = c;
        m.faces[g].iteration = offset + st.rounds;
        ++st.assigned;
      });
    }
    todo.swap(rest);
  }
  {
    std::vector<int32_t> left;
    for (int32_t f : todo) each_face(f, [&](int32_t g) { left.push_back(g); });
    todo.swap(left);
  }
  st.unassigned = todo.size();
  if (skip_infrastructure) {
    // phase 1: the faces left over may still be reached through roads later
    double t1 = sw.seconds();
    m.stat("assign_phase1_rounds", st.rounds);
    m.stat("faces_assigned_phase1", double(st.assigned));
    m.stat("seconds_M3_phase1", t1);
    m.note("M3 assign, phase 1 (up to infrastructure): " + count_of(st.assigned, "face", "faces") +
           " got a postcode in " + count_of(st.rounds, "round", "rounds") + m.secs(t1));
    return st;
  }
  // by M1 face (the id the anomaly shows), not by index: parts of a split
  // face get their indices in the order the split made them
  std::stable_sort(todo.begin(), todo.end(),
                   [&](int32_t a, int32_t b) { return m.faces[a].source_id < m.faces[b].source_id; });
  for (int32_t f : todo) {
    const FaceInfo& info = m.faces[f];
    m.add_anomaly("face_unassigned", info.parcel >= 0 ? m.parcels[info.parcel].id : std::string(), f, {},
                  "no face with a postcode can be reached from this face; it keeps no postcode");
  }
  double t = sw.seconds();
  m.stat("assign_rounds", st.rounds);
  m.stat("faces_assigned", double(st.assigned));
  m.stat("faces_unassigned", double(st.unassigned));
  m.stat("faces_seeded_nearest", double(st.nearest));
  m.stat("assign_ties", double(st.ties));
  m.stat("seconds_M3", t);
  m.note("M3 assign: " + count_of(st.assigned, "face", "faces") + " got a postcode in " +
         count_of(st.rounds, "round", "rounds") + " (" + count_of(st.ties, "tie", "ties") +
         (st.nearest ? "; " + count_of(st.nearest, "unreachable group", "unreachable groups") +
                           " seeded from the nearest postcode"
                     : std::string()) +
         "), " + count_of(st.unassigned, "face", "faces") + " unassignable" + m.secs(t));
  return st;
}

}  // namespace ppc

namespace ppc {

ConnectStats connect_parts(Model& m) { return connect_parts(m, ArrangementTopology(m)); }

ConnectStats connect_parts(Model& m, const AssignTopology& topo) {
  Stopwatch sw;
  ConnectStats st;
  const size_t n = m.faces.size();
  // adjacency with shared length in whole nanometres, as M3's
  std::vector<std::vector<std::pair<int32_t, int64_t>>> adj(n);
  {
    std::vector<std::unordered_map<int32_t, int64_t>> a = shared_lengths(m, topo);
    for (size_t f = 0; f < n; ++f) {
      adj[f].assign(a[f].begin(), a[f].end());
      std::sort(adj[f].begin(), adj[f].end());
    }
  }
  // and each face's area (the shoelace sum over its edges, the face of an
  // edge's first side on its left), for the corridors' weight
  std::vector<double> area(n, 0);
  topo.edges([&](int32_t x, int32_t y, const XY& p, const XY& q) {
    const double cross = (p.x * q.y - q.x * p.y) / 2;
    if (x >= 0) area[x] += cross;
    if (y >= 0) area[y] -= cross;
  });
  for (double& x : area) x = std::fabs(x);
  const std::vector<int32_t> rank = code_ranks(m);
  auto addressed = [&](size_t f) { return m.faces[f].origin == FaceOrigin::Addressed; };
  // the faces with a code in public id order, each one's place in it
  // (others last), and those that may move (the order moves are tried in)
  std::vector<int64_t> pos(n, std::numeric_limits<int64_t>::max());
  std::vector<int32_t> movable;
  {
    std::vector<int32_t> coded;
    for (size_t f = 0; f < n; ++f)
      if (m.faces[f].code >= 0) coded.push_back(static_cast<int32_t>(f));
    topo.sort_by_id(coded);
    for (size_t i = 0; i < coded.size(); ++i) {
      pos[coded[i]] = static_cast<int64_t>(i);
      // (nor does a face a building holds to others: buildings.h)
      if (!addressed(static_cast<size_t>(coded[i])) && !(m.unit.size() == n && m.unit[coded[i]] >= 0))
        movable.push_back(coded[i]);
    }
  }
  // parts of one code among the given faces (their count)
  auto count_parts = [&](int32_t code, const std::vector<int32_t>& faces, std::vector<int32_t>& mark, int32_t& mark_no) {
    ++mark_no;
    size_t parts = 0;
    std::vector<int32_t> stack;
    for (int32_t f : faces) {
      if (m.faces[f].code != code || mark[f] == mark_no) continue;
      bool with_address = false;
      mark[f] = mark_no;
      stack.push_back(f);
      while (!stack.empty()) {
        const int32_t g = stack.back();
        stack.pop_back();
        if (addressed(g)) with_address = true;
        for (auto& [h, len] : adj[g])
          if (m.faces[h].code == code && mark[h] != mark_no) mark[h] = mark_no, stack.push_back(h);
      }
      if (with_address) ++parts;  // a part without address goes whole to a neighbour (rule 1)
    }
    return parts;
  };

  struct Choice {
    int32_t code = -1;
    size_t joined = 0;  // parts of `code` it touches
    int64_t len = 0;
  };
  auto better = [&](const Choice& a, const Choice& b) {  // a better than b
    if (b.code < 0) return true;
    if (a.joined != b.joined) return a.joined > b.joined;
    if (a.len != b.len) return a.len > b.len;
    return rank[a.code] < rank[b.code];
  };
  std::vector<int32_t> comp(n), comp_size, comp_rep;
  std::vector<uint8_t> comp_addr, comp_busy;
  std::vector<int32_t> parts_of(m.codes.size());
  std::vector<int32_t> stamp(n, -1);
  int32_t stamp_no = 0;
  // The neighbouring code that faces (of one code) would best go to: the
  // one whose parts they touch most (at least min_joined), then the longest
  // shared boundary, then by rank; `joined` gets the parts of it they touch.
  // False if there is none, or a part next to them moved in this round.
  auto choose = [&](const std::vector<int32_t>& faces, size_t min_joined, Choice& best,
                    std::vector<int32_t>& joined) {
    const int32_t own = m.faces[faces[0]].code;
    std::unordered_map<int32_t, Choice> by_code;
    std::unordered_map<int32_t, std::vector<int32_t>> touched;
    for (int32_t g : faces)
      for (auto& [h, len] : adj[g]) {
        const int32_t c = m.faces[h].code;
        if (c < 0 || c == own) continue;
        if (comp_busy[comp[h]]) return false;
        Choice& ch = by_code[c];
        ch.code = c, ch.len += len;
        touched[c].push_back(comp[h]);
      }
    best = Choice{};
    for (auto& [c, ch] : by_code) {
      std::vector<int32_t>& t = touched[c];
      std::sort(t.begin(), t.end());
      t.erase(std::unique(t.begin(), t.end()), t.end());
      ch.joined = t.size();
      if (ch.joined >= min_joined && better(ch, best)) best = ch;
    }
    if (best.code < 0) return false;
    joined = std::move(touched[best.code]);
    return true;
  };
  for (;;) {
    m.poll();
    // the parts: faces of one code joined across their shared edges
    UnionFind uf(n);
    for (size_t f = 0; f < n; ++f) {
      if (m.faces[f].code < 0) continue;
      for (auto& [g, len] : adj[f])
        if (m.faces[g].code == m.faces[f].code) uf.join(static_cast<int32_t>(f), g);
    }
    comp_size.assign(n, 0), comp_addr.assign(n, 0), comp_busy.assign(n, 0);
    std::fill(parts_of.begin(), parts_of.end(), 0);
    size_t parts = 0;
    for (size_t f = 0; f < n; ++f) {
      if (m.faces[f].code < 0) {
        comp[f] = -1;
        continue;
      }
      comp[f] = uf.find(static_cast<int32_t>(f));
      if (comp_size[comp[f]]++ == 0) ++parts, ++parts_of[m.faces[f].code];
      if (addressed(f)) comp_addr[comp[f]] = 1;
    }
    if (st.rounds == 0) st.parts_before = parts;
    st.parts_after = parts;
    size_t moved = 0;
    // 1. a part without address of a code that has another part: whole to a neighbour
    std::unordered_map<int32_t, std::vector<int32_t>> members_of;  // parts without address, in id order
    std::vector<int32_t> order;
    for (int32_t f : movable) {
      const int32_t k = comp[f];
      if (k < 0 || comp_addr[k] || parts_of[m.faces[f].code] < 2) continue;
      std::vector<int32_t>& v = members_of[k];
      if (v.empty()) order.push_back(k);
      v.push_back(f);
    }
    for (int32_t k : order) {
      const std::vector<int32_t>& members = members_of[k];
      Choice best;
      std::vector<int32_t> joined;
      if (comp_busy[k] || !choose(members, 1, best, joined)) continue;
      for (int32_t g : members) m.faces[g].code = best.code;
      comp_busy[k] = 1;
      for (int32_t t : joined) comp_busy[t] = 1;
      ++st.parts_moved, ++moved;
    }
    // 2. a face without address between parts of another code: joins them
    for (int32_t f : movable) {
      const int32_t k = comp[f];
      if (k < 0 || comp_busy[k]) continue;
      Choice best;
      std::vector<int32_t> joined;
      if (!choose({f}, 2, best, joined) || (comp_size[k] == 1 && parts_of[m.faces[f].code] == 1)) continue;
      // its own part must stay connected without it (or be the face alone)
      std::vector<int32_t> own;
      for (auto& [h, len] : adj[f])
        if (comp[h] == k) own.push_back(h);
      if (!own.empty()) {
        ++stamp_no;
        stamp[f] = stamp_no;
        std::vector<int32_t> stack{own[0]};
        stamp[own[0]] = stamp_no;
        size_t reached = 1;
        while (!stack.empty()) {
          const int32_t g = stack.back();
          stack.pop_back();
          if ((reached & 4095) == 0) m.poll();
          for (auto& [h, len] : adj[g])
            if (comp[h] == k && stamp[h] != stamp_no) stamp[h] = stamp_no, ++reached, stack.push_back(h);
        }
        if (reached != static_cast<size_t>(comp_size[k]) - 1) continue;
      }
      m.faces[f].code = best.code;
      comp_busy[k] = 1;
      for (int32_t t : joined) comp_busy[t] = 1;
      ++st.faces_moved, ++moved;
    }
    // 3. a corridor: the faces without address of least area that lead
    //    from one part of a code to another take that code, when the parts
    //    with an address of the codes it touches fall in number
    if (moved == 0) {
      std::vector<std::vector<int32_t>> faces_of(m.codes.size());
      for (size_t f = 0; f < n; ++f)
        if (m.faces[f].code >= 0) faces_of[m.faces[f].code].push_back(static_cast<int32_t>(f));
      std::vector<int32_t> codes;
      for (size_t c = 0; c < m.codes.size(); ++c)
        if (parts_of[c] >= 2) codes.push_back(static_cast<int32_t>(c));
      std::sort(codes.begin(), codes.end(), [&](int32_t a, int32_t b) { return rank[a] < rank[b]; });
      std::vector<int64_t> dist(n, -1);
      std::vector<int32_t> from(n), mark(n, -1);
      int32_t mark_no = 0;
      // faces whose loss would split their part (articulation points of
      // the graph of faces of one code): never in a corridor
      std::vector<uint8_t> cut(n, 0);
      {
        std::vector<int32_t> disc(n, -1), low(n, 0), parent(n, -1);
        std::vector<size_t> next_i(n, 0);
        int32_t timer = 0;
        for (size_t r = 0; r < n; ++r) {
          if (m.faces[r].code < 0 || disc[r] >= 0) continue;
          const int32_t code_r = m.faces[r].code;
          std::vector<int32_t> stack{static_cast<int32_t>(r)};
          disc[r] = low[r] = timer++;
          int32_t root_children = 0;
          while (!stack.empty()) {
            const int32_t u = stack.back();
            if (next_i[u] < adj[u].size()) {
              const int32_t v = adj[u][next_i[u]++].first;
              if (m.faces[v].code != code_r) continue;
              if (disc[v] < 0) {
                parent[v] = u;
                disc[v] = low[v] = timer++;
                if (u == static_cast<int32_t>(r)) ++root_children;
                stack.push_back(v);
              } else if (v != parent[u]) {
                low[u] = std::min(low[u], disc[v]);
              }
            } else {
              stack.pop_back();
              const int32_t p = parent[u];
              if (p >= 0) {
                low[p] = std::min(low[p], low[u]);
                if (p != static_cast<int32_t>(r) && low[u] >= disc[p]) cut[p] = 1;
              }
            }
          }
          if (root_children >= 2) cut[r] = 1;
        }
      }
      std::vector<int32_t> reached;  // faces whose dist is set
      // first without the faces whose loss splits their part, then with them
      for (int32_t code : codes)
      for (int attempt = 0; attempt < 2; ++attempt) {
        const bool use_cut = attempt == 0;
        m.poll();
        // the part of the first face (in id order) and the faces next to it
        int32_t start = -1;
        for (int32_t f : faces_of[code])
          if (start < 0 || pos[f] < pos[start]) start = f;
        const int32_t a = comp[start];
        if (comp_busy[a]) continue;
        // Dijkstra over faces without address of other codes, by area (mm²),
        // ties by id order
        using Item = std::tuple<int64_t, int64_t, int32_t>;
        std::vector<Item> heap;
        for (int32_t h : reached) dist[h] = -1;
        reached.clear();
        auto push = [&](int32_t h, int64_t d, int32_t prev) {
          if (dist[h] >= 0 && dist[h] <= d) return;
          if (dist[h] < 0) reached.push_back(h);
          dist[h] = d, from[h] = prev;
          heap.emplace_back(d, pos[h], h);
          std::push_heap(heap.begin(), heap.end(), std::greater<Item>());
        };
        for (int32_t f : faces_of[code]) {
          if (comp[f] != a) continue;
          for (auto& [h, len] : adj[f]) {
            const int32_t c = m.faces[h].code;
            if (c < 0 || c == code || addressed(h) || (use_cut && cut[h]) || comp_busy[comp[h]]) continue;
            push(h, std::llround(area[h] * 1e6), -1);
          }
        }
        int32_t end = -1, target = -1;
        while (!heap.empty()) {
          std::pop_heap(heap.begin(), heap.end(), std::greater<Item>());
          auto [d, ps, g] = heap.back();
          heap.pop_back();
          if (d != dist[g]) continue;
          bool done = false;
          for (auto& [h, len] : adj[g])
            if (m.faces[h].code == code && comp[h] != a) {
              if (target < 0 || pos[h] < pos[target]) target = h;
              done = true;
            }
          if (done) {
            end = g;
            break;
          }
          for (auto& [h, len] : adj[g]) {
            const int32_t c = m.faces[h].code;
            if (c < 0 || c == code || addressed(h) || (use_cut && cut[h]) || comp_busy[comp[h]]) continue;
            push(h, d + std::llround(area[h] * 1e6), g);
          }
        }
        if (end < 0) continue;
        const int32_t b = comp[target];
        if (comp_busy[b]) continue;
        // try it: the corridor takes the code; keep it if the parts fall
        std::vector<std::pair<int32_t, int32_t>> path;  // face, old code
        for (int32_t g = end; g >= 0; g = from[g]) path.emplace_back(g, m.faces[g].code);
        std::vector<int32_t> touched_codes{code};
        for (auto& [g, c] : path) touched_codes.push_back(c);
        std::sort(touched_codes.begin(), touched_codes.end());
        touched_codes.erase(std::unique(touched_codes.begin(), touched_codes.end()), touched_codes.end());
        size_t before = 0, after = 0;
        for (int32_t c : touched_codes) before += count_parts(c, faces_of[c], mark, mark_no);
        for (auto& [g, c] : path) m.faces[g].code = code;
        std::vector<int32_t> corridor_faces;
        for (auto& [g, c] : path) corridor_faces.push_back(g);
        for (int32_t c : touched_codes) {
          std::vector<int32_t> fs = faces_of[c];
          if (c == code) fs.insert(fs.end(), corridor_faces.begin(), corridor_faces.end());
          after += count_parts(c, fs, mark, mark_no);
        }
        if (after >= before) {
          for (auto& [g, c] : path) m.faces[g].code = c;
          continue;
        }
        comp_busy[a] = comp_busy[b] = 1;
        for (auto& [g, c] : path) comp_busy[comp[g]] = 1;
        st.faces_moved += path.size();
        ++st.corridors, ++moved;
        break;
      }
    }
    ++st.rounds;
    if (moved == 0) break;
  }
  const double t = sw.seconds();
  m.stat("connect_parts_before", double(st.parts_before));
  m.stat("connect_parts_after", double(st.parts_after));
  m.stat("connect_parts_moved", double(st.parts_moved));
  m.stat("connect_faces_moved", double(st.faces_moved));
  m.stat("connect_corridors", double(st.corridors));
  m.stat("seconds_connect_parts", t);
  m.note("connect parts: " + count_of(st.parts_moved, "part", "parts") + " without address moved whole, " +
         count_of(st.faces_moved, "face", "faces") + " joined parts of another postcode (" +
         count_of(st.corridors, "corridor", "corridors") + "); region parts " +
         std::to_string(st.parts_before) + " -> " + std::to_string(st.parts_after) + " in " +
         count_of(static_cast<size_t>(st.rounds), "round", "rounds") + m.secs(t));
  return st;
}

}  // namespace ppc
