// ppc core: one partition of a partitioned build (docs/partitioned.md).
// After M1 and M2 on the edges that meet a partition's halo box (the frame,
// Model::frame), decides which faces the partition owns: the faces that are
// the serial build's faces, byte for byte, and whose parcel is the
// partition's. What it cannot decide yet (an own parcel's face reaches the
// frame) it names, with the box the halo must grow to.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_set>
#include <vector>

#include "model.h"
#include "output.h"

namespace ppc {

struct PartitionFace {
  int32_t face = -1;  // index into Model::faces (a face or an M2 part)
  FaceKey key;        // assign_face_ids' key (local grid units of the shared origin)
  FaceKey m1_key;     // the key of the M1 face it is (a part of)
};

// An own parcel whose face the partition cannot own yet: the box (global
// grid units) that the face and, for infrastructure, every face touching
// it reach in this partition's build. The halo must grow past it.
struct PartitionNeed {
  std::string parcel_id;
  int64_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

struct PartitionResult {
  std::vector<PartitionFace> faces;  // in face index order
  std::vector<PartitionNeed> needs;  // in parcel id order
  size_t complete_m1_faces = 0, owned_m1_faces = 0, shared_faces = 0;
};

// The M1 faces' keys (call after M1, before M2 splits faces): by M1 face
// index (FaceInfo::source).
std::vector<FaceKey> m1_face_keys(const Model& m);

// `own`: the parcel ids of the partition. A face is owned when its M1 face
// lies strictly inside the frame (complete), when its parcel (the lowest
// id located in it) is own, and, for an infrastructure face, when every
// face touching one of its parts at a vertex is complete too (M2 depends
// on their classification). A complete face without parcel is returned by
// every partition that has it (shared_faces); the stitch keeps one.
PartitionResult partition_select(const Model& m, const std::vector<FaceKey>& m1_keys,
                                 const std::unordered_set<std::string>& own);

// The anomalies that are the partition's to report, as (anomaly index, M1
// face index or -1): those naming a face whose M1 face it returns parts of,
// those of an own parcel without face, and those with a point only (a
// crossing, a dangling edge) where that point lies in or on a face it
// returns. Build-wide counts (no face, parcel or point) are nobody's.
// Call after partition_select, on the same model.
std::vector<std::pair<size_t, int32_t>> partition_anomalies(const Model& m, const PartitionResult& r,
                                                            const std::unordered_set<std::string>& own);

}  // namespace ppc
