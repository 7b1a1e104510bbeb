// ppc core: batch reverse geocoding (paper section 2.4's use of the map):
// which region of a stored map contains each of many points, without a
// database index lookup per point.
//
// The regions' rings (as stored, in doubles) go into a uniform grid. A cell
// that no ring touches lies wholly in one region (or outside), found once
// when the grid is built; a point there is answered at once. Elsewhere the
// answer comes from a horizontal walk to the right, through the cells until
// the first such uniform cell: for each region, the parity of the walk's
// crossings with the region's rings says whether the point lies on the same
// side of it as the walk's end. Crossings are decided with exact
// orientation predicates and the half-open rule, so vertices and
// horizontal edges are counted right.
//
// A point on a boundary belongs to the region with the lowest id among the
// regions it touches, as in ppc_locate_many's SQL form; a point outside
// every region gets 0.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "geometry.h"

namespace ppc {

class RegionLocator {
 public:
  // id > 0. Every ring of every polygon counts (shells and holes alike);
  // an unclosed ring is closed.
  void add_region(int32_t id, const MultiPolygon& mp);
  // After the last add_region; poll is called now and then (it may throw
  // to stop the build).
  void build(const std::function<void()>& poll = {});
  // The region containing (x, y), 0 for none.
  int32_t locate(double x, double y) const;

  size_t edges() const { return edges_.size(); }
  size_t cells() const { return uniform_.size(); }
  size_t uniform_cells() const;
  size_t memory_bytes() const;

 private:
  struct Edge {
    double ax, ay, bx, by;
    int32_t region;
  };
  // the region at (x, y) given that it lies in cell (i, j)
  int32_t walk(double x, double y, int64_t i, int64_t j) const;
  int64_t cell_x(double x) const;
  int64_t cell_y(double y) const;

  std::vector<Edge> edges_;
  double x0_ = 0, y0_ = 0, x1_ = 0, y1_ = 0, size_ = 1;
  int64_t nx_ = 0, ny_ = 0;
  std::vector<uint32_t> start_, items_;  // cell -> its edges (CSR)
  std::vector<int32_t> uniform_;         // cell -> region when no edge touches it, else -1
  mutable std::vector<uint32_t> stamp_;  // per edge: the walk that last counted it
  mutable uint32_t walk_id_ = 0;
  mutable std::vector<std::pair<int32_t, bool>> parity_;
  mutable std::vector<int32_t> touching_;
  bool built_ = false;
};

}  // namespace ppc
