// ppc core: the rows that leave the core (faces, anomalies), with
// deterministic public face ids.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model.h"

namespace ppc {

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
  std::vector<uint8_t> wkb;  // EWKB POLYGON or MULTIPOLYGON
};

struct EdgeRow {
  int32_t left = 0, right = 0;
  EdgeKind kind = EdgeKind::Boundary;  // Branch is stored as Skeleton
  std::vector<uint8_t> wkb;  // EWKB LINESTRING
};

// One row per chain of arrangement edges between vertices of degree other
// than 2 (or where the edge kind changes), ordered by (left, right, geometry).
std::vector<EdgeRow> edge_rows(const Model& m);

// Numbers the bounded faces 1..n in an order that depends only on the
// geometry and the parcel ids: by parcel id (faces without a parcel last),
// then by lowest-leftmost vertex, then by area. Sets FaceInfo::id.
void assign_face_ids(Model& m);

// Freezes the current ids as the M1 ids (FaceInfo::source_id); call after M1.
void freeze_source_ids(Model& m);

// One row per bounded face, in id order (call assign_face_ids first).
std::vector<FaceRow> face_rows(const Model& m);

}  // namespace ppc
