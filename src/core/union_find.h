// ppc core: a union-find over indices 0..n-1 whose root is always the
// smallest index of its set, so the sets and their roots do not depend on
// the order of the joins.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace ppc {

struct UnionFind {
  std::vector<int32_t> up;
  explicit UnionFind(size_t n) : up(n) {
    for (size_t i = 0; i < n; ++i) up[i] = static_cast<int32_t>(i);
  }
  int32_t find(int32_t x) {
    while (up[x] != x) x = up[x] = up[up[x]];
    return x;
  }
  void join(int32_t a, int32_t b) {
    a = find(a), b = find(b);
    if (a != b) up[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace ppc
