// ppc core, a step before M1 for cadastres that come as parcel polygons
// (Cambridge MA) instead of LKI boundary lines: the boundary edges of the
// polygons, every shared boundary once, noded, merged into node-to-node
// lines; and the faces of that noding that no polygon covers (gaps) or
// several do (overlaps). ppc_edges_from_polygons() in SQL.
//
// Vertices are snapped to the grid of Model::snap and noded exactly (CGAL's
// sweep: T-junctions, overlaps, crossings at grid points); boundaries that
// cross between grid points are snap-rounded (only the segments that must
// move; see polygon_edges.cpp) and noded again; input still not on the grid
// after that is refused (InputError; the SQL falls back to GEOS's snap
// rounding). How many polygons cover a face is counted without
// any point-in-polygon test: every ring segment is directed with its
// polygon on the left, overlapping pieces add up their weights (+1 left,
// -1 right of the piece's left-to-right direction), and crossing a piece
// from its right to its left changes the count by its weight, from 0 in the
// unbounded face.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry.h"
#include "model.h"

namespace ppc {

struct PolygonEdgesResult {
  std::vector<LineString> edges;  // global coordinates, in a canonical order
  size_t polygons = 0, rings = 0, segments = 0, duplicates = 0, zero_length = 0;
  size_t crossings = 0;      // pixels with crossings between grid points, snap-rounded
  size_t segments_rounded = 0;  // ring segments that snap rounding replaced by paths
  size_t pixels_rounded = 0;    // hot pixels those paths run through
  size_t faces = 0;          // bounded faces of the noding
  size_t gaps = 0, overlaps = 0;
  double gap_area = 0, overlap_area = 0;  // square units of the SRID
  size_t inconsistent = 0;  // faces whose count differed by the way it was reached (0 for valid polygons)
};

// Snap rounding of segments (grid units) so that no two cross between
// their end points: the arrangement's kernel (model.h) must not construct
// such a crossing. A crossing off the grid becomes a hot pixel that the
// segments through it bend at (and, by the closure, every segment through
// a pixel where another bends); a segment that a crossing on the grid lies
// inside is split there. Rigid segments (the extent's) never move: a
// segment crossing one bends at a point exactly on it, a double pair with
// up to 40 fraction bits (24 in a municipality at 1 mm), within 2^-(bits+1)
// of the rigid segment's length of the crossing (`fine`). Coordinates are relative to (ox, oy), and so are the
// pieces; a piece runs in its segment's direction; `of` names its segment.
struct SnappedSegments {
  std::vector<std::array<int64_t, 4>> pieces;  // between grid points
  std::vector<int32_t> of;
  std::vector<std::array<double, 4>> fine;     // with an end on a rigid segment
  std::vector<int32_t> fine_of;
  size_t crossings_off_grid = 0;  // distinct pixels
  size_t rigid_crossings = 0;     // crossings with rigid segments
  size_t moved = 0, split = 0, pixels = 0;
};
SnappedSegments snap_round_segments(const Model& m, const std::vector<std::array<int64_t, 4>>& segs,
                                    const std::vector<char>& rigid, int64_t ox, int64_t oy);

class PolygonEdges {
 public:
  explicit PolygonEdges(Model& m) : m_(m) {}
  // One row: (E)WKB POLYGON or MULTIPOLYGON (valid, 2D; Z/M dropped).
  void add(const uint8_t* wkb, size_t len, const std::string& rowref);
  PolygonEdgesResult run();

 private:
  struct Seg {
    int64_t x0, y0, x1, y1;  // (x0, y0) < (x1, y1), global grid units
    int32_t w;               // +1: the polygon lies left of (x0, y0) -> (x1, y1), -1: right
  };
  Model& m_;
  std::vector<Seg> segs_;
  size_t polygons_ = 0, rings_ = 0, zero_length_ = 0;
};

}  // namespace ppc
