// ppc core: a flat hash table from directed segments (two exact points) to a
// small value, for tracing the edges of a rebuilt arrangement back to the
// segments they came from (S2.5).
//
// Keys are the doubles of the two ends: the arrangement's points are
// doubles (model.h), so equal keys are equal points. One array of records
// and one of slots (open addressing, linear probing): no node allocation
// per entry, which made the std:: maps of the first version 30 % of S2.5.
#pragma once

#include <cstdint>
#include <cstring>
#include <functional>
#include <utility>
#include <vector>

#include "model.h"

namespace ppc {

template <class Value>
class SegmentTable {
 public:
  void reserve(size_t n) { recs_.reserve(n); }

  // Adds a directed segment a -> b. Duplicates are kept; find() returns the
  // one added last.
  void add(const Point& a, const Point& b, const Value& v) {
    Rec r;
    r.k = key(a, b);
    r.value = v;
    recs_.push_back(std::move(r));
  }

  // Builds the slots; call once after the last add().
  void build() {
    size_t cap = 16;
    while (cap < 2 * recs_.size()) cap <<= 1;
    mask_ = cap - 1;
    slots_.assign(cap, kEmpty);
    for (uint32_t i = 0; i < recs_.size(); ++i) {
      size_t s = hash(recs_[i].k) & mask_;
      while (slots_[s] != kEmpty) s = (s + 1) & mask_;
      slots_[s] = i;
    }
  }

  // The value of the directed segment a -> b added last, or nullptr.
  const Value* find(const Point& a, const Point& b) const {
    if (slots_.empty()) return nullptr;
    const Key k = key(a, b);
    const Value* found = nullptr;
    uint32_t found_at = 0;
    for (size_t s = hash(k) & mask_; slots_[s] != kEmpty; s = (s + 1) & mask_) {
      const Rec& r = recs_[slots_[s]];
      if (std::memcmp(&r.k, &k, sizeof k) != 0) continue;
      if (!found || slots_[s] > found_at) found = &r.value, found_at = slots_[s];
    }
    return found;
  }

 private:
  struct Key {
    double v[4];
  };
  struct Rec {
    Key k;
    Value value;
  };
  static constexpr uint32_t kEmpty = 0xffffffffu;

  static Key key(const Point& a, const Point& b) {
    const XY p = approx_xy(a), q = approx_xy(b);
    Key k;
    // +0.0 for -0.0, so that memcmp agrees with ==
    k.v[0] = p.x + 0.0, k.v[1] = p.y + 0.0, k.v[2] = q.x + 0.0, k.v[3] = q.y + 0.0;
    return k;
  }
  static size_t hash(const Key& k) {
    uint64_t h = 0x9e3779b97f4a7c15ull;
    for (double d : k.v) {
      uint64_t u;
      std::memcpy(&u, &d, sizeof u);
      h ^= u + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
      h *= 0xff51afd7ed558ccdull;
    }
    return static_cast<size_t>(h ^ (h >> 33));
  }

  std::vector<Rec> recs_;
  std::vector<uint32_t> slots_;
  size_t mask_ = 0;
};

}  // namespace ppc
