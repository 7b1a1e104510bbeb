// ppc core: plain geometry types shared by every step. No PostgreSQL, no CGAL.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace ppc {

// A point in global input coordinates (metres of the input SRID).
struct XY {
  double x = 0, y = 0;
};

using Ring = std::vector<XY>;  // closed: first point repeated at the end

struct Polygon {
  Ring shell;               // counter-clockwise
  std::vector<Ring> holes;  // clockwise
};

using MultiPolygon = std::vector<Polygon>;
using LineString = std::vector<XY>;

// Gives each hole to the polygon of `shells` it lies in: all to the only
// shell, else (rare: a boundary that touches itself) to the smallest shell
// whose bounding box holds the hole's first vertex. Empties `holes`.
void attach_holes(MultiPolygon& shells, std::vector<Ring>& holes);

// A problem with the user's input: reported to the user as an ERROR with a hint.
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& msg, std::string hint = {})
      : std::runtime_error(msg), hint_(std::move(hint)) {}
  const std::string& hint() const { return hint_; }

 private:
  std::string hint_;
};

// The caller asked us to stop (query cancel, statement timeout, backend exit).
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("canceled") {}
};

// The memory the backend allocated since the context was created passed the
// configured ceiling (Model::max_memory).
class MemoryLimit : public std::runtime_error {
 public:
  MemoryLimit(const std::string& msg, int64_t used, int64_t limit)
      : std::runtime_error(msg), used_(used), limit_(limit) {}
  int64_t used() const { return used_; }
  int64_t limit() const { return limit_; }

 private:
  int64_t used_, limit_;
};

}  // namespace ppc
