// ppc core: CGAL's sweeps with polls, so that a long sweep stops promptly
// on cancel or the memory ceiling: the construction sweep of CGAL::insert
// (Model::insert_polled, M1 and S2.5) and the batched point location of
// CGAL::locate (Model::locate_polled, M1's L2).
#pragma once

#include <CGAL/Arr_batched_point_location.h>
#include <CGAL/Surface_sweep_2.h>
#include <CGAL/Surface_sweep_2/Arr_construction_ss_visitor.h>

#include <exception>
#include <iterator>
#include <memory>
#include <tuple>
#include <type_traits>
#include <vector>

#include "model.h"

namespace ppc {

// The construction sweep of CGAL::insert into an empty arrangement, with a
// visitor that polls the model every 256 sweep events. A cancel or the memory
// ceiling inside the sweep stops it through the sweep's own stop_sweep(), so
// that CGAL frees its events and subcurves normally (an exception thrown
// through the sweep would leak them); the exception is rethrown afterwards
// and the half-built arrangement is only ever destroyed, never used.
namespace detail {

// The polls of a sweep visitor: every 256 events; a stop is kept (rethrown
// once the sweep has returned) and the sweep ended through stop_sweep().
class SweepPoller {
 public:
  explicit SweepPoller(const Model& m) : m_(m) {}
  template <class Sweep>
  void tick(Sweep* sweep) {
    if (error || (++n_ & 255) != 0) return;
    try {
      m_.poll();
    } catch (...) {
      error = std::current_exception();
      sweep->stop_sweep();
    }
  }
  std::exception_ptr error;

 private:
  const Model& m_;
  size_t n_ = 0;
};

template <class Helper>
class PollingVisitor : public CGAL::Arr_construction_ss_visitor<Helper, PollingVisitor<Helper>> {
  using Base = CGAL::Arr_construction_ss_visitor<Helper, PollingVisitor<Helper>>;

 public:
  PollingVisitor(typename Base::Arrangement_2* arr, const Model& m) : Base(arr), poller(m) {}

  bool after_handle_event(typename Base::Event* event, typename Base::Status_line_iterator iter, bool flag) {
    bool release = Base::after_handle_event(event, iter, flag);
    if (crossed != nullptr && *crossed && !poller.error) {
      // a proper crossing was constructed while handling this event: its
      // point is in the queue, not yet used; stop before it is
      poller.error = std::make_exception_ptr(ConstructedCrossing());
      this->surface_sweep()->stop_sweep();
      return release;
    }
    poller.tick(this->surface_sweep());
    return release;
  }

  SweepPoller poller;
  const bool* crossed = nullptr;  // the traits' flag (ppc::Traits), or null
};

// The construction sweep with its initialisation polled too: CGAL first
// makes an event per curve end (1.5 s for 673k segments, and no visitor
// hook there). A stop during it undoes the partial initialisation (the
// subcurves made so far; the events go with the sweep object) and throws.
template <class SweepBase>
class PollingSweep : public SweepBase {
  using Base = SweepBase;

 public:
  using Base::Base;
  using Attribute = typename Base::Event::Attribute;

  // the curves, then points of each given kind (none for a construction)
  template <class It, class... Points>
  void sweep_polled(It first, It last, const Model& m, Points... points) {
    this->m_visitor->before_sweep();
    this->m_num_of_subCurves = static_cast<unsigned int>(std::distance(first, last));
    this->_init_structures();
    unsigned int made = 0;
    try {
      for (It it = first; it != last; ++it, ++made) {
        if ((made & 4095) == 0) m.poll();
        this->_init_curve(*it, made);
      }
      size_t n = 0;
      auto init_points = [&](auto range) {
        for (auto p = std::get<0>(range); p != std::get<1>(range); ++p) {
          if ((++n & 4095) == 0) m.poll();
          this->_init_point(*p, std::get<2>(range));
        }
      };
      (init_points(points), ...);
      (void)init_points;  // (no points: the fold is empty)
    } catch (...) {
      this->m_queue->clear();
      for (unsigned int k = 0; k < made; ++k)
        std::allocator_traits<typename Base::Subcurve_alloc>::destroy(this->m_subCurveAlloc, this->m_subCurves + k);
      if (this->m_num_of_subCurves > 0) this->m_subCurveAlloc.deallocate(this->m_subCurves, this->m_num_of_subCurves);
      this->m_num_of_subCurves = 0;
      throw;
    }
    this->_sweep();
    this->_complete_sweep();
    this->m_visitor->after_sweep();
  }
};

// The batched point-location visitor, polling every 256 sweep events.
template <class Helper, class OutIt>
class PollingBplVisitor : public CGAL::Arr_batched_pl_ss_visitor<Helper, OutIt, PollingBplVisitor<Helper, OutIt>> {
  using Base = CGAL::Arr_batched_pl_ss_visitor<Helper, OutIt, PollingBplVisitor<Helper, OutIt>>;

 public:
  PollingBplVisitor(const typename Base::Arrangement_2* arr, OutIt& oi, const Model& m) : Base(arr, oi), poller(m) {}

  bool after_handle_event(typename Base::Event* event, typename Base::Status_line_iterator above, bool on_above) {
    bool release = Base::after_handle_event(event, above, on_above);
    poller.tick(this->surface_sweep());
    return release;
  }

  SweepPoller poller;
};

}  // namespace detail

template <class PIt, class OutIt>
void Model::locate_polled(const Arrangement& arr, PIt first, PIt last, OutIt out) const {
  // CGAL::locate (Arr_batched_point_location.h), with polls
  using Arr = Arrangement::Base;
  using Alloc = typename Arr::Allocator;
  using Bgt2 = CGAL::Arr_batched_point_location_traits_2<Arr>;
  using Event = CGAL::Ss2::No_overlap_event<Bgt2, Alloc>;
  using Curve = CGAL::Ss2::No_overlap_subcurve<Bgt2, Event, Alloc>;
  using Helper = typename Arr::Topology_traits::template Batched_point_location_helper<Event, Curve>;
  using Visitor = detail::PollingBplVisitor<Helper, OutIt>;
  std::vector<typename Bgt2::X_monotone_curve_2> curves;
  curves.reserve(arr.number_of_edges());
  for (auto e = arr.edges_begin(); e != arr.edges_end(); ++e) {
    if ((curves.size() & 4095) == 0) poll();
    // each curve with its halfedge directed from right to left
    Arrangement::Halfedge_const_handle h = e;
    if (e->direction() != CGAL::ARR_RIGHT_TO_LEFT) h = e->twin();
    curves.emplace_back(e->curve(), h);
  }
  std::vector<typename Bgt2::Point_2> isolated;
  for (auto v = arr.vertices_begin(); v != arr.vertices_end(); ++v)
    if (v->is_isolated()) isolated.emplace_back(v->point(), Arrangement::Vertex_const_handle(v));
  Bgt2 traits(*arr.geometry_traits());
  Visitor visitor(&arr, out, *this);
  detail::PollingSweep<CGAL::Ss2::No_intersection_surface_sweep_2<Visitor>> sweep(&traits, &visitor);
  sweep.sweep_polled(curves.begin(), curves.end(), *this,
                     std::make_tuple(isolated.begin(), isolated.end(), Event::ACTION),
                     std::make_tuple(first, last, Event::QUERY));
  if (visitor.poller.error) std::rethrow_exception(visitor.poller.error);
}

// CGAL::insert(a, first, last) of x-monotone curves into the empty
// arrangement a, of any traits (polygon_edges.cpp has its own), polled.
template <class Arr2, class It>
void insert_polled_into(const Model& m, Arr2& a, It first, It last) {
  using Tr = typename Arr2::Geometry_traits_2;
  static_assert(std::is_same<typename std::iterator_traits<It>::value_type, typename Tr::X_monotone_curve_2>::value,
                "insert_polled takes x-monotone curves");
  // only the construction sweep (into an empty arrangement) can be polled
  if (!a.is_empty()) throw std::logic_error("insert_polled needs an empty arrangement");
  using Arr = typename Arr2::Base;  // Arrangement_on_surface_2
  using Alloc = typename Arr::Allocator;
  using Event = CGAL::Arr_construction_event<Tr, Arr, Alloc>;
  using Curve = CGAL::Arr_construction_subcurve<Tr, Event, Alloc>;
  using Helper = typename Arr::Topology_traits::template Construction_helper<Event, Curve>;
  using Visitor = detail::PollingVisitor<Helper>;
  static_assert(std::is_same<typename Visitor::Geometry_traits_2, Tr>::value, "sweep traits differ");
  Visitor visitor(&a, m);
  if constexpr (std::is_same<Tr, Traits>::value) {
    a.geometry_traits()->crossed = false;
    visitor.crossed = &a.geometry_traits()->crossed;
  }
  detail::PollingSweep<CGAL::Ss2::Surface_sweep_2<Visitor>> sweep(a.geometry_traits(), &visitor);
  sweep.sweep_polled(first, last, m);
  if (visitor.poller.error) std::rethrow_exception(visitor.poller.error);
  if constexpr (std::is_same<Tr, Traits>::value)
    if (a.geometry_traits()->crossed) throw ConstructedCrossing();  // (in the last event)
}

template <class It>
void Model::insert_polled(Arrangement& a, It first, It last) const {
  insert_polled_into(*this, a, first, last);
}

}  // namespace ppc
