// ppc core, step M2 of the paper (sections 2.2 and 4): skeletonize every
// infrastructure face with a constrained Delaunay triangulation and the
// DeLucia-Black rules, add branches to topological nodes (S2.4), and split
// the face along skeleton and branches (S2.5).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model.h"

namespace ppc {

enum class Junctions { DeLuciaBlack, Jones };
enum class Branches { None, ShortestEdge, ClosestPoint };

struct SkeletonOptions {
  // (i) Steiner points every `steiner_spacing` metres along the boundary of
  // infrastructure faces before triangulating (0: none).
  double steiner_spacing = 0;
  // (ii) false-2-triangle filter: a 2-triangle whose area is below this
  // many square metres is a bulge, not a road end (0: off).
  double false2_max_area = 0;
  // (iii) junction rules for 0-triangles.
  Junctions junctions = Junctions::Jones;
  // S2.4 variant and whether to branch only at postcode boundaries.
  Branches branches = Branches::ClosestPoint;
  bool branches_at_postcode_boundaries_only = false;
  bool keep_triangles = false;  // return the triangles (for pictures)
  // S2.5 in place (Model::split_faces_in_place) when the segments allow it;
  // false: always the sweep (the tests compare the two).
  bool split_in_place = true;
};

// A computed piece of skeleton, in local grid units.
struct SkeletonSegment {
  int32_t face = -1;  // M1 face index
  int8_t kind = 0;    // 1 skeleton, 2 branch
  int8_t triangle_type = -1;  // 0, 1, 2 (constrained edges of the triangle), -1 for branches
  double x0, y0, x1, y1;
};

struct SkeletonTriangle {
  int32_t face = -1;
  int8_t type = 0;  // constrained edges: 0..3; 4 = ignored false 2-triangle
  double x[3], y[3];
};

struct SkeletonResult {
  std::vector<SkeletonSegment> segments;
  std::vector<SkeletonTriangle> triangles;
};

// Runs M2 on every infrastructure face of the model (after M1), splits the
// faces in the arrangement and records the parts in Model::faces.
SkeletonResult skeletonize(Model& m, const SkeletonOptions& opt);

}  // namespace ppc
