#include "model.h"
#include "segtable.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numeric>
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
  {
    // the common case: a short walk in which no vertex repeats is the ring
    const void* seen[64];
    size_t n = 0;
    Ccb c = first;
    do seen[n++] = &*c->source();
    while (++c != first && n < 64);
    if (c == first) {
      std::sort(seen, seen + n);
      if (std::adjacent_find(seen, seen + n) == seen + n) {
        if (n < 3) return;
        Ring r;
        r.reserve(n + 1);
        do r.push_back(m.to_global(c->source()->point()));
        while (++c != first);
        r.push_back(r.front());
        out.push_back(std::move(r));
        return;
      }
    }
  }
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

void attach_holes(MultiPolygon& shells, std::vector<Ring>& holes) {
  if (shells.size() == 1) {
    for (Ring& h : holes) shells[0].holes.push_back(std::move(h));
  } else if (!shells.empty()) {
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
  holes.clear();
}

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
  attach_holes(shells, holes);
  return shells;
}

double Model::face_area(Arrangement::Face_const_handle f) const {
  // Shoelace in local grid units (small numbers, little cancellation).
  auto ccb_area = [](Ccb first) {
    double a = 0;
    Ccb c = first;
    do {
      const XY p = approx_xy(c->source()->point()), q = approx_xy(c->target()->point());
      a += p.x * q.y - q.x * p.y;
    } while (++c != first);
    return a / 2;
  };
  double a = f->has_outer_ccb() ? ccb_area(f->outer_ccb()) : 0;
  for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) a += ccb_area(*h);
  return a * snap * snap;
}

}  // namespace ppc

namespace ppc {

Model::SplitOutcome Model::split_faces(const std::vector<NewSegment>& segs) {
  SplitOutcome out;
  // The old directed halfedges: old face and kind, so that the old
  // arrangement can be cleared before the sweep (the new one is built in
  // its place; the two never exist at once).
  struct OldHalf {
    int32_t face;
    EdgeKind kind;
  };
  SegmentTable<OldHalf> old_half;
  std::vector<Segment> curves;
  curves.reserve(arr.number_of_edges() + segs.size());
  old_half.reserve(2 * arr.number_of_edges());
  for (auto e = arr.edges_begin(); e != arr.edges_end(); ++e) {
    if ((curves.size() & 4095) == 0) poll();
    const Point &a = e->source()->point(), &b = e->target()->point();
    curves.emplace_back(a, b);
    old_half.add(a, b, OldHalf{e->face()->data().info, e->data().kind});
    old_half.add(b, a, OldHalf{e->twin()->face()->data().info, e->data().kind});
  }
  poll();
  old_half.build();
  // new segments (both directions) -> their face and kind
  SegmentTable<std::pair<int32_t, EdgeKind>> new_face;
  new_face.reserve(2 * segs.size());
  for (size_t i = 0; i < segs.size(); ++i) {
    if ((i & 4095) == 0) poll();
    const NewSegment& s = segs[i];
    if (s.a == s.b) continue;
    curves.emplace_back(s.a, s.b);
    new_face.add(s.a, s.b, {s.face, s.kind});
    new_face.add(s.b, s.a, {s.face, s.kind});
  }
  poll();
  new_face.build();
  poll();
  arr.clear();
  poll();
  insert_polled(arr, curves.begin(), curves.end());
  std::vector<Segment>().swap(curves);
  poll();

  auto old_of = [&](Arrangement::Halfedge_handle h) {
    return old_half.find(h->source()->point(), h->target()->point());
  };
  auto new_of = [&](Arrangement::Halfedge_handle h) {
    return new_face.find(h->source()->point(), h->target()->point());
  };
  size_t seen = 0;
  for (auto e = arr.edges_begin(); e != arr.edges_end(); ++e) {
    if ((++seen & 4095) == 0) poll();
    EdgeKind kind = EdgeKind::Boundary;
    if (const OldHalf* o = old_of(e)) {
      kind = o->kind;
    } else {
      if (const auto* nf = new_of(e))
        kind = nf->second;
      else
        ++out.boundary_pieces;  // a piece of an old edge that a new segment ended on
    }
    e->data().kind = e->twin()->data().kind = kind;
  }
  out.part_of.resize(faces.size());
  std::iota(out.part_of.begin(), out.part_of.end(), 0);
  std::vector<bool> reused(faces.size(), false);
  for (auto f = arr.faces_begin(); f != arr.faces_end(); ++f) {
    if ((++seen & 1023) == 0) poll();
    if (f->is_unbounded()) {
      f->data().info = -1;
      continue;
    }
    int32_t src = -1;
    auto look = [&](Arrangement::Ccb_halfedge_circulator first) {
      auto c = first;
      do {
        Arrangement::Halfedge_handle h = c;
        if (const OldHalf* o = old_of(h)) {
          if (o->face >= 0) {
            src = o->face;
            return;
          }
        } else {
          if (const auto* nf = new_of(h)) {
            src = nf->first;
            return;
          }
        }
      } while (++c != first);
    };
    if (f->has_outer_ccb()) look(f->outer_ccb());
    for (auto h = f->inner_ccbs_begin(); src < 0 && h != f->inner_ccbs_end(); ++h) look(*h);
    if (src < 0) {
      ++out.lost;
      f->data().info = static_cast<int32_t>(faces.size());
      faces.emplace_back();
      out.part_of.push_back(static_cast<int32_t>(faces.size() - 1));
      continue;
    }
    if (!reused[src]) {
      reused[src] = true;
      f->data().info = src;
    } else {
      f->data().info = static_cast<int32_t>(faces.size());
      faces.push_back(faces[src]);
      out.part_of.push_back(src);
    }
  }
  poll();
  // New pieces that split nothing (stubs) are removed.
  for (;;) {
    poll();
    std::vector<Arrangement::Halfedge_handle> dangling;
    for (auto e = arr.edges_begin(); e != arr.edges_end(); ++e)
      if (e->data().kind != EdgeKind::Boundary && e->face() == e->twin()->face()) dangling.push_back(e);
    if (dangling.empty()) break;
    for (auto e : dangling) arr.remove_edge(e);
    out.stubs += dangling.size();
  }
  return out;
}

}  // namespace ppc
