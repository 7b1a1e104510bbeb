// ppc core, step M3 of the paper (section 2.3): iterative region growing.
// In each round every face without a postcode that touches faces with one
// takes the postcode (set) with the largest summed shared boundary length.
#pragma once

#include <functional>

#include "model.h"

namespace ppc {

// What M3 needs of the face map besides Model::faces: its edges and the
// boundary of each face. The serial build reads them from the arrangement;
// a partitioned build's stitch (stitch.h) from the faces the partitions
// wrote. Face -1: the outside.
class AssignTopology {
 public:
  virtual ~AssignTopology() = default;
  // Every edge once: the faces on its two sides and its end points (global).
  virtual void edges(const std::function<void(int32_t, int32_t, const XY&, const XY&)>& fn) const = 0;
  // The halfedges around face f, every boundary cycle: each one's source
  // (global) and the face across it.
  virtual void boundary(int32_t f, const std::function<void(const XY&, int32_t)>& fn) const = 0;
  // Whether face a comes before face b in the public face ids (ties).
  virtual bool before(int32_t a, int32_t b) const = 0;
};

struct AssignStats {
  int rounds = 0;
  size_t assigned = 0;
  size_t unassigned = 0;  // faces that can never get a postcode (no addressed neighbour, transitively)
  size_t ties = 0;        // decisions where two codes had the same length
  size_t nearest = 0;     // unreachable groups seeded from the nearest face with a postcode
};

// Rounds are synchronous: a face sees only the codes its neighbours had at
// the start of the round, so the result does not depend on face order.
// Ties (equal summed length, in whole nanometres) go to the
// lexicographically smallest postcode set.
//
// skip_infrastructure: infrastructure faces neither take nor pass on a
// postcode (phase 1 of the paper's two-phase merge, recommendation 1).
// Rounds are numbered on from the largest iteration already recorded.
//
// nearest: when growing stops with faces left (groups of faces whose
// neighbours have no postcode either, e.g. an island of unaddressed
// parcels), each such group gets the postcode of the nearest face with one
// at its face nearest to it, in one more round (FaceInfo::nearest, reported
// as face_unreachable), and growing goes on. Off: those faces keep none.
// The nearest is decided on the distance, then the postcode set's rank,
// then the group's boundary point (x, y), then the face id: never on the
// order the faces or edges happen to be visited in.
AssignStats assign(Model& m, bool skip_infrastructure = false, bool nearest = true);
// The same on another topology (the stitch of a partitioned build).
AssignStats assign(Model& m, const AssignTopology& topo, bool skip_infrastructure, bool nearest);

}  // namespace ppc
