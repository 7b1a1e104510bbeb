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

// Defaults of SkeletonOptions::join_cuts / pair_across_slivers (kept here
// until ppc_skeleton_options has the fields).
constexpr bool kSkeletonJoinCutsDefault = true;
constexpr bool kSkeletonPairAcrossSliversDefault = true;
// A cut chain with ends A and B is opened only when its point P lies at
// least kCutOpenRatio * |AB| / 2 from every other (non-cut) boundary edge of
// the infrastructure faces: true for a cut across a road up to about 53
// degrees off the perpendicular, false for a cut along a road (two strips
// side by side), where the sides are much closer to P than |AB| / 2.
constexpr double kCutOpenRatio = 0.6;
// The same for an edge between infrastructure of different kinds that one
// face ends at and the other runs along (the water under a bridge):
// stricter, so that a quay along a short road parcel stays closed.
constexpr double kEndOpenRatio = 0.9;
// Rounded crossings: at most this many 1-triangles between the two
// 0-triangles, and their skeleton path at most kSliverChainRatio times the
// shorter of the two edges where the chain meets the 0-triangles.
constexpr int kSliverChainMax = 4;
constexpr double kSliverChainRatio = 0.5;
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
  // Skeleton continuity across parcel cuts (issue 16 item 6). A cut is a
  // boundary edge with infrastructure faces of the same culture code on
  // both sides (one road parcel ends, the next begins). When the cut runs
  // across the road (see kCutOpenRatio), both faces treat it as an open
  // triangle edge: their skeletons end at the same point, the cut's
  // midpoint, which becomes an arrangement vertex on the cut (the edge is
  // split there before S2.5). Of a chain of cut edges (through vertices of
  // degree 2) only the edge holding the chain's middle is opened. A bridge
  // side (infrastructure of another kind, see kEndOpenRatio) is opened for
  // the face it ends (the canal's skeleton runs to the middle of the
  // bridge side, not into its corners). The default will move to
  // ppc_skeleton_options (ppc_core.h) as `join_cuts`.
  bool join_cuts = kSkeletonJoinCutsDefault;
  // Jones junctions only: two 0-triangles separated by a short chain of
  // sliver 1-triangles (a rounded crossing corner) are joined like two
  // adjacent ones (each joins its two other edges at the midpoint of the
  // edge it shares with the chain) instead of getting a Jones junction each.
  bool pair_across_slivers = kSkeletonPairAcrossSliversDefault;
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
