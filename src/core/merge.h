// ppc core, step M4 of the paper (section 2.4): unite faces into postcode
// regions by removing every edge with the same postcode (set) on both
// sides; the quality indicator Q = 1/n sum 1/sqrt(i+1) per region and map.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model.h"

namespace ppc {

// Q of one face: 1/sqrt(i+1), i its M3 iteration (0 when addressed).
// Faces that got no postcode count as 0.
double face_quality(const FaceInfo& f);

struct Region {
  int32_t code = -1;  // postcode set, -1: faces that could not be assigned
  MultiPolygon geom;
  int32_t faces = 0, addressed = 0, assigned = 0, parts = 0;
  double q = 0;
  double area = 0;
};

struct MergeResult {
  std::vector<Region> regions;  // sorted by postcode set (unassigned last)
  double map_q = 0;
  size_t edges_removed = 0;
};

// Call after M3. The face map (Model::arr) is left as it is.
MergeResult merge(Model& m);

// The same on the stitched faces of a partitioned build (stitch.h).
struct HalfedgeTable;
MergeResult merge(Model& m, HalfedgeTable& t);

}  // namespace ppc
