// ppc core, step M3 of the paper (section 2.3): iterative region growing.
// In each round every face without a postcode that touches faces with one
// takes the postcode (set) with the largest summed shared boundary length.
#pragma once

#include "model.h"

namespace ppc {

struct AssignStats {
  int rounds = 0;
  size_t assigned = 0;
  size_t unassigned = 0;  // faces that can never get a postcode (no addressed neighbour, transitively)
  size_t ties = 0;        // decisions where two codes had the same length
  size_t nearest = 0;     // unreachable groups seeded from the nearest face with a postcode
};

// Rounds are synchronous: a face sees only the codes its neighbours had at
// the start of the round, so the result does not depend on face order.
// Ties (equal summed length, compared exactly on the doubles) go to the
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
AssignStats assign(Model& m, bool skip_infrastructure = false, bool nearest = true);

}  // namespace ppc
