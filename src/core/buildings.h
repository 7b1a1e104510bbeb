// ppc core: boundaries that do not cut buildings (the paper's section 5.2,
// recommendation 5). Building footprints, shrunk by a tolerance (the SQL
// layer does the shrinking with ST_Buffer), hold the faces they reach
// into together: after M2, every face whose interior meets a shrunk
// footprint's interior is glued to the other faces of that footprint
// (transitively: footprints that share a face make one group). M3 then
// gives a group one postcode set (assign.h, Model::unit):
//  - a group whose faces with a postcode all have the same set: its other
//    faces take that set in M3's first round;
//  - a group without any postcode: it grows as one face, by the summed
//    shared boundary of all its faces;
//  - a group with faces of different postcode sets: the cut is in the
//    input (a footprint over two addressed parcels of different
//    postcodes): reported as building_cut_unavoidable, its faces grow
//    on their own.
// connect_parts never moves a glued face. The test of a face against a
// footprint is exact on the footprint as snapped to the grid (filtered
// predicates on the arrangement's coordinates); see overlaps() below.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "model.h"

namespace ppc {

struct BuildingStats {
  size_t footprints = 0;  // footprints read (with area on the grid)
  size_t reaching = 0;    // footprints that reach into two faces or more
  size_t pairs = 0;       // face-footprint pairs whose boxes meet (tested)
  size_t groups = 0;      // groups of two faces or more
  size_t glued = 0;       // faces in those groups
  size_t fixed = 0;       // groups given the postcode set of their addressed faces
  size_t grown = 0;       // groups without a postcode, grown as one face
  size_t conflicts = 0;   // groups with faces of different postcode sets (reported)
};

// Adds a footprint (EWKB POLYGON or MULTIPOLYGON in the SRID of the edges,
// already shrunk by the tolerance; empty: ignored). Before M1.
void add_footprint(Model& m, const std::string& id, const uint8_t* wkb, size_t len, const std::string& rowref);

// After M2 (and the other splits), before M3: the groups (Model::unit,
// Model::unit_code), a building_cut_unavoidable anomaly per conflicting
// group, the statistics and a progress line.
BuildingStats glue_buildings(Model& m);

// Whether the interiors of two polygons meet: `a` and `b` are boundary
// cycles (each closed: first point repeated last; any orientation; holes
// and islands are further cycles, a point is inside by the parity of the
// cycles around it). Exact where the boundaries cross or a vertex of one
// lies strictly inside the other; where they only touch (share boundary
// points), points at a quarter, half and three quarters of each edge are
// tried too. Exposed for the unit tests.
bool overlaps(const std::vector<std::vector<Point>>& a, const std::vector<std::vector<Point>>& b);

}  // namespace ppc
