// ppc core: the Model shared by the steps: the memory ceiling, the polls
// and progress lines, the interned postcode sets. (Face geometry is in
// face_geometry.cpp, splitting faces by new segments (S2.5) in
// split_faces.cpp, the polled sweeps in sweep.h.)
#include "model.h"

#ifdef __GLIBC__
#include <malloc.h>
#endif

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
  if (used > phase_peak_) phase_peak_ = used;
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
  // the most memory seen during the phase (sampled every 10 ms by poll()
  // under a memory ceiling), in MB beyond the start of the call
  if (max_memory_ > 0) {
    const int64_t used = memory_used();
    stat("memory_mb_peak_" + phase, static_cast<double>(std::max(phase_peak_, used)) / 1048576.0);
    stat("memory_mb_end_" + phase, static_cast<double>(used) / 1048576.0);
#ifdef __GLIBC__
    // what is allocated now (the resident size keeps what was freed)
    const struct mallinfo2 mi = mallinfo2();
    stat("memory_mb_live_" + phase, static_cast<double>(mi.uordblks + mi.hblkhd) / 1048576.0);
#endif
    phase_peak_ = used;
  }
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

}  // namespace ppc
