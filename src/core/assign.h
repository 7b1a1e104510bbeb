// ppc core, step M3 of the paper (section 2.3): iterative region growing.
// In each round every face without a postcode that touches faces with one
// takes the postcode (set) with the largest summed shared boundary length.
#pragma once

#include <algorithm>
#include <functional>
#include <vector>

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
  // The faces sorted into that order (by default with before()).
  virtual void sort_by_id(std::vector<int32_t>& faces) const {
    std::sort(faces.begin(), faces.end(), [&](int32_t a, int32_t b) { return before(a, b); });
  }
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

struct ConnectStats {
  size_t parts_before = 0;   // region parts (connected faces of one postcode set) after M3
  size_t parts_after = 0;
  size_t parts_moved = 0;    // unaddressed parts given to a neighbouring postcode set
  size_t faces_moved = 0;    // unaddressed faces that joined parts of another set
  size_t corridors = 0;      // corridors of such faces (rule 3)
  int rounds = 0;
};

// Connected regions (paper section 5.2, recommendation 2), after M3: faces
// without an address may change their postcode set when that lowers the
// number of region parts. Three moves, repeated until none applies:
//  1. a part without an addressed face, of a set that has another part,
//     goes whole to the neighbouring set whose parts it touches most (it
//     joins them), then with the longest shared boundary, then by rank;
//  2. a face without address that touches two or more parts of another
//     set joins them, when its own part stays connected without it (or is
//     the face alone): the set whose parts it joins most, then the longest
//     shared boundary, then by rank;
//  3. (when 1 and 2 move nothing) for each set with several parts, in rank
//     order: the corridor of faces without address (of other sets) of
//     least area from the part of its first face to another of its parts
//     takes the set, if the number of parts with an address falls over all
//     sets it touches (a piece without address it cuts off another set
//     goes whole to a neighbour by rule 1). The corridor is sought first
//     among faces whose loss splits no part, then among all.
// The weight is the parts joined against nothing lost: a move is made only
// if the map's part count (with an address, for corridors) falls; area and
// boundary length decide among such moves.
// Addressed faces never move. Moves of one round touch disjoint parts, in
// the order of the public face ids, so the result does not depend on the
// order faces or edges are visited in. Every move lowers the parts with an
// address, or keeps them and lowers all parts, so it ends.
ConnectStats connect_parts(Model& m);
ConnectStats connect_parts(Model& m, const AssignTopology& topo);

}  // namespace ppc
