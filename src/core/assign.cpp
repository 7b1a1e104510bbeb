#include "assign.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace ppc {

AssignStats assign(Model& m, bool skip_infrastructure) {
  Stopwatch sw;
  AssignStats st;
  const size_t n = m.faces.size();
  // Adjacency with shared boundary length, summed over edges in whole
  // nanometres: integer sums do not depend on the order of the edges (a
  // sum of doubles does in its last bits, and so could a tie), so the
  // same faces and edges give the same assignment however the arrangement
  // was built.
  std::vector<std::unordered_map<int32_t, int64_t>> adj(n);
  size_t seen = 0;
  for (auto e = m.arr.edges_begin(); e != m.arr.edges_end(); ++e) {
    if ((++seen & 4095) == 0) m.poll();
    int32_t a = e->face()->data().info, b = e->twin()->face()->data().info;
    if (a < 0 || b < 0 || a == b) continue;
    XY p = m.to_global(e->source()->point()), q = m.to_global(e->target()->point());
    const int64_t len = std::llround(std::hypot(p.x - q.x, p.y - q.y) * 1e9);
    adj[a][b] += len;
    adj[b][a] += len;
  }
  m.poll();
  // Code order for ties: by the postcode set itself.
  std::vector<int32_t> rank(m.codes.size());
  {
    std::vector<int32_t> order(m.codes.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int32_t>(i);
    std::sort(order.begin(), order.end(), [&](int32_t x, int32_t y) { return m.codes[x] < m.codes[y]; });
    for (size_t i = 0; i < order.size(); ++i) rank[order[i]] = static_cast<int32_t>(i);
  }
  std::vector<int32_t> todo;
  int32_t offset = 0;
  for (size_t i = 0; i < n; ++i) {
    offset = std::max(offset, m.faces[i].iteration);
    if (m.faces[i].code < 0 && !(skip_infrastructure && m.faces[i].infrastructure))
      todo.push_back(static_cast<int32_t>(i));
  }
  std::vector<std::pair<int32_t, int32_t>> decided;
  std::unordered_map<int32_t, int64_t> sum;
  while (!todo.empty()) {
    m.poll();
    decided.clear();
    std::vector<int32_t> rest;
    for (int32_t f : todo) {
      sum.clear();
      for (auto& [g, len] : adj[f]) {
        int32_t c = m.faces[g].code;
        if (c >= 0) sum[c] += len;
      }
      if (sum.empty()) {
        rest.push_back(f);
        continue;
      }
      int32_t best = -1;
      int64_t best_len = -1;
      bool tie = false;
      for (auto& [c, len] : sum) {
        if (len > best_len || (len == best_len && rank[c] < rank[best])) {
          tie = len == best_len;
          best = c, best_len = len;
        } else if (len == best_len) {
          tie = true;
        }
      }
      if (tie) ++st.ties;
      decided.emplace_back(f, best);
    }
    if (decided.empty()) break;
    ++st.rounds;
    for (auto [f, c] : decided) {
      m.faces[f].code = c;
      m.faces[f].iteration = offset + st.rounds;
    }
    st.assigned += decided.size();
    todo.swap(rest);
  }
  st.unassigned = todo.size();
  if (skip_infrastructure) {
    // phase 1: the faces left over may still be reached through roads later
    double t1 = sw.seconds();
    m.stat("assign_phase1_rounds", st.rounds);
    m.stat("faces_assigned_phase1", double(st.assigned));
    m.stat("seconds_M3_phase1", t1);
    m.note("M3 assign, phase 1 (up to infrastructure): " + count_of(st.assigned, "face", "faces") +
           " got a postcode in " + count_of(st.rounds, "round", "rounds") + m.secs(t1));
    return st;
  }
  // by M1 face (the id the anomaly shows), not by index: parts of a split
  // face get their indices in the order the split made them
  std::stable_sort(todo.begin(), todo.end(),
                   [&](int32_t a, int32_t b) { return m.faces[a].source_id < m.faces[b].source_id; });
  for (int32_t f : todo) {
    const FaceInfo& info = m.faces[f];
    m.add_anomaly("face_unassigned", info.parcel >= 0 ? m.parcels[info.parcel].id : std::string(), f, {},
                  "no face with a postcode can be reached from this face; it keeps no postcode");
  }
  double t = sw.seconds();
  m.stat("assign_rounds", st.rounds);
  m.stat("faces_assigned", double(st.assigned));
  m.stat("faces_unassigned", double(st.unassigned));
  m.stat("assign_ties", double(st.ties));
  m.stat("seconds_M3", t);
  m.note("M3 assign: " + count_of(st.assigned, "face", "faces") + " got a postcode in " +
         count_of(st.rounds, "round", "rounds") + " (" + count_of(st.ties, "tie", "ties") + "), " +
         count_of(st.unassigned, "face", "faces") + " unassignable" + m.secs(t));
  return st;
}

}  // namespace ppc
