#include "stitch.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

namespace ppc {

namespace {

// The stitched halfedges as M3's topology (assign.h).
class StitchTopology : public AssignTopology {
 public:
  StitchTopology(const Model& m, const HalfedgeTable& t) : m_(m), t_(t) {}
  void edges(const std::function<void(int32_t, int32_t, const XY&, const XY&)>& fn) const override {
    t_.each_edge([&](uint32_t h) { fn(t_.face(h), t_.face(t_.tw[h]), global(h), global(t_.nxt[h])); });
  }
  void boundary(int32_t f, const std::function<void(const XY&, int32_t)>& fn) const override {
    for (uint32_t h = t_.first[static_cast<size_t>(f)]; h < t_.first[static_cast<size_t>(f) + 1]; ++h)
      fn(global(h), t_.face(t_.tw[h]));
  }
  // (the stitched faces are in id order)
  bool before(int32_t a, int32_t b) const override { return a < b; }

 private:
  XY global(uint32_t h) const { return m_.to_global(t_.src[h].x, t_.src[h].y); }
  const Model& m_;
  const HalfedgeTable& t_;
};

}  // namespace

void append_walk(Arrangement::Face_const_handle f, std::vector<double>& w) {
  auto cycle = [&](Arrangement::Ccb_halfedge_const_circulator first) {
    const size_t at = w.size();
    w.push_back(0);
    auto e = first;
    do {
      const XY p = approx_xy(e->source()->point());
      w.push_back(p.x), w.push_back(p.y), w.push_back(double(static_cast<int>(e->data().kind)));
    } while (++e != first);
    w[at] = double((w.size() - at - 1) / 3);
  };
  if (f->has_outer_ccb()) cycle(f->outer_ccb());
  for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) cycle(*h);
}

void Stitch::add_face(int32_t id, int32_t source_id, const std::string& parcel_id, std::vector<std::string> postcodes,
                      bool infrastructure, const double* walk, size_t n_walk) {
  const std::string what = "the stitched face " + std::to_string(id);
  if (id != static_cast<int64_t>(m_.faces.size()) + 1)
    throw InputError(what + " is out of order: face " + std::to_string(m_.faces.size() + 1) + " was expected",
                     "The partitions' faces must be numbered 1, 2, ... without gaps (docs/partitioned.md).");
  if (source_id < 1) throw InputError(what + " has no M1 face id (" + std::to_string(source_id) + ")");
  // the walk: cycles of k >= 2 vertices, finite coordinates, kinds 0..3, exactly filling it
  size_t i = 0, added = 0;
  const size_t base = t_.src.size();
  while (i < n_walk) {
    const double kd = walk[i++];
    if (!(kd >= 2) || kd > double(n_walk) || kd != std::floor(kd) || static_cast<size_t>(kd) > (n_walk - i) / 3)
      throw InputError(what + "'s boundary walk is not well formed at element " + std::to_string(i),
                       "A walk is, per boundary cycle, its number of vertices k >= 2 and then k (x, y, kind) "
                       "triples.");
    const size_t k = static_cast<size_t>(kd);
    if (base + added + k >= HalfedgeTable::kNone)
      throw InputError("the stitched faces have more halfedges than a stitch can index (2^32 - 1)",
                       "Build the map in fewer, smaller pieces.");
    const uint32_t c0 = static_cast<uint32_t>(base + added);
    for (size_t j = 0; j < k; ++j, i += 3) {
      const XY p{walk[i], walk[i + 1]};
      const double kind = walk[i + 2];
      if (!std::isfinite(p.x) || !std::isfinite(p.y))
        throw InputError(what + "'s boundary walk has a coordinate that is not finite");
      if (!(kind >= 0 && kind <= 3) || kind != std::floor(kind))
        throw InputError(what + "'s boundary walk has an edge kind that is not 0, 1, 2 or 3 at element " +
                         std::to_string(i + 3));
      t_.src.push_back(p);
      t_.kind.push_back(static_cast<uint8_t>(kind));
      t_.face_of.push_back(static_cast<int32_t>(m_.faces.size()));
      t_.nxt.push_back(j + 1 < k ? c0 + static_cast<uint32_t>(j) + 1 : c0);
    }
    added += k;
  }
  if (added == 0) throw InputError(what + " has no boundary walk");
  t_.first.push_back(static_cast<uint32_t>(base + added));
  FaceInfo f;
  std::sort(postcodes.begin(), postcodes.end());
  postcodes.erase(std::unique(postcodes.begin(), postcodes.end()), postcodes.end());
  if (!postcodes.empty()) {
    f.code = m_.intern_codes(postcodes);
    f.iteration = 0;
  }
  f.id = id;
  f.source_id = source_id;
  f.infrastructure = infrastructure;
  if (!parcel_id.empty()) {
    Parcel p;
    p.id = parcel_id;
    p.infrastructure = infrastructure;
    p.postcodes = std::move(postcodes);
    f.parcel = static_cast<int32_t>(m_.parcels.size());
    m_.parcels.push_back(std::move(p));
  }
  m_.faces.push_back(std::move(f));
  if ((m_.faces.size() & 1023) == 0) m_.poll();
}

// Each halfedge's twin: the halfedge from its target to its source. Sorted
// by (source, target); a pair that occurs twice means two faces claim the
// same side of an edge.
void Stitch::match() {
  const size_t n = t_.src.size();
  std::vector<uint32_t> by(n);
  std::iota(by.begin(), by.end(), 0u);
  auto key = [&](uint32_t h) { return std::make_pair(t_.src[h], t_.src[t_.nxt[h]]); };
  auto less = [&](uint32_t a, uint32_t b) {
    const XY &as = t_.src[a], &at = t_.src[t_.nxt[a]], &bs = t_.src[b], &bt = t_.src[t_.nxt[b]];
    return std::tie(as.x, as.y, at.x, at.y) < std::tie(bs.x, bs.y, bt.x, bt.y);
  };
  m_.poll();
  std::sort(by.begin(), by.end(), less);
  m_.poll();
  for (size_t i = 1; i < n; ++i)
    if (!less(by[i - 1], by[i])) {
      const uint32_t a = by[i - 1], b = by[i];
      const XY p = m_.to_global(t_.src[a].x, t_.src[a].y), q = m_.to_global(t_.src[t_.nxt[a]].x, t_.src[t_.nxt[a]].y);
      throw InputError("the stitched faces " + std::to_string(m_.faces[t_.face_of[a]].id) + " and " +
                           std::to_string(m_.faces[t_.face_of[b]].id) + " both lie left of the edge from (" +
                           std::to_string(p.x) + ", " + std::to_string(p.y) + ") to (" + std::to_string(q.x) + ", " +
                           std::to_string(q.y) + "): they overlap",
                       "Two partitions built the same face differently, or a face was stitched twice.");
    }
  t_.tw.assign(n, HalfedgeTable::kNone);
  t_.marks.assign(n, 0);
  for (uint32_t h = 0; h < n; ++h) {
    if ((h & 65535) == 0) m_.poll();
    const auto [s, d] = key(h);
    size_t lo = 0, hi = n;  // the first (d, s) or after
    while (lo < hi) {
      const size_t mid = (lo + hi) / 2;
      const uint32_t g = by[mid];
      const XY &gs = t_.src[g], &gt = t_.src[t_.nxt[g]];
      if (std::tie(gs.x, gs.y, gt.x, gt.y) < std::tie(d.x, d.y, s.x, s.y))
        lo = mid + 1;
      else
        hi = mid;
    }
    if (lo < n) {
      const uint32_t g = by[lo];
      const XY &gs = t_.src[g], &gt = t_.src[t_.nxt[g]];
      if (gs.x == d.x && gs.y == d.y && gt.x == s.x && gt.y == s.y) t_.tw[h] = g;
    }
  }
  t_.edges = 0;
  t_.each_edge([&](uint32_t h) {
    ++t_.edges;
    if (t_.tw[h] != HalfedgeTable::kNone && t_.kind[h] != t_.kind[t_.tw[h]]) {
      const XY p = m_.to_global(t_.src[h].x, t_.src[h].y);
      throw InputError("the stitched faces " + std::to_string(m_.faces[t_.face_of[h]].id) + " and " +
                           std::to_string(m_.faces[t_.face_of[t_.tw[h]]].id) +
                           " give their common edge at (" + std::to_string(p.x) + ", " + std::to_string(p.y) +
                           ") different kinds",
                       "Two partitions built the same edge differently.");
    }
  });
}

MergeResult Stitch::run(bool nearest) {
  Stopwatch sw;
  match();
  m_.stat("stitch_halfedges", double(t_.src.size()));
  m_.stat("seconds_stitch_match", sw.seconds());
  m_.note("stitch: " + count_of(m_.faces.size(), "face", "faces") + ", " +
          count_of(t_.src.size(), "halfedge", "halfedges") + " matched into " + count_of(t_.edges, "edge", "edges") +
          m_.secs(sw.seconds()));
  assign(m_, StitchTopology(m_, t_), false, nearest);
  return merge(m_, t_);
}

EdgeRows Stitch::edge_rows() const { return ppc::edge_rows(m_, t_); }

}  // namespace ppc
