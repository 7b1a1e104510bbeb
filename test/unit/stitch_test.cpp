// The stitch of a partitioned build (stitch.h): M3 and M4 on faces given
// as halfedge walks are the serial build's M3 and M4 on the arrangement,
// whatever order the walks come in; malformed or overlapping faces are
// refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "assign.h"
#include "merge.h"
#include "skeletonize.h"
#include "stitch.h"
#include "towns.h"
#include "wkb.h"

using namespace ppc;
using namespace ppc::test;

namespace {

// The road grid; east of it a 3 x 3 block of 30 m squares, all 4000AA
// except the centre (5000AA) and the north-west square (6000AA): the
// region closes around the centre at one vertex, (130, 60), so its walk
// touches itself there (a shell and a hole split at the vertex). The
// north-east square has no postcode (it grows one). Further east an island
// without postcode with a parcel inside it: no face with a postcode
// reaches them, so the nearest one's is taken.
void stitch_town(Loader& l) {
  grid(l);
  const char* code[3][3] = {{"4000AA", "4000AA", "4000AA"}, {"4000AA", "5000AA", "4000AA"}, {"6000AA", "4000AA", ""}};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      add_rect(l, 100 + 30 * c, 30 * r, 130 + 30 * c, 30 + 30 * r);
      const std::string id = "k" + std::to_string(r) + std::to_string(c);
      if (code[r][c][0])
        add_parcel(l, id, 115 + 30 * c, 15 + 30 * r, {code[r][c]});
      else
        add_parcel(l, id, 115 + 30 * c, 15 + 30 * r, {});
    }
  add_rect(l, 300, 0, 400, 100);
  add_rect(l, 330, 30, 370, 70);
  add_parcel(l, "i1", 310, 50, {});
  add_parcel(l, "i2", 350, 50, {});
}

struct FaceIn {
  int32_t id, source_id;
  std::string parcel;
  std::vector<std::string> postcodes;
  bool infrastructure;
  struct V {
    XY p;        // local coordinates
    int kind;    // EdgeKind of the halfedge to the next vertex
  };
  std::vector<std::vector<V>> cycles;
};

// The faces after M2, in id order, with their boundaries as the partitions
// write them (capi.cpp, ppc_run_partition).
std::vector<FaceIn> faces_after_m2(Model& m) {
  skeletonize(m, SkeletonOptions{});
  assign_face_ids(m);
  std::vector<FaceIn> out(m.faces.size());
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f) {
    if (f->data().info < 0) continue;
    const FaceInfo& info = m.faces[static_cast<size_t>(f->data().info)];
    FaceIn& r = out[static_cast<size_t>(info.id - 1)];
    r.id = info.id;
    r.source_id = info.source_id;
    r.parcel = info.parcel >= 0 ? m.parcels[static_cast<size_t>(info.parcel)].id : std::string();
    if (info.code >= 0) r.postcodes = m.codes[static_cast<size_t>(info.code)];
    r.infrastructure = info.infrastructure;
    // as the partitions write it (append_walk), read back
    std::vector<double> w;
    append_walk(f, w);
    for (size_t i = 0; i < w.size();) {
      const size_t k = static_cast<size_t>(w[i++]);
      r.cycles.emplace_back();
      for (size_t j = 0; j < k; ++j, i += 3) r.cycles.back().push_back({{w[i], w[i + 1]}, static_cast<int>(w[i + 2])});
    }
  }
  return out;
}

std::vector<double> walk_of(const FaceIn& f) {
  std::vector<double> w;
  for (const std::vector<FaceIn::V>& c : f.cycles) {
    w.push_back(double(c.size()));
    for (const FaceIn::V& v : c) w.push_back(v.p.x), w.push_back(v.p.y), w.push_back(double(v.kind));
  }
  return w;
}

struct Stitched {
  Model m;
  MergeResult r;
  EdgeRows edges;
};

void stitch(Stitched& s, const Model& like, const std::vector<FaceIn>& faces) {
  s.m.snap = like.snap, s.m.ox = like.ox, s.m.oy = like.oy, s.m.srid = like.srid, s.m.origin_fixed = true;
  Stitch st(s.m);
  for (const FaceIn& f : faces) {
    const std::vector<double> w = walk_of(f);
    st.add_face(f.id, f.source_id, f.parcel, f.postcodes, f.infrastructure, w.data(), w.size());
  }
  s.r = st.run(true);
  s.edges = st.edge_rows();
}

// The stitched edge rows are the serial map's (edge_rows), row for row.
void expect_same_edges(const Model& serial, const Stitched& s) {
  const EdgeRows a = edge_rows(serial);
  ASSERT_EQ(a.size(), s.edges.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(std::tie(a[i].left, a[i].right, a[i].kind), std::tie(s.edges[i].left, s.edges[i].right, s.edges[i].kind))
        << "edge row " << i + 1;
    EXPECT_TRUE(a[i].wkb == s.edges[i].wkb) << "edge row " << i + 1;
  }
}

void expect_same_map(const Model& serial, const MergeResult& a, const Model& sm, const MergeResult& b) {
  ASSERT_EQ(a.regions.size(), b.regions.size());
  EXPECT_EQ(a.map_q, b.map_q);
  EXPECT_EQ(a.edges_removed, b.edges_removed);
  WkbWriter w(28992);
  for (size_t i = 0; i < a.regions.size(); ++i) {
    const Region &x = a.regions[i], &y = b.regions[i];
    EXPECT_EQ(x.code < 0 ? std::vector<std::string>() : serial.codes[static_cast<size_t>(x.code)],
              y.code < 0 ? std::vector<std::string>() : sm.codes[static_cast<size_t>(y.code)]);
    EXPECT_EQ(w.multipolygon(x.geom), w.multipolygon(y.geom)) << "region " << i + 1;
    EXPECT_EQ(x.area, y.area);
    EXPECT_EQ(x.q, y.q);
    EXPECT_EQ(std::tie(x.faces, x.addressed, x.assigned, x.parts), std::tie(y.faces, y.addressed, y.assigned, y.parts));
  }
  for (const FaceInfo& f : serial.faces) {
    const FaceInfo& g = sm.faces[static_cast<size_t>(f.id - 1)];
    EXPECT_EQ(f.iteration, g.iteration) << "face " << f.id;
    EXPECT_EQ(f.nearest, g.nearest) << "face " << f.id;
    EXPECT_EQ(f.code < 0 ? std::vector<std::string>() : serial.codes[static_cast<size_t>(f.code)],
              g.code < 0 ? std::vector<std::string>() : sm.codes[static_cast<size_t>(g.code)])
        << "face " << f.id;
  }
}

}  // namespace

TEST(Stitch, IsTheSerialM3AndM4) {
  Model m;
  load_town(m, stitch_town);
  const std::vector<FaceIn> faces = faces_after_m2(m);
  const AssignStats as = assign(m);
  EXPECT_EQ(as.nearest, 1u);  // the island was seeded
  const MergeResult serial = merge(m);
  // 4000AA: a shell and a hole (the centre) split from one walk, and the
  // island as a second part
  size_t pinched = 0;
  for (const Region& r : serial.regions)
    for (const Polygon& p : r.geom) pinched += r.parts == 2 && !p.holes.empty();
  EXPECT_EQ(pinched, 1u);

  Stitched s;
  stitch(s, m, faces);
  expect_same_map(m, serial, s.m, s.r);
  expect_same_edges(m, s);
  size_t skeleton = 0;
  for (const EdgeRow& e : s.edges) skeleton += e.kind == EdgeKind::Skeleton;
  EXPECT_GT(skeleton, 0u);  // the road's centreline edges are rows of their own
}

TEST(Stitch, DoesNotDependOnWhereTheWalksStart) {
  Model m;
  load_town(m, stitch_town);
  std::vector<FaceIn> faces = faces_after_m2(m);
  assign(m);
  const MergeResult serial = merge(m);
  for (int variant = 1; variant <= 3; ++variant) {
    std::vector<FaceIn> v = faces;
    for (FaceIn& f : v) {
      for (std::vector<FaceIn::V>& c : f.cycles)
        std::rotate(c.begin(), c.begin() + static_cast<std::ptrdiff_t>((variant * 7) % c.size()), c.end());
      if (variant >= 2) std::reverse(f.cycles.begin(), f.cycles.end());
    }
    Stitched s;
    stitch(s, m, v);
    expect_same_map(m, serial, s.m, s.r);
    expect_same_edges(m, s);
  }
}

TEST(Stitch, RefusesFacesThatAreOutOfOrderMalformedOrOverlap) {
  Model like;
  load_town(like, stitch_town);
  const std::vector<FaceIn> faces = faces_after_m2(like);
  auto refused = [&](std::vector<FaceIn> v, std::vector<double> extra_walk = {}) {
    Model m;
    m.snap = like.snap, m.ox = like.ox, m.oy = like.oy;
    Stitch st(m);
    try {
      for (const FaceIn& f : v) {
        std::vector<double> w = walk_of(f);
        if (&f == &v.back() && !extra_walk.empty()) w = extra_walk;
        st.add_face(f.id, f.source_id, f.parcel, f.postcodes, f.infrastructure, w.data(), w.size());
      }
      st.run(true);
    } catch (const InputError&) {
      return true;
    }
    return false;
  };
  EXPECT_FALSE(refused(faces));
  std::vector<FaceIn> v = faces;
  std::swap(v[0], v[1]);
  EXPECT_TRUE(refused(v));  // ids out of order
  v = faces;
  v.push_back(faces[2]);
  v.back().id = static_cast<int32_t>(v.size());
  EXPECT_TRUE(refused(v));  // a face twice: its halfedges overlap
  EXPECT_TRUE(refused(faces, {1, 0, 0, 0}));                             // a cycle of one vertex
  EXPECT_TRUE(refused(faces, {3, 0, 0, 0, 1, 0, 0}));                    // shorter than it says
  EXPECT_TRUE(refused(faces, {3, 0, 0, 0, 1, 0, 0, 1, std::nan(""), 0}));  // not finite
  EXPECT_TRUE(refused(faces, {3, 0, 0, 0, 1, 0, 0, 1, 1, 7}));           // no such edge kind
  EXPECT_TRUE(refused(faces, {3, 0, 0, 0, 1, 0, 0, 1, 1, 0.5}));         // nor that
  EXPECT_TRUE(refused(faces, {1e300, 0, 0, 0}));                         // a count past any size
  EXPECT_TRUE(refused(faces, {2.5, 0, 0, 0, 1, 0, 0, 1, 1, 0}));         // not a whole number
  // an edge whose two faces give it different kinds
  v = faces;
  bool changed = false;
  for (FaceIn& f : v)
    for (auto& c : f.cycles)
      for (size_t j = 0; j < c.size() && !changed; ++j) {
        const XY a = c[j].p, b = c[(j + 1) % c.size()].p;
        for (const FaceIn& g : faces)
          for (const auto& d : g.cycles)
            for (size_t i = 0; i < d.size(); ++i)
              if (d[i].p.x == b.x && d[i].p.y == b.y && d[(i + 1) % d.size()].p.x == a.x &&
                  d[(i + 1) % d.size()].p.y == a.y)
                changed = true;
        if (changed) c[j].kind = c[j].kind == 3 ? 0 : 3;
      }
  ASSERT_TRUE(changed);
  EXPECT_TRUE(refused(v));
  v = faces;
  v[0].source_id = 0;
  EXPECT_TRUE(refused(v));  // no M1 face
}
