#include "locate.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <stdexcept>

namespace ppc {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

// exact sign of the turn a -> b -> p (doubles in, filtered exact predicate)
inline CGAL::Orientation turn(double ax, double ay, double bx, double by, double px, double py) {
  return CGAL::orientation(K::Point_2(ax, ay), K::Point_2(bx, by), K::Point_2(px, py));
}

constexpr int64_t kMaxCellsPerAxis = 2048;

}  // namespace

void RegionLocator::add_region(int32_t id, const MultiPolygon& mp) {
  if (built_) throw std::logic_error("RegionLocator: add_region after build");
  if (id <= 0) throw std::invalid_argument("RegionLocator: region ids are > 0");
  auto ring = [&](const std::vector<XY>& r) {
    const size_t n = r.size();
    if (n < 2) return;
    const bool closed = r.front().x == r.back().x && r.front().y == r.back().y;
    const size_t m = closed ? n - 1 : n;
    for (size_t i = 0; i < m; ++i) {
      const XY &a = r[i], &b = r[(i + 1) % n];
      if (a.x == b.x && a.y == b.y) continue;
      edges_.push_back({a.x, a.y, b.x, b.y, id});
    }
  };
  for (const Polygon& p : mp) {
    ring(p.shell);
    for (const auto& h : p.holes) ring(h);
  }
}

int64_t RegionLocator::cell_x(double x) const {
  return std::clamp<int64_t>(static_cast<int64_t>(std::floor((x - x0_) / size_)), 0, nx_ - 1);
}

int64_t RegionLocator::cell_y(double y) const {
  return std::clamp<int64_t>(static_cast<int64_t>(std::floor((y - y0_) / size_)), 0, ny_ - 1);
}

void RegionLocator::build(const std::function<void()>& poll) {
  auto tick = [&](size_t i) {
    if (poll && (i & 65535) == 0) poll();
  };
  built_ = true;
  if (edges_.empty()) return;
  x0_ = y0_ = INFINITY;
  x1_ = y1_ = -INFINITY;
  for (const Edge& e : edges_) {
    x0_ = std::min({x0_, e.ax, e.bx}), x1_ = std::max({x1_, e.ax, e.bx});
    y0_ = std::min({y0_, e.ay, e.by}), y1_ = std::max({y1_, e.ay, e.by});
  }
  // about two edges per cell, at most kMaxCellsPerAxis cells a side
  const double w = x1_ - x0_, h = y1_ - y0_;
  const double target = std::max(1.0, double(edges_.size()) / 2);
  size_ = std::sqrt(std::max(w * h, 1e-300) / target);
  size_ = std::max({size_, w / kMaxCellsPerAxis, h / kMaxCellsPerAxis, 1e-9 * (1 + std::fabs(x0_) + std::fabs(y0_))});
  nx_ = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(w / size_)));
  ny_ = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(h / size_)));
  nx_ = std::min(nx_, kMaxCellsPerAxis + 1), ny_ = std::min(ny_, kMaxCellsPerAxis + 1);
  const size_t n_cells = static_cast<size_t>(nx_ * ny_);
  // An edge goes into every cell its bounding box, widened a little, meets:
  // so a cell without edges is surely away from every edge.
  const double eps = size_ * 1e-6;
  auto range = [&](const Edge& e, int64_t& i0, int64_t& i1, int64_t& j0, int64_t& j1) {
    i0 = cell_x(std::min(e.ax, e.bx) - eps), i1 = cell_x(std::max(e.ax, e.bx) + eps);
    j0 = cell_y(std::min(e.ay, e.by) - eps), j1 = cell_y(std::max(e.ay, e.by) + eps);
  };
  start_.assign(n_cells + 1, 0);
  for (size_t k = 0; k < edges_.size(); ++k) {
    tick(k);
    int64_t i0, i1, j0, j1;
    range(edges_[k], i0, i1, j0, j1);
    for (int64_t j = j0; j <= j1; ++j)
      for (int64_t i = i0; i <= i1; ++i) ++start_[static_cast<size_t>(j * nx_ + i) + 1];
  }
  for (size_t c = 0; c < n_cells; ++c) start_[c + 1] += start_[c];
  items_.resize(start_[n_cells]);
  std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
  for (size_t k = 0; k < edges_.size(); ++k) {
    tick(k);
    int64_t i0, i1, j0, j1;
    range(edges_[k], i0, i1, j0, j1);
    for (int64_t j = j0; j <= j1; ++j)
      for (int64_t i = i0; i <= i1; ++i) items_[fill[static_cast<size_t>(j * nx_ + i)]++] = static_cast<uint32_t>(k);
  }
  stamp_.assign(edges_.size(), 0);
  // The region of each cell without edges, row by row from the right: the
  // walk from its centre ends in a cell already known.
  uniform_.assign(n_cells, -1);
  for (int64_t j = 0; j < ny_; ++j) {
    tick(0);
    for (int64_t i = nx_ - 1; i >= 0; --i) {
      const size_t c = static_cast<size_t>(j * nx_ + i);
      if (start_[c] == start_[c + 1])
        uniform_[c] = walk(x0_ + (double(i) + 0.5) * size_, y0_ + (double(j) + 0.5) * size_, i, j);
    }
  }
}

int32_t RegionLocator::walk(double x, double y, int64_t i, int64_t j) const {
  if (++walk_id_ == 0) {  // wrapped: forget the stamps
    std::fill(stamp_.begin(), stamp_.end(), 0);
    walk_id_ = 1;
  }
  parity_.clear();
  touching_.clear();
  int64_t k = i;
  for (; k < nx_; ++k) {
    const size_t c = static_cast<size_t>(j * nx_ + k);
    if (k > i && uniform_[c] >= 0) break;
    for (uint32_t t = start_[c]; t < start_[c + 1]; ++t) {
      const uint32_t ei = items_[t];
      if (stamp_[ei] == walk_id_) continue;
      stamp_[ei] = walk_id_;
      const Edge& e = edges_[ei];
      const bool a_up = e.ay > y, b_up = e.by > y;
      const bool in_box = x >= std::min(e.ax, e.bx) && x <= std::max(e.ax, e.bx) && y >= std::min(e.ay, e.by) &&
                          y <= std::max(e.ay, e.by);
      if (a_up == b_up && !in_box) continue;
      const CGAL::Orientation o = turn(e.ax, e.ay, e.bx, e.by, x, y);
      if (in_box && o == CGAL::COLLINEAR) {
        touching_.push_back(e.region);
        continue;
      }
      // the half-open rule: the edge crosses the line y = const if its ends
      // lie on different sides of it (an end exactly on it counts below);
      // the crossing is right of the point if the point lies left of an
      // upward edge or right of a downward one
      if (a_up != b_up && (b_up ? o == CGAL::LEFT_TURN : o == CGAL::RIGHT_TURN)) {
        auto it = std::find_if(parity_.begin(), parity_.end(), [&](const auto& p) { return p.first == e.region; });
        if (it == parity_.end())
          parity_.emplace_back(e.region, true);
        else
          it->second = !it->second;
      }
    }
  }
  if (!touching_.empty()) return *std::min_element(touching_.begin(), touching_.end());
  // The walk's end lies in a cell without edges (all crossings counted lie
  // left of it) or beyond the grid, outside every region.
  const int32_t end = k < nx_ ? uniform_[static_cast<size_t>(j * nx_ + k)] : 0;
  int32_t best = INT32_MAX;
  bool end_seen = false;
  for (const auto& [region, odd] : parity_) {
    if (region == end) end_seen = true;
    if ((region == end) != odd) best = std::min(best, region);
  }
  if (end > 0 && !end_seen) best = std::min(best, end);
  return best == INT32_MAX ? 0 : best;
}

int32_t RegionLocator::locate(double x, double y) const {
  if (!built_) throw std::logic_error("RegionLocator: locate before build");
  if (edges_.empty() || !(x >= x0_ && x <= x1_ && y >= y0_ && y <= y1_)) return 0;  // also NaN
  const int64_t i = cell_x(x), j = cell_y(y);
  const int32_t u = uniform_[static_cast<size_t>(j * nx_ + i)];
  if (u >= 0) return u;
  return walk(x, y, i, j);
}

size_t RegionLocator::uniform_cells() const {
  return static_cast<size_t>(std::count_if(uniform_.begin(), uniform_.end(), [](int32_t u) { return u >= 0; }));
}

size_t RegionLocator::memory_bytes() const {
  return edges_.capacity() * sizeof(Edge) + (start_.capacity() + items_.capacity() + stamp_.capacity()) * 4 +
         uniform_.capacity() * 4;
}

}  // namespace ppc
