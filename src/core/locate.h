// ppc core: batch reverse geocoding (paper section 2.4's use of the map):
// which region of a stored map contains each of many points, without a
// database index lookup per point.
//
// The regions' rings (as stored, in doubles) go into a uniform grid. A cell
// that no ring touches lies wholly in the same set of regions, found once
// when the grid is built; a point there is answered at once. Elsewhere the
// answer comes from a horizontal walk to the right, through the cells until
// the first such cell that lies in at most one region (a "stop"): for each
// region, the parity of the walk's crossings with its rings says whether
// the point lies on the same side of it as the walk's end. Crossings are
// decided with exact orientation predicates and the half-open rule, so
// vertices and horizontal edges are counted right.
//
// A point on a boundary belongs to the region with the lowest id among the
// regions it touches, as in ppc_locate_many's SQL form; a point outside
// every region gets 0. Regions may overlap (rows are written by hand): a
// point inside several gets the lowest id.
//
// The rows are untrusted, so the index is bounded: build() counts the
// entries of a grid before allocating it and coarsens the grid until it
// fits a byte budget.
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
  // The budget build() uses when given 0.
  static constexpr uint64_t kDefaultBudget = uint64_t(256) << 20;

  // id > 0 (std::invalid_argument otherwise). Every ring of every polygon
  // counts (shells and holes alike, even-odd within one call); an unclosed
  // ring is closed. A NaN or infinite coordinate is an InputError (nothing
  // of that call is kept). Each call is a region of its own: two calls with
  // the same id are not merged, a point inside either gets that id (as two
  // rows with the same region_id in SQL).
  void add_region(int32_t id, const MultiPolygon& mp);
  // After the last add_region; poll is called now and then (it may throw
  // to stop the build). budget_bytes bounds the index (grid cells, their
  // edge lists, the per-edge and per-region scratch; not the edges, which
  // add_region holds already): the grid is coarsened until it fits, down to
  // one cell; if even that does not fit, MemoryLimit. 0: kDefaultBudget.
  void build(const std::function<void()>& poll = {}, uint64_t budget_bytes = 0);
  // The region containing (x, y), 0 for none.
  int32_t locate(double x, double y) const;

  size_t edges() const { return edges_.size(); }
  size_t cells() const { return uniform_.size(); }
  int64_t columns() const { return nx_; }
  int64_t rows() const { return ny_; }
  size_t uniform_cells() const;
  size_t memory_bytes() const;

 private:
  // The steps of build(), in order.
  void measure_extent();
  uint64_t fixed_bytes(uint64_t budget) const;
  void choose_grid(uint64_t room);
  void fill_items();
  void classify_empty_cells();
  static uint64_t grid_bytes(uint64_t cells, uint64_t items);
  void tick(uint64_t work);  // polls after every kPollWork units of work
  const std::function<void()>* poll_ = nullptr;
  uint64_t poll_work_ = 0;

  struct Edge {
    double ax, ay, bx, by;
    uint32_t layer;  // the add_region call (index into region_)
  };
  // The grid's geometry, before anything is allocated for it.
  struct Grid {
    double x0, y0, size;
    int64_t nx, ny;
  };
  // the region at (x, y) given that it lies in cell (i, j)
  int32_t walk(double x, double y, int64_t i, int64_t j) const;
  int64_t cell_x(double x) const;
  int64_t cell_y(double y) const;
  double grid_x(double v) const;
  double grid_y(double v) const;
  // Calls f(j, i0, i1) for each row j of cells the edge meets, with the
  // columns i0..i1 of that row: an interval holding every cell of the row
  // the closed segment meets. Returns the number of rows.
  template <class F>
  int64_t edge_rows(const Edge& e, F&& f) const;
  int32_t region_of(int32_t cell_value) const;

  std::vector<Edge> edges_;
  std::vector<int32_t> region_;  // layer -> region id
  double x0_ = 0, y0_ = 0, x1_ = 0, y1_ = 0, size_ = 1;
  double x0h_ = 0, y0h_ = 0, sizeh_ = 0.5;  // halves (cell_x)
  double margin_ = 0;    // widening of the edges' row intervals (rounding of the cell arithmetic)
  double magnitude_ = 0; // the largest |coordinate|
  int64_t nx_ = 0, ny_ = 0;
  std::vector<uint32_t> start_, items_;  // cell -> its edges (CSR; the total is checked to fit)
  // cell -> what lies there:
  //   -1: edges touch it;
  //    0: no edges, outside every region (a stop);
  //    v >= 1: no edges, inside region layer v - 1 only (a stop);
  //    v <= -2: no edges, inside several regions, the lowest id that of
  //             layer -v - 2 (not a stop: the walk goes on).
  std::vector<int32_t> uniform_;
  mutable std::vector<uint32_t> stamp_;        // per edge: the walk that last counted it
  mutable std::vector<uint32_t> layer_stamp_;  // per layer: the walk that last crossed it
  mutable std::vector<uint8_t> layer_odd_;     // per layer: odd number of crossings in that walk
  mutable uint32_t walk_id_ = 0;
  mutable std::vector<uint32_t> crossed_;   // layers crossed by the current walk
  mutable std::vector<int32_t> touching_;   // regions whose rings the point lies on
  bool built_ = false;
};

}  // namespace ppc
