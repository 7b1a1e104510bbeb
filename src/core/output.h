// ppc core: the rows that leave the core (faces, anomalies), with
// deterministic public face ids.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "model.h"

namespace ppc {

// A row's EWKB: bytes in its row set's store (WkbStore), valid as long as
// the row set.
struct WkbRef {
  const uint8_t* p = nullptr;
  size_t n = 0;
  const uint8_t* data() const { return p; }
  size_t size() const { return n; }
  bool empty() const { return n == 0; }
  std::vector<uint8_t> bytes() const { return std::vector<uint8_t>(p, p + n); }
  friend bool operator==(const WkbRef& a, const WkbRef& b) {
    return a.n == b.n && (a.n == 0 || std::memcmp(a.p, b.p, a.n) == 0);
  }
  friend bool operator<(const WkbRef& a, const WkbRef& b) {
    return std::lexicographical_compare(a.p, a.p + a.n, b.p, b.p + b.n);
  }
};

// The EWKB of a set of rows, in chunks of 4 MiB that never move (a larger
// geometry gets a chunk of its own): millions of rows without an allocation
// each, and freed in a few hundred frees.
class WkbStore {
 public:
  WkbRef add(const std::vector<uint8_t>& wkb);

 private:
  static constexpr size_t kChunk = size_t(4) << 20;
  std::vector<std::unique_ptr<uint8_t[]>> chunks_;
  size_t used_ = 0, cap_ = 0;
};

// Rows and the store their geometries live in; moved, never copied (the
// rows point into the store).
template <class Row>
struct RowSet {
  std::vector<Row> rows;
  WkbStore store;
  RowSet() = default;
  RowSet(RowSet&&) = default;
  RowSet& operator=(RowSet&&) = default;
  RowSet(const RowSet&) = delete;
  RowSet& operator=(const RowSet&) = delete;
  size_t size() const { return rows.size(); }
  bool empty() const { return rows.empty(); }
  Row& operator[](size_t i) { return rows[i]; }
  const Row& operator[](size_t i) const { return rows[i]; }
  typename std::vector<Row>::iterator begin() { return rows.begin(); }
  typename std::vector<Row>::iterator end() { return rows.end(); }
  typename std::vector<Row>::const_iterator begin() const { return rows.begin(); }
  typename std::vector<Row>::const_iterator end() const { return rows.end(); }
};

struct FaceRow {
  int32_t id = 0;
  std::string parcel_id;  // empty: none
  std::string culture;
  int32_t code = -1;  // the postcode set (Model::codes), -1 none
  bool infrastructure = false;
  FaceOrigin origin = FaceOrigin::NoParcel;
  int32_t iteration = -1;
  int32_t parent = 0;  // public id of the face it was split from, 0 none
  int32_t source_id = 0;  // public M1 id of the face this is (a part of)
  double area = 0;
  double q = 0;
  WkbRef wkb;  // EWKB POLYGON or MULTIPOLYGON
};

struct EdgeRow {
  int32_t left = 0, right = 0;
  EdgeKind kind = EdgeKind::Boundary;  // Branch is stored as Skeleton
  WkbRef wkb;  // EWKB LINESTRING
};

// One row per chain of arrangement edges between vertices of degree other
// than 2 (or where the edge kind changes), ordered by (left, right, geometry).
using EdgeRows = RowSet<EdgeRow>;
EdgeRows edge_rows(const Model& m);
// The same rows of a partitioned build's stitched halfedges (stitch.h).
struct HalfedgeTable;
EdgeRows edge_rows(const Model& m, const HalfedgeTable& t);

// Numbers the bounded faces 1..n in an order that depends only on the
// geometry and the parcel ids: by parcel id (faces without a parcel last),
// then by lowest-leftmost vertex, then by area. Sets FaceInfo::id.
void assign_face_ids(Model& m);

// What assign_face_ids orders the faces by: without parcel last, then the
// parcel's rank in id order, the lowest boundary halfedge (its source,
// then its target: two faces never share both; local grid units) and the
// area (square metres). The partitioned build sorts the faces of all its
// partitions by the same keys (docs/partitioned.md).
struct FaceKey {
  bool no_parcel = true;
  int32_t parcel = 0;  // rank in parcel id order (parcel_ranks)
  double minx = 0, miny = 0, area = 0;
  double nx = 0, ny = 0;
  int32_t info = -1;  // the face's index (Model::faces)
  friend bool operator<(const FaceKey& a, const FaceKey& b) {
    return std::tie(a.no_parcel, a.parcel, a.minx, a.miny, a.area, a.nx, a.ny, a.info) <
           std::tie(b.no_parcel, b.parcel, b.minx, b.miny, b.area, b.nx, b.ny, b.info);
  }
};
std::vector<int32_t> parcel_ranks(const Model& m);
FaceKey face_key(const Model& m, Arrangement::Face_const_handle f, const std::vector<int32_t>& rank);

// Freezes the current ids as the M1 ids (FaceInfo::source_id); call after M1.
void freeze_source_ids(Model& m);

// One row per bounded face, in id order (call assign_face_ids first).
using FaceRows = RowSet<FaceRow>;
FaceRows face_rows(const Model& m);

}  // namespace ppc
