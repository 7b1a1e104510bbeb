// ppc core, step M1 of the paper (section 2.1): load the cadastral boundaries
// into a CGAL arrangement (L1) and attach parcel attributes to its faces by
// locating each parcel's interior point (L2).
#pragma once

#include <array>
#include <climits>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "model.h"
#include "wkb.h"

namespace ppc {

// A coordinate in grid units of `snap`, rounded (InputError from 4e15 units
// on: beyond that doubles lose the grid's integers).
int64_t snap_to_grid(double v, double snap);
// The origin of the local coordinates for a smallest coordinate v: the
// multiple of 1,000,000 grid units at or below it.
int64_t grid_origin(int64_t v);

// Twice the signed area of a closed ring of grid points (exact: 128-bit
// sums of products of 64-bit differences from its first point, which stay
// below 2^53 in magnitude); > 0 counter-clockwise.
__int128 ring_twice_area(const std::vector<std::pair<int64_t, int64_t>>& r);

// read_wkb() of one input row; a malformed row's message starts with
// what() (called only on an error: this runs for every row).
template <class What>
WkbGeometry read_wkb_row(const uint8_t* wkb, size_t len, What what) {
  try {
    return read_wkb(wkb, len);
  } catch (const InputError& e) {
    throw InputError(what() + ": " + e.what(), e.hint());
  }
}

// Input collected before the build, in global grid units.
struct LoadInput {
  std::vector<std::array<int64_t, 4>> segments;  // x0 y0 x1 y1
  size_t edge_rows = 0;
  size_t zero_length = 0;  // segments whose ends snap to one grid point
  size_t three_d = 0;      // rows whose Z/M ordinates were dropped
  // The territory's boundary (territory.cpp), each segment directed with
  // the territory on its left; empty: no extent was given.
  std::vector<std::array<int64_t, 4>> extent;
  size_t extent_rings = 0;
  // After snap rounding (load.cpp): the pieces with an end on an extent
  // segment that is no grid point, relative to (fine_ox, fine_oy).
  std::vector<std::array<double, 4>> fine;
  int64_t fine_ox = 0, fine_oy = 0;
  // The segments before snap rounding, and the pieces of each (CSR:
  // pieces of original i are rounded_pieces[rounded_first[i] ..
  // rounded_first[i + 1]), global; a piece on the extent is {0,0,0,0}).
  // Empty when nothing was rounded.
  std::vector<std::array<int64_t, 4>> originals;
  std::vector<size_t> rounded_first;
  std::vector<std::array<int64_t, 4>> rounded_pieces;
};

class Loader {
 public:
  explicit Loader(Model& m) : m_(m) {}

  // One row of the edges table. Accepts LINESTRING and MULTILINESTRING
  // (curves must be linearized before); throws InputError otherwise.
  void add_edge(const uint8_t* wkb, size_t len, const std::string& rowref);

  // One row of the parcels table: location must be a POINT.
  void add_parcel(Parcel p, const uint8_t* location_wkb, size_t len);

  // The territory the map must cover (POLYGON or MULTIPOLYGON, valid: one
  // ST_Union of the territory's polygons). Its rings are inserted with the
  // edges; faces outside it and the edges between them are removed, parcels
  // reaching out of it are clipped (territory.cpp).
  void add_extent(const uint8_t* wkb, size_t len, const std::string& rowref);

  // L1 + L2: builds the arrangement and attaches parcels to faces.
  void build();

  const LoadInput& input() const { return in_; }

 private:
  // What the steps of build() count, for the statistics and the NOTICE.
  struct LoadCounts {
    size_t segments = 0, duplicates = 0, crossings = 0, dangling = 0;
    size_t located = 0, outside = 0, on_boundary = 0, shared = 0, no_parcel = 0;
    size_t outside_faces = 0, outside_edges = 0, clipped = 0, gaps = 0, stray = 0;
  };
  struct PairHash {
    size_t operator()(const std::pair<int64_t, int64_t>& p) const {
      uint64_t h = static_cast<uint64_t>(p.first) * 0x9E3779B97F4A7C15ull;
      h ^= static_cast<uint64_t>(p.second) + 0x632BE59BD9B4E019ull + (h << 6) + (h >> 2);
      return static_cast<size_t>(h);
    }
  };
  // The input's end points (global grid units, |v| < 4e15): one flat
  // open-addressing table, not a node per point (std::unordered_set made
  // 6.7M allocations at 1M parcels).
  class EndPoints {
   public:
    using Key = std::pair<int64_t, int64_t>;
    void reserve(size_t n) { rehash(n); }
    void insert(const Key& k) {
      if (2 * (n_ + 1) > slots_.size()) rehash(n_ + 1 > 8 ? 2 * n_ : 16);
      Key* s = &slots_[find(k)];
      if (*s == k) return;
      *s = k;
      ++n_;
    }
    size_t count(const Key& k) const { return !slots_.empty() && slots_[find(k)] == k ? 1 : 0; }

   private:
    static constexpr int64_t kFree = INT64_MIN;  // no grid unit (they stay below 4e15)
    size_t find(const Key& k) const {
      const size_t mask = slots_.size() - 1;
      size_t i = PairHash()(k) & mask;
      while (slots_[i].first != kFree && slots_[i] != k) i = (i + 1) & mask;
      return i;
    }
    void rehash(size_t n) {
      size_t cap = 16;
      while (cap < 2 * n) cap <<= 1;
      if (cap <= slots_.size()) return;
      std::vector<Key> old(cap, Key{kFree, kFree});
      old.swap(slots_);
      for (const Key& k : old)
        if (k.first != kFree) slots_[find(k)] = k;
    }
    std::vector<Key> slots_;
    size_t n_ = 0;
  };
  // The steps of build(), in order.
  void prepare_segments(LoadCounts& c);
  EndPoints insert_segments();
  void snap_round_input();
  size_t report_crossings(const EndPoints& endpoints, const WkbWriter& w);
  size_t remove_dangling(const WkbWriter& w, std::vector<std::pair<Point, Point>>& removed, bool report);
  size_t remove_dangling_without_trace(const WkbWriter& w);
  std::vector<char> gone_segments(const std::vector<std::pair<Point, Point>>& removed) const;
  void merge_traces(const std::vector<std::pair<Point, Point>>& removed, const std::vector<char>& gone);
  // With an extent: faces inside it get info 1, the others 0; the edges
  // with no inside face on either side are removed (territory.cpp).
  void classify_extent(LoadCounts& c);
  std::vector<Arrangement::Halfedge_handle> follow_extent();
  std::vector<Arrangement::Halfedge_handle> flood_extent();
  void report_clipped(LoadCounts& c);
  void number_faces();
  void sort_parcels();
  void locate_parcels(LoadCounts& c, const WkbWriter& w);
  void attach_attributes(LoadCounts& c, const WkbWriter& w);
  void drop_stray_points(FaceInfo& face, int32_t fi, LoadCounts& c, const WkbWriter& w);
  void report(const LoadCounts& c, double t_l1, double t_all);

  int64_t grid(double v) const;
  void check_srid(int32_t srid, const std::string& what, const std::string& rowref);
  // The row's SRID is the one already seen (the common case: no message is made).
  bool srid_known(int32_t srid) const { return srid != 0 && m_.srid_set && srid == m_.srid; }

  Model& m_;
  LoadInput in_;
  std::vector<Arrangement::Face_handle> clipped_;  // inside faces that the extent cut off land from
};

}  // namespace ppc
