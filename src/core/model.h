// ppc core: the state shared by the steps of the paper (M1 load, M2 skeletonize,
// M3 assign, M4 merge): the CGAL arrangement, the parcels, and per-face facts.
//
// Coordinates. Every input coordinate is snapped to a grid of `snap` metres
// (default 1 mm) and stored as an integer number of grid units relative to an
// origin that is a multiple of 10^6 units, as a double (exact). The
// arrangement's points are doubles (Epick) and its predicates exact (static
// filters, exact fallback). Nothing it holds is a constructed point that
// doubles cannot hold: M1 snap-rounds input that crosses between end points
// (load.cpp), keeping the extent where it is (a crossing on it becomes a
// double point exactly on it); skeleton points are doubles chosen inside
// triangles; split_multi's cut ends are double points exactly on their
// edges. The traits below refuse any other crossing a sweep would construct.
#pragma once

#include <CGAL/Arr_extended_dcel.h>
#include <CGAL/Arr_segment_traits_2.h>
#include <CGAL/Arr_non_caching_segment_traits_2.h>
#include <CGAL/Arrangement_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <chrono>
#include <tuple>
#include <cstdint>
#include <exception>
#include <iterator>
#include <type_traits>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "geometry.h"
#include "pool.h"

namespace ppc {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
// exact constructions, where a step constructs crossings on purpose (the
// noding of polygons before snap rounding, split_multi's exact cut hits)
using ExactKernel = CGAL::Exact_predicates_exact_constructions_kernel;
using Point = Kernel::Point_2;

// The arrangement's segment traits. The points are doubles and the
// predicates exact (Epick's filters); the only construction a sweep makes
// that doubles cannot hold exactly is a proper crossing of two segments
// (T-junctions and overlaps give input end points, copied). The traits
// flag such a crossing instead of trusting its rounded point: the sweeps
// of insert_polled (sweep.h) stop at the end of the event that found it,
// before the point is used, and throw ConstructedCrossing. M1 snap-rounds
// such input first (load.cpp), so later sweeps never meet one.
class Traits : public CGAL::Arr_non_caching_segment_traits_2<Kernel> {
  using Base = CGAL::Arr_non_caching_segment_traits_2<Kernel>;

 public:
  mutable bool crossed = false;  // a proper crossing was met (reset by its reader)

  class Intersect_2 {
   public:
    explicit Intersect_2(const Traits& t) : t_(t) {}
    template <class OutputIterator>
    OutputIterator operator()(const X_monotone_curve_2& a, const X_monotone_curve_2& b, OutputIterator oi) const {
      using Pt = std::pair<Point_2, Multiplicity>;
      using Res = boost::variant<Pt, X_monotone_curve_2>;
      std::vector<Res> out;
      t_.Base::intersect_2_object()(a, b, std::back_inserter(out));
      for (const Res& r : out) {
        if (const Pt* p = boost::get<Pt>(&r)) {
          const Point_2& q = p->first;
          if (q != a.source() && q != a.target() && q != b.source() && q != b.target()) t_.crossed = true;
        }
        *oi++ = r;
      }
      return oi;
    }

   private:
    const Traits& t_;
  };
  Intersect_2 intersect_2_object() const { return Intersect_2(*this); }
};
using Segment = Traits::Curve_2;

// Thrown by insert_polled when the curves cross properly (see Traits).
struct ConstructedCrossing : std::runtime_error {
  ConstructedCrossing() : std::runtime_error("the segments cross between their end points") {}
};

// The doubles of a point (exact: the arrangement's points are doubles; the
// name is from the exact kernel, whose points this approximated).
inline XY approx_xy(const Point& p) { return {p.x(), p.y()}; }

// What an arrangement edge is.
enum class EdgeKind : int8_t { Boundary = 0, Skeleton = 1, Branch = 2, Split = 3 };

struct VertexData {
  int8_t unused = 0;
};
struct HalfedgeData {
  // Edges made by M2's insertion are skeleton edges by default; M1 marks
  // every edge it builds as Boundary.
  EdgeKind kind = EdgeKind::Skeleton;
  // scratch flag of one walk over the edges (edge chains, M4 ring walks),
  // cleared by the walk that uses it
  mutable uint8_t mark = 0;
  // 1: the edge lies on the boundary of the territory (the extent)
  uint8_t extent = 0;
};
struct FaceData {
  int32_t info = -1;  // index into Model::faces, -1 for the unbounded face
};

// Arr_extended_dcel with its records drawn from a RecordPool (pool.h).
template <class Traits_, class VData, class HData, class FData>
class PooledDcel
    : public CGAL::Arr_dcel_base<CGAL::Arr_extended_vertex<CGAL::Arr_vertex_base<typename Traits_::Point_2>, VData>,
                                 CGAL::Arr_extended_halfedge<
                                     CGAL::Arr_halfedge_base<typename Traits_::X_monotone_curve_2>, HData>,
                                 CGAL::Arr_extended_face<CGAL::Arr_face_base, FData>, PoolAllocator<int>> {
 public:
  using Vertex_data = VData;
  using Halfedge_data = HData;
  using Face_data = FData;
  template <typename T>
  class rebind {
   public:
    using other = PooledDcel<T, VData, HData, FData>;
  };
  PooledDcel() {}
  virtual ~PooledDcel() {}
};
using Dcel = PooledDcel<Traits, VertexData, HalfedgeData, FaceData>;
using Arrangement = CGAL::Arrangement_2<Traits, Dcel>;

// How a face came to be.
enum class FaceOrigin : int8_t {
  Addressed = 0,       // a parcel with one or more postcodes
  Unaddressed = 1,     // a parcel without postcode, not infrastructure
  Infrastructure = 2,  // an infrastructure parcel (or a part of one after M2)
  NoParcel = 3,        // no parcel location point fell in this face
};
const char* face_origin_name(FaceOrigin o);

struct Parcel {
  std::string id;
  std::string culture;  // empty when NULL
  bool infrastructure = false;         // what M1 and M2 use
  bool coded_infrastructure = false;   // what its culture code says (infrastructure_shape.h)
  std::vector<std::string> postcodes;  // sorted, unique
  double gx = 0, gy = 0;               // location in grid units (global)
  std::string rowref;                  // where the row came from, for messages
};

struct FaceInfo {
  int32_t parcel = -1;            // index into Model::parcels
  std::vector<int32_t> extra;     // further parcels located in the same face
  int32_t code = -1;              // postcode set (index into Model::codes), -1 none
  int32_t iteration = -1;         // M3 round that assigned `code`, 0 = addressed
  bool nearest = false;           // M3 gave it the nearest face's code: it could not be reached
  int32_t parent = -1;            // the face this one was split from (M2), or -1
  int32_t id = 0;                 // public, deterministic face id (1-based), see output.h
  int32_t source = -1;            // the M1 face this face is (a part of)
  int32_t source_id = 0;          // public id of that M1 face
  FaceOrigin origin = FaceOrigin::NoParcel;
  bool infrastructure = false;
  double area = 0;                // square metres, as of the last assign_face_ids (output.h)
};

// A finding about the input or a step, listable by the user.
struct Anomaly {
  std::string kind;       // e.g. "parcel_outside", "dangling_edge"
  std::string parcel_id;  // may be empty
  int32_t face = -1;      // face index or -1
  std::vector<uint8_t> wkb;  // geometry (EWKB), may be empty
  std::string detail;
  // A point of it in local coordinates, for anomalies without face or
  // parcel (a crossing; a dangling edge's midpoint): a partition keeps
  // those that lie in or on a face it returns (partition_anomalies).
  bool has_at = false;
  XY at{};
};

class Model {
 public:
  // ---- configuration ----
  double snap = 0.001;
  int32_t srid = 0;
  bool srid_set = false;
  bool report_timings = true;  // progress lines carry seconds (off for reproducible tests)
  int64_t ox = 0, oy = 0;  // origin in grid units (global = local + origin)
  // Faces without any parcel of at least this many square metres are
  // skeletonized and split like infrastructure (M2); smaller ones go to a
  // neighbour in M3. 0: none.
  double gap_area = 1000;
  // which faces are infrastructure (infrastructure_shape.h): 0 by culture
  // code, 1 by shape (codes ignored), 2 both
  int infrastructure_mode = 0;
  // A location point of a non-infrastructure parcel inside a face that an
  // infrastructure parcel's point also lies in: kept (its postcodes count
  // for the face) or, by default, ignored for that face (reported).
  bool keep_stray_points = false;
  // false: M1 does not locate the parcels' points (L2); ppc_voronoi_map's
  // faces take their nearest site instead (voronoi_cells.h)
  bool locate_parcels = true;
  // The local origin is given (a partition of a partitioned build takes the
  // whole input's, docs/partitioned.md): M1 keeps ox, oy as set.
  bool origin_fixed = false;
  // A partition's halo box (global grid units, inclusive) when on: its
  // sides flagged open lie beyond every edge of the whole input, so a face
  // reaching one is the outside of the whole map and M1 numbers it as
  // outside (info -1). Bit 0 west, 1 south, 2 east, 3 north.
  struct Frame {
    bool on = false;
    int64_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    int open = 0;
  } frame;

  // ---- state ----
  // The arrangement's records come from pool_ (pool.h): the pool is
  // declared before it (destroyed after it) and current while it is made.
  RecordPool pool_;
  PoolScope pool_scope_{&pool_};
  Arrangement arr;
  PoolScopeEnd pool_scope_end_{pool_scope_};
  std::vector<Parcel> parcels;
  std::vector<FaceInfo> faces;
  std::vector<std::vector<std::string>> codes;  // interned postcode sets
  std::map<std::vector<std::string>, int32_t> code_index;
  std::vector<Anomaly> anomalies;
  std::vector<std::pair<std::string, double>> stats;  // counts and seconds, in order
  // Building footprints (buildings.h), shrunk by the tolerance: boundary
  // cycles in global grid units.
  struct Footprint {
    std::string id, rowref;
    std::vector<std::vector<std::pair<int64_t, int64_t>>> rings;
  };
  std::vector<Footprint> footprints;
  // Set by glue_buildings (empty otherwise): per face, the face that
  // stands for its building group in M3 (-1: none), and at those faces the
  // postcode set the group takes in M3's first round (-1: it grows).
  std::vector<int32_t> unit, unit_code;

  // ---- callbacks ----
  std::function<bool()> interrupted;                 // true: stop now
  std::function<void(const std::string&)> progress;  // one line per phase

  // ---- memory ceiling ----
  // Bytes by which the process's private resident memory (RssAnon; under
  // ASan the sanitizer's allocation count) may grow beyond what it was when
  // the limit was set; 0: no limit. Checked by poll() at most every 10 ms;
  // past the limit poll() throws MemoryLimit.
  void set_memory_limit(int64_t bytes);
  int64_t memory_limit() const { return max_memory_; }
  // Bytes allocated now beyond the baseline (0 when the platform cannot say).
  int64_t memory_used() const;

  // Every long loop calls this: throws Cancelled when the caller asks to
  // stop, MemoryLimit past the ceiling.
  void poll() const {
    if (interrupted && interrupted()) throw Cancelled();
    if (max_memory_ > 0) check_memory();
    auto now = std::chrono::steady_clock::now();
    if (now - last_poll_ > max_poll_gap_) max_poll_gap_ = now - last_poll_;
    last_poll_ = now;
  }
  // Restarts the clock of the poll gaps without recording the stretch so
  // far: for time spent outside the core (reading the input in the
  // database, which checks for interrupts itself).
  void reset_poll_clock() const { last_poll_ = std::chrono::steady_clock::now(); }
  // The end of a phase ("M1 load: ..."): records the longest stretch without
  // a poll in it as the stat max_poll_gap_<phase> (seconds; how long a
  // cancel can wait), then sends the line to the progress callback.
  void note(const std::string& msg);
  void stat(const std::string& name, double v) { stats.emplace_back(name, v); }
  double stat_or(const std::string& name, double otherwise) const {
    for (const auto& s : stats)
      if (s.first == name) return s.second;
    return otherwise;
  }
  // (replacing an earlier value of the same name)
  void set_stat(const std::string& name, double v) {
    for (auto& s : stats)
      if (s.first == name) return void(s.second = v);
    stats.emplace_back(name, v);
  }
  // " in 1.23 s" or "" when timings are not reported
  std::string secs(double s) const;

  int32_t intern_codes(const std::vector<std::string>& set);

  // local grid units <-> global metres
  XY to_global(double lx, double ly) const {
    return {(lx + static_cast<double>(ox)) * snap, (ly + static_cast<double>(oy)) * snap};
  }
  XY to_global(const Point& p) const {
    XY a = approx_xy(p);
    return to_global(a.x, a.y);
  }

  // The polygon (with holes) of a bounded face in global coordinates. Rings that
  // touch themselves are split at the touching vertex, so the result is a valid
  // polygon; a face whose boundary splits into several shells yields several.
  MultiPolygon face_polygons(Arrangement::Face_const_handle f) const;
  // Area in square metres of a bounded face (outer boundary minus holes).
  double face_area(Arrangement::Face_const_handle f) const;

  // CGAL::insert(a, first, last) into the empty arrangement a (one sweep),
  // polling every 256 sweep events, so that a long sweep stops promptly on
  // cancel or the memory ceiling (defined in sweep.h).
  template <class It>
  void insert_polled(Arrangement& a, It first, It last) const;
  // CGAL::locate(arr, first, last, out) (one batched point-location sweep),
  // polled the same way.
  template <class PIt, class OutIt>
  void locate_polled(const Arrangement& arr, PIt first, PIt last, OutIt out) const;

  // A segment that splits a face: it lies inside the face `face` (an index
  // into faces) and meets the face's boundary at most at its ends.
  struct NewSegment {
    Point a, b;
    int32_t face;
    EdgeKind kind;
    // For split_faces_in_place: the arrangement vertices at the ends (null
    // where an end is a new point) and the face the segment lies in.
    Arrangement::Vertex_handle va{}, vb{};
    Arrangement::Face_handle fh{};
  };
  struct SplitOutcome {
    // for every face index after the split, the index it is a part of
    // (itself for a face that was not split or kept its index)
    std::vector<int32_t> part_of;
    size_t boundary_pieces = 0;  // boundary edges a new segment ended on (split there)
    size_t lost = 0;             // faces that could not be traced back (anomaly)
    size_t stubs = 0;            // new pieces that split nothing, removed
    std::string refused;         // split_faces_in_place: why it could not
  };
  // Splits faces by new segments: one sweep over the current edges and the
  // new segments into the cleared arrangement (splitting the existing one
  // makes CGAL walk a huge face boundary at each of thousands of splits).
  // Faces are traced back through their edges: an old halfedge names its
  // old face, a new segment its face. One part of a split face keeps the
  // FaceInfo and the index; the other parts get copies with new indices.
  // Old edges keep their kind; pieces of old edges keep Boundary.
  SplitOutcome split_faces(const std::vector<NewSegment>& segs);
  // The same result without a sweep, face by face in place: segments that
  // split nothing (bridges) are left out, the others are inserted at their
  // vertices, each face's from its boundary inwards. Needs segments grouped
  // by face, with va/vb/fh set, that meet each other and the face boundary
  // only at common ends; checks that exactly first (exact predicates on the
  // doubles) and returns false, the arrangement untouched, when it does
  // not hold (or a boundary point is not a double), so that the caller can
  // fall back to split_faces().
  bool split_faces_in_place(const std::vector<NewSegment>& segs, SplitOutcome& out);
  // One face's planned segments into the arrangement (split_faces.cpp).
  void insert_plan(struct FacePlan& plan, SplitOutcome& out, size_t& done);

  void add_anomaly(std::string kind, std::string parcel_id, int32_t face, std::vector<uint8_t> wkb,
                   std::string detail = {}) {
    Anomaly a;
    a.kind = std::move(kind);
    a.parcel_id = std::move(parcel_id);
    a.face = face;
    a.wkb = std::move(wkb);
    a.detail = std::move(detail);
    anomalies.push_back(std::move(a));
  }

 private:
  void check_memory() const;
  int64_t max_memory_ = 0;
  int64_t memory_base_ = 0;
  mutable std::chrono::steady_clock::time_point next_memory_check_{};
  mutable std::chrono::steady_clock::time_point last_poll_ = std::chrono::steady_clock::now();
  mutable std::chrono::steady_clock::duration max_poll_gap_{};
  mutable int64_t phase_peak_ = 0;  // the most memory_used() seen by check_memory() since the last note()
};

// "1 face", "2 faces": a count and its noun, for the progress lines.
inline std::string count_of(size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

// Wall-clock seconds since construction.
class Stopwatch {
 public:
  Stopwatch() : t0_(std::chrono::steady_clock::now()) {}
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }

 private:
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace ppc
