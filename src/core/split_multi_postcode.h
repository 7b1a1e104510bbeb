// ppc core: recommendation 3 of the paper (section 5.2), "avoid multiple
// postal codes per area": an option that splits every face carrying k > 1
// postcodes (a parcel with several addresses, such as an apartment block, or
// several parcels in one face; an infrastructure parcel with postcodes too)
// into k parts of equal area, one postcode each.
//
// The paper warns that such boundaries have no meaning on the ground; they
// are drawn so that they are at least predictable:
//   - the cuts are straight and perpendicular to the face's major axis (the
//     principal axis of its second moments of area), at the positions that
//     divide its area into k equal strips;
//   - the postcodes go to the strips so that the boundary a strip shares
//     with addressed neighbours of a postcode is as long as possible (each
//     strip next to the neighbours of its own postcode); ties, and strips
//     without such neighbours, by postcode order;
//   - a strip that a non-convex face leaves in several pieces gives each of
//     them its postcode (a piece belongs to the strip of its centroid).
// Every part stays an addressed face of its parcel (iteration 0), so M3 then
// grows single postcodes only.
#pragma once

#include <cstddef>

#include "model.h"

namespace ppc {

struct SplitResult {
  size_t faces = 0;  // faces with several postcodes that were split
  size_t parts = 0;  // the parts they were split into
  size_t cuts = 0;   // cut segments inserted
  size_t failed = 0; // faces left whole (no cut could be placed), reported
};

// Call after M1 (and before M2 and M3).
SplitResult split_multi_postcode_faces(Model& m);

}  // namespace ppc
