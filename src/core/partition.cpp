#include "partition.h"

#include "sweep.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace ppc {

std::vector<FaceKey> m1_face_keys(const Model& m) {
  const std::vector<int32_t> rank = parcel_ranks(m);
  std::vector<FaceKey> keys(m.faces.size());
  size_t seen = 0;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if ((++seen & 1023) == 0) m.poll();
    const int32_t fi = f->data().info;
    if (fi < 0) continue;
    const int32_t s = m.faces[fi].source;
    if (s < 0 || static_cast<size_t>(s) >= keys.size())
      throw std::logic_error("partition: an M1 face has no M1 index");
    keys[static_cast<size_t>(s)] = face_key(m, f, rank);
  }
  return keys;
}

PartitionResult partition_select(const Model& m, const std::vector<FaceKey>& m1_keys,
                                 const std::unordered_set<std::string>& own) {
  if (!m.frame.on) throw std::logic_error("partition: no frame");
  PartitionResult res;
  const size_t n1 = m1_keys.size();
  const double fx0 = double(m.frame.x0 - m.ox), fy0 = double(m.frame.y0 - m.oy), fx1 = double(m.frame.x1 - m.ox),
               fy1 = double(m.frame.y1 - m.oy);
  struct Box {
    double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
    void add(const XY& p) { x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y); }
    void add(const Box& b) { x0 = std::min(x0, b.x0), y0 = std::min(y0, b.y0), x1 = std::max(x1, b.x1), y1 = std::max(y1, b.y1); }
  };
  auto m1_of = [&](int32_t fi) {
    const int32_t s = m.faces[static_cast<size_t>(fi)].source;
    if (s < 0 || static_cast<size_t>(s) >= n1) throw std::logic_error("partition: a face has no M1 face");
    return static_cast<size_t>(s);
  };
  // The box of every M1 face over all its parts' boundaries.
  std::vector<Box> box(n1);
  std::vector<char> infra(n1, 0);
  std::vector<int32_t> parcel(n1, -1);
  size_t seen = 0;
  auto each_ccb = [](Arrangement::Face_const_handle f, auto&& fn) {
    if (f->has_outer_ccb()) fn(f->outer_ccb());
    for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) fn(*h);
  };
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if ((++seen & 1023) == 0) m.poll();
    const int32_t fi = f->data().info;
    if (fi < 0) continue;
    const size_t s = m1_of(fi);
    const FaceInfo& info = m.faces[static_cast<size_t>(fi)];
    if (info.infrastructure) infra[s] = 1;
    parcel[s] = info.parcel;
    each_ccb(f, [&](Arrangement::Ccb_halfedge_const_circulator c) {
      auto e = c;
      do box[s].add(approx_xy(e->source()->point()));
      while (++e != c);
    });
  }
  std::vector<char> complete(n1, 0);
  for (size_t s = 0; s < n1; ++s) {
    const Box& b = box[s];
    complete[s] = b.x0 <= b.x1 && fx0 < b.x0 && b.x1 < fx1 && fy0 < b.y0 && b.y1 < fy1;
    res.complete_m1_faces += complete[s] ? 1 : 0;
  }
  // The parts of every M1 face, and the M1 faces touching one at a vertex.
  std::vector<std::vector<Arrangement::Face_const_handle>> parts(n1);
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f)
    if (f->data().info >= 0) parts[m1_of(f->data().info)].push_back(f);
  auto touching = [&](size_t s, auto&& fn) {
    for (Arrangement::Face_const_handle f : parts[s])
      each_ccb(f, [&](Arrangement::Ccb_halfedge_const_circulator c) {
        auto e = c;
        do {
          auto h = e->target()->incident_halfedges(), h0 = h;
          do {
            const int32_t gi = h->face()->data().info;
            if (gi >= 0 && m1_of(gi) != s) fn(m1_of(gi));
          } while (++h != h0);
        } while (++e != c);
      });
  };
  // Infrastructure M1 faces: every face touching a part at a vertex must be
  // complete (M2 reads their classification); the box of those that are
  // not, for the halo to grow to.
  std::vector<char> ring_ok(n1, 1);
  std::vector<Box> ring_box(n1);
  for (size_t s = 0; s < n1; ++s) {
    if ((s & 255) == 0) m.poll();
    if (!infra[s] || !complete[s]) continue;
    touching(s, [&](size_t g) {
      if (!complete[g]) ring_ok[s] = 0, ring_box[s].add(box[g]);
    });
  }
  // The faces without parcel that can be reached from an own face through
  // faces without parcel: this partition builds them (and so does every
  // other partition next to them; the stitch keeps one), so each must be
  // complete here. (A face of the map's outside is no face here, info -1,
  // once the halo reaches an open side; before, it is a face without
  // parcel that reaches the frame.)
  std::vector<char> mine(n1, 0), reached(n1, 0);
  std::vector<size_t> queue;
  for (size_t s = 0; s < n1; ++s)
    if (parcel[s] >= 0 && own.count(m.parcels[static_cast<size_t>(parcel[s])].id)) mine[s] = 1;
  // (reached: 1 in this search, 2 a group complete all round, 3 a group
  // that reaches an incomplete face, whose box bad_box holds)
  std::vector<Box> reach_box(n1), bad_box(n1);
  std::vector<char> reach_ok(n1, 1);
  for (size_t s = 0; s < n1; ++s) {
    if (!mine[s] || !complete[s]) continue;
    if ((s & 255) == 0) m.poll();
    queue.clear();
    Box bad;
    bool ok = true;
    auto visit = [&](size_t g) {
      if (parcel[g] >= 0 || reached[g] == 2 || reached[g] == 1) return;
      if (reached[g] == 3) {
        ok = false, bad.add(bad_box[g]);
      } else if (!complete[g]) {
        ok = false, bad.add(box[g]);
      } else if (infra[g] && !ring_ok[g]) {
        // (a gap split like infrastructure: its neighbours must be complete too)
        ok = false, bad.add(ring_box[g]);
      } else {
        reached[g] = 1, queue.push_back(g);
      }
    };
    touching(s, visit);
    for (size_t i = 0; i < queue.size(); ++i) {
      if ((i & 255) == 0) m.poll();
      touching(queue[i], visit);
    }
    for (size_t g : queue) reached[g] = ok ? 2 : 3, bad_box[g] = bad;
    if (!ok) reach_ok[s] = 0, reach_box[s].add(bad);
  }
  // Ownership per M1 face.
  std::vector<char> owned(n1, 0);
  for (size_t s = 0; s < n1; ++s) {
    const bool exact = complete[s] && (!infra[s] || ring_ok[s]);
    if (parcel[s] < 0) {
      owned[s] = exact && reached[s] == 2;
      res.shared_faces += owned[s] ? 1 : 0;
    } else if (mine[s]) {
      owned[s] = exact && reach_ok[s];
      res.owned_m1_faces += owned[s] ? 1 : 0;
      if (!owned[s]) {
        Box b = box[s];
        b.add(ring_box[s]);
        b.add(reach_box[s]);
        PartitionNeed need;
        need.parcel_id = m.parcels[static_cast<size_t>(parcel[s])].id;
        need.x0 = static_cast<int64_t>(std::floor(b.x0)) + m.ox, need.y0 = static_cast<int64_t>(std::floor(b.y0)) + m.oy;
        need.x1 = static_cast<int64_t>(std::ceil(b.x1)) + m.ox, need.y1 = static_cast<int64_t>(std::ceil(b.y1)) + m.oy;
        res.needs.push_back(std::move(need));
      }
    }
  }
  std::sort(res.needs.begin(), res.needs.end(),
            [](const PartitionNeed& a, const PartitionNeed& b) { return a.parcel_id < b.parcel_id; });
  const std::vector<int32_t> rank = parcel_ranks(m);
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if ((++seen & 1023) == 0) m.poll();
    const int32_t fi = f->data().info;
    if (fi < 0) continue;
    const size_t s = m1_of(fi);
    if (!owned[s]) continue;
    res.faces.push_back({fi, face_key(m, f, rank), m1_keys[s]});
  }
  std::sort(res.faces.begin(), res.faces.end(),
            [](const PartitionFace& a, const PartitionFace& b) { return a.face < b.face; });
  return res;
}

std::vector<std::pair<size_t, int32_t>> partition_anomalies(const Model& m, const PartitionResult& r,
                                                            const std::unordered_set<std::string>& own) {
  const size_t n1 = m.faces.size();
  std::vector<char> returned_m1(n1, 0), returned(n1, 0);
  for (const PartitionFace& pf : r.faces) {
    returned[static_cast<size_t>(pf.face)] = 1;
    const int32_t s1 = m.faces[static_cast<size_t>(pf.face)].source;
    if (s1 >= 0 && static_cast<size_t>(s1) < n1) returned_m1[static_cast<size_t>(s1)] = 1;
  }
  std::vector<std::pair<size_t, int32_t>> out;
  std::vector<size_t> at;  // anomalies to keep where their point lies
  for (size_t i = 0; i < m.anomalies.size(); ++i) {
    const Anomaly& a = m.anomalies[i];
    if (a.face >= 0 && static_cast<size_t>(a.face) < n1) {
      const int32_t s1 = m.faces[static_cast<size_t>(a.face)].source;
      if (s1 >= 0 && static_cast<size_t>(s1) < n1 && returned_m1[static_cast<size_t>(s1)]) out.emplace_back(i, s1);
    } else if (!a.parcel_id.empty()) {
      if (own.count(a.parcel_id)) out.emplace_back(i, -1);
    } else if (a.has_at) {
      at.push_back(i);
    }
  }
  if (at.empty()) return out;
  using Location = CGAL::Arr_point_location_result<Arrangement>::Type;
  std::vector<Point> queries;
  for (size_t i : at) queries.emplace_back(m.anomalies[i].at.x, m.anomalies[i].at.y);
  std::vector<std::pair<Point, Location>> found;
  m.locate_polled(m.arr, queries.begin(), queries.end(), std::back_inserter(found));
  auto is_returned = [&](Arrangement::Face_const_handle f) {
    return f->data().info >= 0 && static_cast<size_t>(f->data().info) < n1 && returned[static_cast<size_t>(f->data().info)];
  };
  std::vector<std::pair<XY, bool>> hit;  // per point: does it meet a returned face
  for (const auto& [pt, res] : found) {
    bool meets = false;
    if (const auto* f = boost::get<Arrangement::Face_const_handle>(&res)) {
      meets = is_returned(*f);
    } else if (const auto* h = boost::get<Arrangement::Halfedge_const_handle>(&res)) {
      meets = is_returned((*h)->face()) || is_returned((*h)->twin()->face());
    } else if (const auto* v = boost::get<Arrangement::Vertex_const_handle>(&res)) {
      if (!(*v)->is_isolated()) {
        auto c = (*v)->incident_halfedges(), c0 = c;
        do meets = meets || is_returned(c->face());
        while (++c != c0);
      } else {
        meets = is_returned((*v)->face());
      }
    }
    hit.emplace_back(approx_xy(pt), meets);
  }
  std::sort(hit.begin(), hit.end(), [](const auto& a, const auto& b) {
    return std::tie(a.first.x, a.first.y, a.second) < std::tie(b.first.x, b.first.y, b.second);
  });
  for (size_t i : at) {
    const XY& p = m.anomalies[i].at;
    auto it = std::lower_bound(hit.begin(), hit.end(), p, [](const auto& a, const XY& q) {
      return std::tie(a.first.x, a.first.y) < std::tie(q.x, q.y);
    });
    bool meets = false;
    for (; it != hit.end() && it->first.x == p.x && it->first.y == p.y; ++it) meets = meets || it->second;
    if (meets) out.emplace_back(i, -1);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace ppc
