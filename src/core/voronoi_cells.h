// ppc core: the Voronoi baseline (ppc_voronoi_map) built by the same
// arrangement as a ppc map, not by SQL overlays.
//
// The SQL passes the cell boundaries of ST_VoronoiPolygons as edges, the
// clip polygon as the extent, and the address parcels as parcels. After M1
// every cell inside the clip is a face holding its site. What M1 leaves
// without a site are the pieces of cells cut apart by the clip boundary
// and the pieces inside the clip of cells whose site lies outside it. By
// the definition of a Voronoi cell, every point of such a piece is nearest
// to the piece's site: each takes the postcodes of the site nearest to a
// point strictly inside it (exact Delaunay nearest-vertex search on the
// snapped sites). Every face is then addressed, of iteration 0, and M3 has
// nothing to grow; M4 merges the cells per postcode set as for a ppc map.
//
// The anomalies are those of the address points: the linework is made by
// GEOS, so M1's findings about it (crossings, clipped faces, faces without
// parcel) are dropped. Several parcels on one point are listed as
// several_parcels_at_point (every one of them), sites outside the clip as
// parcel_outside_clip.
#pragma once

#include <cstddef>

#include "model.h"

namespace ppc {

struct VoronoiCellsResult {
  size_t sites = 0;             // distinct snapped address points
  size_t labelled = 0;          // faces without a site that took the nearest site's postcodes
  size_t sites_outside = 0;     // sites outside every face (the clip)
  size_t sites_without_face = 0;  // sites whose cell misses the clip
  size_t sharing = 0;           // parcels on a point with another parcel
};

// After M1 load (with the clip as extent), before M3.
VoronoiCellsResult label_voronoi_cells(Model& m);

// A point strictly inside bounded face f, in the arrangement's (local grid)
// coordinates: the middle of the widest run inside the face along a
// horizontal line between two vertex heights near the middle of the face
// (as GEOS's InteriorPointArea). Exposed for the unit tests.
XY face_interior_point(const Model& m, Arrangement::Face_const_handle f);

}  // namespace ppc
