// One partition of a partitioned build (partition.h, docs/partitioned.md):
// which faces it owns, what it needs, and that what it owns is the serial
// build's faces byte for byte.
#include <gtest/gtest.h>

#include <map>
#include <set>
#include <string>
#include <tuple>
#include <unordered_set>

#include "partition.h"
#include "skeletonize.h"
#include "towns.h"

using namespace ppc;
using namespace ppc::test;

namespace {

// The road grid with a field east of it: f [100, 200] x [0, 100].
void grid_and_field(Loader& l) {
  grid(l);
  add_edge(l, {{100, 0}, {200, 0}, {200, 100}, {100, 100}});
  add_parcel(l, "f", 120, 50, {"3000AA"});
}

using Key = std::tuple<std::string, double, double, double, double, double>;

Key key_of(const Model& m, const FaceKey& k) {
  return {k.no_parcel ? std::string() : m.parcels[static_cast<size_t>(k.parcel)].id, k.minx, k.miny, k.area, k.nx, k.ny};
}

// The serial build: every face's key and EWKB.
std::map<Key, std::vector<uint8_t>> serial_faces() {
  Model m;
  Loader l(m);
  grid_and_field(l);
  l.build();
  assign_face_ids(m);
  freeze_source_ids(m);
  skeletonize(m, SkeletonOptions{});
  assign_face_ids(m);
  const FaceRows rows = face_rows(m);
  const std::vector<int32_t> rank = parcel_ranks(m);
  std::map<Key, std::vector<uint8_t>> out;
  for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f)
    if (f->data().info >= 0)
      out[key_of(m, face_key(m, f, rank))] = rows[static_cast<size_t>(m.faces[f->data().info].id - 1)].wkb.bytes();
  return out;
}

struct Built {
  Model m;
  PartitionResult r;
};

// The road grid, a field without parcel east of it (a gap: 10,000 m2, split
// like infrastructure) and a parcel g [200, 300] x [0, 100] east of that.
void grid_gap_and_parcel(Loader& l) {
  grid(l);
  add_edge(l, {{100, 0}, {200, 0}, {200, 100}, {100, 100}});
  add_edge(l, {{200, 0}, {300, 0}, {300, 100}, {200, 100}});
  add_parcel(l, "g", 220, 50, {"3000AB"});
}

// A partition build in the frame [-10, x1] x [-10, 110] (metres), all of
// the parcels its own; the sides past the input (0..200 x 0..100, or
// 0..300 with the gap) open.
void build_partition(Built& b, double x1, void (*town)(Loader&) = grid_and_field, double east = 200) {
  Model& m = b.m;
  m.origin_fixed = true;  // the serial build's origin: the block below (0, 0)
  m.frame.on = true;
  m.frame.x0 = -10000, m.frame.y0 = -10000, m.frame.x1 = static_cast<int64_t>(x1 * 1000), m.frame.y1 = 110000;
  m.frame.open = 1 | 2 | 8 | (x1 > east ? 4 : 0);
  Loader l(m);
  town(l);
  Polygon box;
  box.shell = {{-10, -10}, {x1, -10}, {x1, 110}, {-10, 110}, {-10, -10}};
  const std::vector<uint8_t> w = WkbWriter(28992).polygon(box);
  l.add_extent(w.data(), w.size(), "frame");
  l.build();
  assign_face_ids(m);
  freeze_source_ids(m);
  const std::vector<FaceKey> keys = m1_face_keys(m);
  skeletonize(m, SkeletonOptions{});
  b.r = partition_select(m, keys, {"road", "a1", "a2", "b", "c", "d", "f", "g"});
}

}  // namespace

TEST(Partition, AnInfrastructureFaceWithANeighbourCutByTheFrameIsNotOwned) {
  Built b;
  build_partition(b, 150);  // the field reaches the frame; the road does not
  std::set<std::string> owned, needed;
  for (const PartitionFace& pf : b.r.faces) {
    const int32_t p = b.m.faces[static_cast<size_t>(pf.face)].parcel;
    owned.insert(p >= 0 ? b.m.parcels[static_cast<size_t>(p)].id : "-");
  }
  for (const PartitionNeed& n : b.r.needs) needed.insert(n.parcel_id);
  EXPECT_EQ(owned, (std::set<std::string>{"a1", "a2", "b", "c", "d"}));
  // the road is complete, but M2 reads the field's classification: it waits
  // until the halo holds the field too
  EXPECT_EQ(needed, (std::set<std::string>{"f", "road"}));
  for (const PartitionNeed& n : b.r.needs) {
    EXPECT_EQ(n.x1, 150000) << n.parcel_id;  // up to the frame, where the field is cut
    EXPECT_LE(n.x0, 100000) << n.parcel_id;
  }
}

TEST(Partition, WhatAPartitionOwnsIsTheSerialBuildsFacesByteForByte) {
  const auto serial = serial_faces();
  Built b;
  build_partition(b, 210);  // everything inside: every face owned
  EXPECT_TRUE(b.r.needs.empty());
  assign_face_ids(b.m);
  const FaceRows rows = face_rows(b.m);
  size_t compared = 0;
  for (const PartitionFace& pf : b.r.faces) {
    const Key k = key_of(b.m, pf.key);
    auto it = serial.find(k);
    ASSERT_NE(it, serial.end()) << std::get<0>(k) << " " << std::get<1>(k) << " " << std::get<2>(k);
    EXPECT_EQ(rows[static_cast<size_t>(b.m.faces[static_cast<size_t>(pf.face)].id - 1)].wkb.bytes(), it->second)
        << std::get<0>(k);
    ++compared;
  }
  EXPECT_EQ(compared, serial.size());
  EXPECT_GT(compared, 8u);  // the road's parts too
}

// A face without parcel that M2 splits (a gap) is built by the partitions
// whose faces reach it; it too needs every face touching it complete.
TEST(Partition, AGapNextToAnOwnFaceWaitsForItsNeighboursToo) {
  Built b;
  build_partition(b, 250, grid_gap_and_parcel, 300);  // the gap is complete, g beyond it is cut
  bool gap_owned = false;
  std::set<std::string> needed;
  for (const PartitionFace& pf : b.r.faces)
    if (b.m.faces[static_cast<size_t>(pf.face)].parcel < 0) gap_owned = true;
  for (const PartitionNeed& n : b.r.needs) needed.insert(n.parcel_id);
  EXPECT_FALSE(gap_owned);
  EXPECT_TRUE(needed.count("road")) << "the road reaches the gap, the gap reaches g";
  EXPECT_TRUE(needed.count("g"));
  Built all;
  build_partition(all, 310, grid_gap_and_parcel, 300);
  EXPECT_TRUE(all.r.needs.empty());
  gap_owned = false;
  for (const PartitionFace& pf : all.r.faces)
    if (all.m.faces[static_cast<size_t>(pf.face)].parcel < 0) gap_owned = true;
  EXPECT_TRUE(gap_owned);
}
