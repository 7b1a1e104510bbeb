#include "model.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#if defined(__SANITIZE_ADDRESS__)
// from <sanitizer/allocator_interface.h>, which GCC does not install
extern "C" size_t __sanitizer_get_current_allocated_bytes(void);
#elif defined(__linux__)
#include <fcntl.h>
#include <unistd.h>
#endif
#include <unordered_map>

namespace ppc {

const char* face_origin_name(FaceOrigin o) {
  switch (o) {
    case FaceOrigin::Addressed: return "addressed";
    case FaceOrigin::Unaddressed: return "unaddressed";
    case FaceOrigin::Infrastructure: return "infrastructure";
    case FaceOrigin::NoParcel: return "no_parcel";
  }
  return "unknown";
}

namespace {

// The process's private resident memory in bytes (RssAnon of
// /proc/self/status: heap and anonymous mappings, not the shared buffers it
// touched), or -1 when the platform cannot say. Under AddressSanitizer (unit
// tests), its allocator's count. O(1) in the kernel and allocation-free;
// malloc's own statistics (mallinfo2) walk every free chunk and took 87 % of
// a build's time when polled every 10 ms.
int64_t allocated_bytes() {
#if defined(__SANITIZE_ADDRESS__)
  return static_cast<int64_t>(__sanitizer_get_current_allocated_bytes());
#elif defined(__linux__)
  int fd = ::open("/proc/self/status", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  char buf[4096];
  ssize_t n = ::read(fd, buf, sizeof buf - 1);
  ::close(fd);
  if (n <= 0) return -1;
  buf[n] = 0;
  const char* p = std::strstr(buf, "RssAnon:");
  if (!p) return -1;
  return std::strtoll(p + 8, nullptr, 10) * 1024;  // "RssAnon:  1234 kB"
#else
  return -1;
#endif
}

}  // namespace

void Model::set_memory_limit(int64_t bytes) {
  max_memory_ = bytes > 0 ? bytes : 0;
  int64_t now = allocated_bytes();
  memory_base_ = now > 0 ? now : 0;
  next_memory_check_ = {};
}

int64_t Model::memory_used() const {
  int64_t now = allocated_bytes();
  return now < 0 ? 0 : std::max<int64_t>(0, now - memory_base_);
}

void Model::check_memory() const {
  auto now = std::chrono::steady_clock::now();
  if (now < next_memory_check_) return;
  next_memory_check_ = now + std::chrono::milliseconds(10);
  int64_t used = memory_used();
  if (used > max_memory_) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "memory limit exceeded: %.0f MB more than at the start, the limit is %.0f MB",
                  static_cast<double>(used) / 1048576.0, static_cast<double>(max_memory_) / 1048576.0);
    throw MemoryLimit(buf, used, max_memory_);
  }
}

void Model::note(const std::string& msg) {
  auto now = std::chrono::steady_clock::now();
  if (now - last_poll_ > max_poll_gap_) max_poll_gap_ = now - last_poll_;
  std::string phase = msg.substr(0, std::min(msg.find(':'), msg.find(',')));
  for (char& c : phase)
    if (c == ' ') c = '_';
  stat("max_poll_gap_" + phase, std::chrono::duration<double>(max_poll_gap_).count());
  max_poll_gap_ = {};
  last_poll_ = now;
  if (progress) progress(msg);
}

std::string Model::secs(double s) const {
  if (!report_timings) return {};
  char buf[48];
  std::snprintf(buf, sizeof buf, " in %.3f s", s);
  return buf;
}

int32_t Model::intern_codes(const std::vector<std::string>& set) {
  if (set.empty()) return -1;
  auto it = code_index.find(set);
  if (it != code_index.end()) return it->second;
  int32_t id = static_cast<int32_t>(codes.size());
  codes.push_back(set);
  code_index.emplace(set, id);
  return id;
}

namespace {

using Ccb = Arrangement::Ccb_halfedge_const_circulator;

double signed_area(const Ring& r) {
  double a = 0;
  for (size_t i = 0; i + 1 < r.size(); ++i) a += r[i].x * r[i + 1].y - r[i + 1].x * r[i].y;
  return a / 2;
}

// Splits the closed walk of a CCB into simple loops at repeated vertices.
void ccb_loops(const Model& m, Ccb first, std::vector<Ring>& out) {
  std::vector<Arrangement::Vertex_const_handle> stack;
  std::unordered_map<const void*, size_t> pos;
  auto emit = [&](size_t from) {
    Ring r;
    r.reserve(stack.size() - from + 1);
    for (size_t i = from; i < stack.size(); ++i) r.push_back(m.to_global(stack[i]->point()));
    r.push_back(r.front());
    if (r.size() >= 4) out.push_back(std::move(r));
  };
  Ccb c = first;
  do {
    auto v = c->source();
    auto it = pos.find(&*v);
    if (it != pos.end()) {
      size_t j = it->second;
      emit(j);
      for (size_t i = j + 1; i < stack.size(); ++i) pos.erase(&*stack[i]);
      stack.resize(j + 1);
    } else {
      pos.emplace(&*v, stack.size());
      stack.push_back(v);
    }
  } while (++c != first);
  if (stack.size() >= 3) emit(0);
}

}  // namespace

MultiPolygon Model::face_polygons(Arrangement::Face_const_handle f) const {
  std::vector<Ring> loops;
  if (f->has_outer_ccb()) ccb_loops(*this, f->outer_ccb(), loops);
  for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) ccb_loops(*this, *h, loops);
  MultiPolygon shells;
  std::vector<Ring> holes;
  for (Ring& r : loops) {
    if (signed_area(r) > 0)
      shells.push_back(Polygon{std::move(r), {}});
    else
      holes.push_back(std::move(r));
  }
  if (shells.size() == 1) {
    shells[0].holes = std::move(holes);
  } else if (!shells.empty()) {
    // Rare: give each hole to the smallest shell whose bounding box holds it.
    for (Ring& h : holes) {
      size_t best = 0;
      double best_area = -1;
      for (size_t i = 0; i < shells.size(); ++i) {
        const Ring& s = shells[i].shell;
        double minx = s[0].x, maxx = s[0].x, miny = s[0].y, maxy = s[0].y;
        for (const XY& p : s) {
          minx = std::min(minx, p.x), maxx = std::max(maxx, p.x);
          miny = std::min(miny, p.y), maxy = std::max(maxy, p.y);
        }
        if (h[0].x < minx || h[0].x > maxx || h[0].y < miny || h[0].y > maxy) continue;
        double a = signed_area(s);
        if (best_area < 0 || a < best_area) best = i, best_area = a;
      }
      shells[best].holes.push_back(std::move(h));
    }
  }
  return shells;
}

double Model::face_area(Arrangement::Face_const_handle f) const {
  // Shoelace in local grid units (small numbers, little cancellation).
  auto ccb_area = [](Ccb first) {
    double a = 0;
    Ccb c = first;
    do {
      double x0 = CGAL::to_double(c->source()->point().x()), y0 = CGAL::to_double(c->source()->point().y());
      double x1 = CGAL::to_double(c->target()->point().x()), y1 = CGAL::to_double(c->target()->point().y());
      a += x0 * y1 - x1 * y0;
    } while (++c != first);
    return a / 2;
  };
  double a = f->has_outer_ccb() ? ccb_area(f->outer_ccb()) : 0;
  for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) a += ccb_area(*h);
  return a * snap * snap;
}

}  // namespace ppc
