#include "locate.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cfloat>
#include <climits>
#include <cmath>
#include <set>
#include <stdexcept>

namespace ppc {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

// exact sign of the turn a -> b -> p (doubles in, filtered exact predicate)
inline CGAL::Orientation turn(double ax, double ay, double bx, double by, double px, double py) {
  return CGAL::orientation(K::Point_2(ax, ay), K::Point_2(bx, by), K::Point_2(px, py));
}

constexpr int64_t kMaxCellsPerAxis = 2048;
// items_ holds edge indices and start_ item offsets, both uint32_t: the
// edges and the items are checked to fit (half the memory of 64-bit ones).
constexpr uint64_t kMaxEdges = UINT32_MAX - 1;
// uniform_ encodes a layer l as l + 1 and as -l - 2
constexpr uint64_t kMaxLayers = uint64_t(INT32_MAX) - 1;
// poll() about every this many units of work (cells or edges visited)
constexpr uint64_t kPollWork = uint64_t(1) << 20;
// Scratch per layer while the index is used and built: layer_stamp_,
// layer_odd_, the build's flags and list and a std::set node (generously).
constexpr uint64_t kBytesPerLayer = 4 + 1 + 2 + 4 + 64;

}  // namespace

void RegionLocator::add_region(int32_t id, const MultiPolygon& mp) {
  if (built_) throw std::logic_error("RegionLocator: add_region after build");
  if (id <= 0) throw std::invalid_argument("RegionLocator: region ids are > 0");
  // Checked before anything is kept, so that a refused call leaves nothing.
  uint64_t n = 0;
  auto check = [&](const std::vector<XY>& r) {
    for (const XY& p : r)
      if (!std::isfinite(p.x) || !std::isfinite(p.y))
        throw InputError("region " + std::to_string(id) + " has a NaN or infinite coordinate",
                         "Repair or remove the region's geometry; ppc needs finite coordinates.");
    n += r.size();
  };
  for (const Polygon& p : mp) {
    check(p.shell);
    for (const auto& h : p.holes) check(h);
  }
  if (n > kMaxEdges - edges_.size())
    throw InputError("the regions have more than " + std::to_string(kMaxEdges) + " edges",
                     "Split the map; the region locator indexes at most that many.");
  if (region_.size() >= kMaxLayers)
    throw InputError("more than " + std::to_string(kMaxLayers) + " region rows", "Split the map.");
  const auto layer = static_cast<uint32_t>(region_.size());
  const size_t before = edges_.size();
  auto ring = [&](const std::vector<XY>& r) {
    const size_t m = r.size();
    if (m < 2) return;
    const bool closed = r.front().x == r.back().x && r.front().y == r.back().y;
    const size_t k = closed ? m - 1 : m;
    for (size_t i = 0; i < k; ++i) {
      const XY &a = r[i], &b = r[(i + 1) % m];
      if (a.x == b.x && a.y == b.y) continue;
      edges_.push_back({a.x, a.y, b.x, b.y, layer});
    }
  };
  for (const Polygon& p : mp) {
    ring(p.shell);
    for (const auto& h : p.holes) ring(h);
  }
  if (edges_.size() > before) region_.push_back(id);  // a call without edges adds no region
}

// floor((x - x0) / size) clamped to the grid, computed in halves: x - x0
// can overflow (x0 = -1e308, x = 1e308), x / 2 - x0 / 2 cannot, and is the
// same number otherwise. The double arithmetic is monotone in x, so the
// cells are a partition of the plane into rectangles (a cell's sides are
// within rounding of the ideal grid lines), and a value between two
// doubles falls in a column between theirs. Compared before the
// conversion: an infinite or huge quotient is no undefined conversion.
int64_t RegionLocator::cell_x(double x) const {
  const double t = (x * 0.5 - x0h_) / sizeh_;
  if (!(t >= 1)) return 0;  // also NaN
  if (t >= double(nx_)) return nx_ - 1;
  return static_cast<int64_t>(t);
}

int64_t RegionLocator::cell_y(double y) const {
  const double t = (y * 0.5 - y0h_) / sizeh_;
  if (!(t >= 1)) return 0;
  if (t >= double(ny_)) return ny_ - 1;
  return static_cast<int64_t>(t);
}

// x0 + v * size without overflow in between (infinite only if the value is)
double RegionLocator::grid_x(double v) const { return 2 * (x0h_ + v * sizeh_); }
double RegionLocator::grid_y(double v) const { return 2 * (y0h_ + v * sizeh_); }

// The cells of an edge: for each row its bounding box meets, the columns of
// the part of the segment in that row's band, widened by margin_ (the
// rounding of the cell arithmetic, so that a point near a cell side counts
// in both cells) and by a bound on the rounding of the interpolation. So a
// diagonal edge takes O(cells crossed), not O(bounding box cells). Each
// row's columns are one interval: the walks rely on it (an edge found left
// of a cell without edges does not cross the row right of that cell). Where
// the interpolation could overflow, the row gets the bounding box's columns.
template <class F>
int64_t RegionLocator::edge_rows(const Edge& e, F&& f) const {
  const double minx = std::min(e.ax, e.bx), maxx = std::max(e.ax, e.bx);
  const double miny = std::min(e.ay, e.by), maxy = std::max(e.ay, e.by);
  const int64_t j0 = cell_y(miny), j1 = cell_y(maxy);
  const int64_t i_lo = cell_x(minx), i_hi = cell_x(maxx);
  const double dx = e.bx - e.ax, dy = e.by - e.ay;
  const bool slanted = j0 < j1 && i_lo < i_hi && std::isfinite(dx) && std::isfinite(dy) && dy != 0;
  // t = (y - ay) / dy and ax + t dx each round by a few ulps of |ax| + |dx|
  const double mx = margin_ + 32 * DBL_EPSILON * (std::fabs(e.ax) + std::fabs(e.bx));
  for (int64_t j = j0; j <= j1; ++j) {
    int64_t i0 = i_lo, i1 = i_hi;
    if (slanted) {
      // the band of row j, widened: every y that cell_y maps to j
      const double ylo = j == j0 ? -INFINITY : grid_y(double(j)) - margin_;
      const double yhi = j == j1 ? INFINITY : grid_y(double(j + 1)) + margin_;
      double ta = std::clamp((ylo - e.ay) / dy, 0.0, 1.0), tb = std::clamp((yhi - e.ay) / dy, 0.0, 1.0);
      const double xa = e.ax + ta * dx, xb = e.ax + tb * dx;
      const double lo = std::min(xa, xb) - mx, hi = std::max(xa, xb) + mx;
      if (lo == lo && hi == hi) {  // not NaN
        i0 = std::min(std::max(i_lo, cell_x(lo)), i_hi);
        i1 = std::max(std::min(i_hi, cell_x(hi)), i0);
      }
    }
    f(j, i0, i1);
  }
  return j1 - j0 + 1;
}

int32_t RegionLocator::region_of(int32_t v) const {
  if (v == 0) return 0;
  if (v > 0) return region_[static_cast<size_t>(v) - 1];
  return region_[static_cast<size_t>(-int64_t(v) - 2)];
}

void RegionLocator::tick(uint64_t w) {
  poll_work_ += w;
  if (poll_work_ >= kPollWork) {
    poll_work_ = 0;
    if (poll_ && *poll_) (*poll_)();
  }
}

void RegionLocator::build(const std::function<void()>& poll, uint64_t budget_bytes) {
  if (built_) throw std::logic_error("RegionLocator: build twice");
  built_ = true;
  if (edges_.empty()) return;
  poll_ = &poll;
  poll_work_ = 0;
  measure_extent();
  const uint64_t budget = budget_bytes ? budget_bytes : kDefaultBudget;
  const uint64_t fixed = fixed_bytes(budget);
  choose_grid(budget - fixed);
  fill_items();
  classify_empty_cells();
  poll_ = nullptr;
}

void RegionLocator::measure_extent() {
  x0_ = y0_ = INFINITY;
  x1_ = y1_ = -INFINITY;
  for (const Edge& e : edges_) {
    x0_ = std::min({x0_, e.ax, e.bx}), x1_ = std::max({x1_, e.ax, e.bx});
    y0_ = std::min({y0_, e.ay, e.by}), y1_ = std::max({y1_, e.ay, e.by});
  }
  x0h_ = x0_ * 0.5, y0h_ = y0_ * 0.5;
  magnitude_ = std::max({std::fabs(x0_), std::fabs(x1_), std::fabs(y0_), std::fabs(y1_)});
}

uint64_t RegionLocator::grid_bytes(uint64_t cells, uint64_t items) {
  return items * sizeof(uint32_t) + (cells + 1) * sizeof(uint32_t) + cells * sizeof(int32_t);
}

// The memory: what every grid needs (per edge a stamp and a place in the
// build's run list, per layer its scratch) and, per grid, its cells and
// items (while the items are filled, a cursor per cell takes the place
// uniform_ takes later). The one-cell grid has one item per edge; if even
// that does not fit, no grid does. Returns the bytes every grid needs.
uint64_t RegionLocator::fixed_bytes(uint64_t budget) const {
  const uint64_t n_edges = edges_.size(), n_layers = region_.size();
  const uint64_t fixed = n_edges * 2 * sizeof(uint32_t) + n_layers * kBytesPerLayer;
  if (fixed + grid_bytes(1, n_edges) > budget)
    throw MemoryLimit("region locator: the index of " + std::to_string(n_edges) + " edges needs at least " +
                          std::to_string(fixed + grid_bytes(1, n_edges)) + " bytes, over its budget of " +
                          std::to_string(budget) + " bytes",
                      static_cast<int64_t>(std::min<uint64_t>(fixed + grid_bytes(1, n_edges), INT64_MAX)),
                      static_cast<int64_t>(std::min<uint64_t>(budget, INT64_MAX)));
  return fixed;
}

// The grid: about two edges per cell, coarsened until its cells and items
// fit `room` bytes (> grid_bytes(1, edges), checked by fixed_bytes).
// Leaves the per-cell item counts in start_.
void RegionLocator::choose_grid(uint64_t room) {
  // About two edges per cell, at most kMaxCellsPerAxis cells a side. Half
  // extents: finite even when the extent (e.g. 1e308 - -1e308) is not.
  const double wh = x1_ * 0.5 - x0_ * 0.5, hh = y1_ * 0.5 - y0_ * 0.5;
  const uint64_t n_edges = edges_.size();
  const double target = std::max(1.0, double(n_edges) / 2);
  double size = 2 * std::sqrt(wh / target) * std::sqrt(hh);
  // the floor keeps a cell many ulps of the coordinates wide (margin_)
  size = std::max({size, wh / (kMaxCellsPerAxis / 2), hh / (kMaxCellsPerAxis / 2), 1e-9 * (1 + magnitude_)});
  if (!std::isfinite(size)) size = std::max(wh, hh);
  auto cells_for = [&](double half_extent, double s) {
    const double n = std::ceil(half_extent / (s * 0.5));
    return n >= 1 ? std::min<int64_t>(static_cast<int64_t>(std::min(n, 1e9)), kMaxCellsPerAxis + 1) : 1;
  };
  // Coarsen (cells twice as wide) until the grid fits the budget: the
  // items are counted per cell (64-bit total) before anything else is
  // allocated, and the count stops as soon as they cannot fit.
  auto cell = [&](int64_t i, int64_t j) { return static_cast<size_t>(j * nx_ + i); };
  for (;;) {
    size_ = size, sizeh_ = size * 0.5;
    nx_ = cells_for(wh, size), ny_ = cells_for(hh, size);
    margin_ = 1e-3 * size_ + 64 * DBL_EPSILON * magnitude_;
    const uint64_t cells = static_cast<uint64_t>(nx_) * static_cast<uint64_t>(ny_);
    const uint64_t cells_bytes = grid_bytes(cells, 0);
    // the items that fit (and that uint32_t offsets can count)
    const uint64_t cap = cells_bytes > room ? 0 : std::min<uint64_t>((room - cells_bytes) / sizeof(uint32_t), UINT32_MAX);
    uint64_t n_items = 0;
    if (cap > 0) {
      start_.assign(static_cast<size_t>(cells) + 1, 0);
      for (const Edge& e : edges_) {
        uint64_t w = 0;
        edge_rows(e, [&](int64_t j, int64_t i0, int64_t i1) {
          for (int64_t i = i0; i <= i1; ++i) ++start_[cell(i, j) + 1];  // <= n_edges each
          w += uint64_t(i1 - i0 + 1);
        });
        tick(w);
        n_items += w;
        if (n_items > cap) break;
      }
      if (n_items <= cap) break;
    }
    if (nx_ == 1 && ny_ == 1)  // cannot be: one cell holds n_edges items, checked above
      throw std::logic_error("RegionLocator: the one-cell grid does not fit");
    size *= 2;
  }
}

// The items: every edge in the cells its segment crosses (CSR).
void RegionLocator::fill_items() {
  const size_t n_cells = static_cast<size_t>(nx_ * ny_);
  auto cell = [&](int64_t i, int64_t j) { return static_cast<size_t>(j * nx_ + i); };
  for (size_t c = 0; c < n_cells; ++c) start_[c + 1] += start_[c];  // the total fits: <= cap <= UINT32_MAX
  items_.resize(start_[n_cells]);
  {
    std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
    for (size_t k = 0; k < edges_.size(); ++k) {
      uint64_t w = 0;
      edge_rows(edges_[k], [&](int64_t j, int64_t i0, int64_t i1) {
        for (int64_t i = i0; i <= i1; ++i) items_[fill[cell(i, j)]++] = static_cast<uint32_t>(k);
        w += uint64_t(i1 - i0 + 1);
      });
      tick(w);
    }
  }
  stamp_.assign(edges_.size(), 0);
  layer_stamp_.assign(region_.size(), 0);
  layer_odd_.assign(region_.size(), 0);
  walk_id_ = 0;

}

void RegionLocator::classify_empty_cells() {
  // What lies in each cell without edges, row by row from the right, along
  // the line through the cells' centres: beyond the grid nothing; moving
  // left to the centre of the next cell without edges, the layers of the
  // edges crossed (in the cells passed: in a row an edge's cells are an
  // interval, so it crosses there or nowhere between the two centres)
  // toggle. A cell whose centre does not map back to it (coordinates so
  // large that the centre rounds away) stays -1: walks pass it like a cell
  // with edges.
  const size_t n_cells = static_cast<size_t>(nx_ * ny_);
  auto cell = [&](int64_t i, int64_t j) { return static_cast<size_t>(j * nx_ + i); };
  uniform_.assign(n_cells, -1);
  std::vector<uint8_t> in(region_.size(), 0), flip(region_.size(), 0);
  std::vector<uint32_t> flipped;  // the layers crossed in the run
  std::set<std::pair<int32_t, uint32_t>> inside;  // (region id, layer) of the layers around the centre
  std::vector<uint32_t> run;                      // the edges of the cells since the last centre
  auto next_id = [&] {
    if (++walk_id_ == 0) {
      std::fill(stamp_.begin(), stamp_.end(), 0);
      walk_id_ = 1;
    }
  };
  for (int64_t j = 0; j < ny_; ++j) {
    tick(uint64_t(nx_) + (start_[cell(nx_ - 1, j) + 1] - start_[cell(0, j)]));
    for (const auto& p : inside) in[p.second] = 0;
    inside.clear();
    run.clear();
    next_id();
    const double yc = grid_y(double(j) + 0.5);
    const bool row_ok = std::isfinite(yc) && cell_y(yc) == j;
    for (int64_t i = nx_ - 1; i >= 0; --i) {
      const size_t c = cell(i, j);
      if (start_[c] != start_[c + 1]) {
        for (uint32_t t = start_[c]; t < start_[c + 1]; ++t)
          if (stamp_[items_[t]] != walk_id_) stamp_[items_[t]] = walk_id_, run.push_back(items_[t]);
        continue;
      }
      const double xc = grid_x(double(i) + 0.5);
      if (!row_ok || !std::isfinite(xc) || cell_x(xc) != i) continue;
      for (uint32_t ei : run) {
        const Edge& e = edges_[ei];
        const bool a_up = e.ay > yc, b_up = e.by > yc;
        if (a_up == b_up) continue;
        const CGAL::Orientation o = turn(e.ax, e.ay, e.bx, e.by, xc, yc);
        if (b_up ? o != CGAL::LEFT_TURN : o != CGAL::RIGHT_TURN) continue;
        if (!flip[e.layer]) flipped.push_back(e.layer);
        flip[e.layer] ^= 2;  // bit 1: odd; bit 0 (below): listed
        flip[e.layer] |= 1;
      }
      // the net change only: one set operation per layer and run
      for (uint32_t l : flipped) {
        if (flip[l] & 2) {
          const std::pair<int32_t, uint32_t> key(region_[l], l);
          if (in[l])
            inside.erase(key);
          else
            inside.insert(key);
          in[l] ^= 1;
        }
        flip[l] = 0;
      }
      flipped.clear();
      run.clear();
      next_id();
      if (inside.empty())
        uniform_[c] = 0;
      else if (inside.size() == 1)
        uniform_[c] = static_cast<int32_t>(inside.begin()->second) + 1;
      else
        uniform_[c] = -static_cast<int32_t>(inside.begin()->second) - 2;
    }
  }
}

int32_t RegionLocator::walk(double x, double y, int64_t i, int64_t j) const {
  if (++walk_id_ == 0) {  // wrapped: forget the stamps
    std::fill(stamp_.begin(), stamp_.end(), 0);
    std::fill(layer_stamp_.begin(), layer_stamp_.end(), 0);
    walk_id_ = 1;
  }
  crossed_.clear();
  touching_.clear();
  int64_t k = i;
  for (; k < nx_; ++k) {
    const size_t c = static_cast<size_t>(j * nx_ + k);
    if (k > i && uniform_[c] >= 0) break;  // a stop: no edges, in at most one region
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
        touching_.push_back(region_[e.layer]);
        continue;
      }
      // the half-open rule: the edge crosses the line y = const if its ends
      // lie on different sides of it (an end exactly on it counts below);
      // the crossing is right of the point if the point lies left of an
      // upward edge or right of a downward one
      if (a_up != b_up && (b_up ? o == CGAL::LEFT_TURN : o == CGAL::RIGHT_TURN)) {
        const uint32_t l = e.layer;
        if (layer_stamp_[l] != walk_id_) {
          layer_stamp_[l] = walk_id_;
          layer_odd_[l] = 1;
          crossed_.push_back(l);
        } else {
          layer_odd_[l] ^= 1;
        }
      }
    }
  }
  if (!touching_.empty()) return *std::min_element(touching_.begin(), touching_.end());
  // The walk's end lies in a stop (all crossings counted lie left of it,
  // none between it and them uncounted) or beyond the grid, outside every
  // region. A layer is around the point if it is around the end and
  // crossed an even number of times, or not and crossed an odd number.
  const int32_t end = k < nx_ ? uniform_[static_cast<size_t>(j * nx_ + k)] : 0;  // 0 or layer + 1
  bool found = false;
  int32_t best = 0;
  auto take = [&](int32_t r) {
    if (!found || r < best) best = r, found = true;
  };
  for (uint32_t l : crossed_)
    if (layer_odd_[l] && (end == 0 || l != static_cast<uint32_t>(end - 1))) take(region_[l]);
  if (end > 0) {
    const auto l = static_cast<uint32_t>(end - 1);
    if (!(layer_stamp_[l] == walk_id_ && layer_odd_[l])) take(region_[l]);
  }
  return found ? best : 0;
}

int32_t RegionLocator::locate(double x, double y) const {
  if (!built_) throw std::logic_error("RegionLocator: locate before build");
  if (edges_.empty() || !(x >= x0_ && x <= x1_ && y >= y0_ && y <= y1_)) return 0;  // also NaN
  const int64_t i = cell_x(x), j = cell_y(y);
  const int32_t u = uniform_[static_cast<size_t>(j * nx_ + i)];
  if (u != -1) return region_of(u);
  return walk(x, y, i, j);
}

size_t RegionLocator::uniform_cells() const {
  return static_cast<size_t>(std::count_if(uniform_.begin(), uniform_.end(), [](int32_t u) { return u != -1; }));
}

size_t RegionLocator::memory_bytes() const {
  return edges_.capacity() * sizeof(Edge) + region_.capacity() * sizeof(int32_t) +
         (start_.capacity() + items_.capacity() + stamp_.capacity() + layer_stamp_.capacity()) * sizeof(uint32_t) +
         layer_odd_.capacity() + uniform_.capacity() * sizeof(int32_t);
}

}  // namespace ppc
