// ppc core: infrastructure by shape, where culture codes are missing or
// doubtful (the paper's section 5.2, "investigate the quality of the
// administrative data"; issue 20). After M1, a face without postcode and
// not coded infrastructure counts as a road or waterway when it is
//   - at least kMinArea m²,
//   - narrow: its width 2A/P at most kMaxWidth m (A area, P perimeter),
//   - long: its elongation P²/4A at least kMinElongation (a w × l strip
//     has about l/w),
//   - and part of a network: it touches another such face or a face that
//     is infrastructure already (coded, or land without parcel split like
//     it).
// The thresholds are ppc_culture_check's defaults. Such faces become
// infrastructure faces (M2 splits them). With mode 1 (shape) the culture
// codes are ignored for the build and only measured against: the share of
// the classified area that is coded infrastructure (precision) and of the
// coded area that is classified (recall).
#pragma once

#include <cstddef>

#include "model.h"

namespace ppc {

constexpr double kShapeMinArea = 500;      // m²
constexpr double kShapeMaxWidth = 25;      // m
constexpr double kShapeMinElongation = 8;  // P²/4A

struct ShapeStats {
  size_t candidates = 0;  // faces of the shape
  size_t classified = 0;  // of them, in a network: made infrastructure
  double classified_area = 0, coded_area = 0, both_area = 0;  // m²
};

ShapeStats infrastructure_by_shape(Model& m);

}  // namespace ppc
