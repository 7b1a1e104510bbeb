// ppc core, step M1 of the paper (section 2.1): load the cadastral boundaries
// into a CGAL arrangement (L1) and attach parcel attributes to its faces by
// locating each parcel's interior point (L2).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "model.h"
#include "wkb.h"

namespace ppc {

// Input collected before the build, in global grid units.
struct LoadInput {
  std::vector<std::array<int64_t, 4>> segments;  // x0 y0 x1 y1
  size_t edge_rows = 0;
  size_t zero_length = 0;  // segments whose ends snap to one grid point
  size_t three_d = 0;      // rows whose Z/M ordinates were dropped
};

class Loader {
 public:
  explicit Loader(Model& m) : m_(m) {}

  // One row of the edges table. Accepts LINESTRING and MULTILINESTRING
  // (curves must be linearized before); throws InputError otherwise.
  void add_edge(const uint8_t* wkb, size_t len, const std::string& rowref);

  // One row of the parcels table: location must be a POINT.
  void add_parcel(Parcel p, const uint8_t* location_wkb, size_t len);

  // L1 + L2: builds the arrangement and attaches parcels to faces.
  void build();

  const LoadInput& input() const { return in_; }

 private:
  int64_t grid(double v) const;
  void check_srid(int32_t srid, const std::string& what, const std::string& rowref);
  // The row's SRID is the one already seen (the common case: no message is made).
  bool srid_known(int32_t srid) const { return srid != 0 && m_.srid_set && srid == m_.srid; }

  Model& m_;
  LoadInput in_;
};

}  // namespace ppc
